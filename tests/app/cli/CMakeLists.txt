# Runs the real binary as a user would (exit codes, one-line errors, --help of every subcommand).
quadpips_test(NAME app_cli_test SOURCES cli_test.cpp DEPS quadpips_common LABELS cli)
target_compile_definitions(app_cli_test PRIVATE QUADPIPS_BINARY="$<TARGET_FILE:quadpips>")
add_dependencies(app_cli_test quadpips)
# method: and the run overrides, on the configuration loader itself.
quadpips_test(NAME app_stack_config_test SOURCES stack_config_test.cpp DEPS quadpips_stack_config LABELS cli)
