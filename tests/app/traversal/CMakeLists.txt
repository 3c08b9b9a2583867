# QuadPiPS in closed loop on the paper's worlds, from perception (label traversal): one seeded
# trial per robot and world through the real binary's `quadpips eval`.
if(TARGET quadpips_hal_sim)
  quadpips_test(NAME app_traversal_test SOURCES traversal_test.cpp DEPS nlohmann_json::nlohmann_json
    LABELS traversal TIMEOUT 1500)
  target_compile_definitions(app_traversal_test PRIVATE QUADPIPS_BINARY="$<TARGET_FILE:quadpips>")
  add_dependencies(app_traversal_test quadpips)
endif()
