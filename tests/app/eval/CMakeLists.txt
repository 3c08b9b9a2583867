# quadpips eval: the bookkeeping on hand-made trial directories, then the real binary on a small
# benchmark (label benchmark).
quadpips_test(NAME app_eval_test SOURCES eval_test.cpp DEPS quadpips_eval LABELS benchmark)
if(TARGET quadpips_hal_sim)
  quadpips_test(NAME app_eval_run_test SOURCES eval_run_test.cpp DEPS quadpips_common nlohmann_json::nlohmann_json
    LABELS benchmark TIMEOUT 900)
  target_compile_definitions(app_eval_run_test PRIVATE QUADPIPS_BINARY="$<TARGET_FILE:quadpips>")
  add_dependencies(app_eval_run_test quadpips)
endif()
