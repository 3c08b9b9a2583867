# libFuzzer targets (preset `fuzz`: clang, ASan + UBSan, coverage on all our code). Each runs under
# ctest (label fuzz) for QUADPIPS_FUZZ_SECONDS from its committed seeds in corpus/<target>/; what
# it finds goes to the build tree's corpus, never the source tree. docs/fuzzing.md: long runs.
set(QUADPIPS_FUZZ_SECONDS 60 CACHE STRING "seconds each fuzz target runs under ctest")
set(fuzz_targets go2_state can_reply log_reader config_yaml)
set(fuzz_deps_go2_state quadpips_hal_go2)
set(fuzz_deps_can_reply quadpips_hal_can)
set(fuzz_deps_log_reader quadpips_hal_log)
set(fuzz_deps_config_yaml quadpips_source_tree quadpips_stack_config quadpips_sim_stub quadpips_planning_foothold_search
    quadpips_planning_torso_search quadpips_planning_swing_to quadpips_control_mpc quadpips_control_monitor quadpips_control_gait)
# More seeds where the tree has them: the shipped worlds.
set(fuzz_seeds_config_yaml ${PROJECT_SOURCE_DIR}/config/worlds/go2 ${PROJECT_SOURCE_DIR}/config/worlds/anymal_c)
add_custom_target(fuzz_targets)
foreach(t IN LISTS fuzz_targets)
  add_executable(fuzz_${t} ${t}_fuzz.cpp)
  quadpips_target_defaults(fuzz_${t})
  target_link_libraries(fuzz_${t} PRIVATE ${fuzz_deps_${t}})
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzz_targets fuzz_${t})
  set(found ${CMAKE_CURRENT_BINARY_DIR}/corpus/${t})
  file(MAKE_DIRECTORY ${found})
  add_test(NAME fuzz_${t}
    COMMAND fuzz_${t} -max_total_time=${QUADPIPS_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
            ${found} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t} ${fuzz_seeds_${t}})
  set_tests_properties(fuzz_${t} PROPERTIES LABELS fuzz TIMEOUT 900)
endforeach()
add_executable(fuzz_make_seeds make_seeds.cpp)
quadpips_target_defaults(fuzz_make_seeds)
target_link_libraries(fuzz_make_seeds PRIVATE quadpips_hal_go2 quadpips_hal_can quadpips_hal_log)
add_dependencies(fuzz_targets fuzz_make_seeds)
