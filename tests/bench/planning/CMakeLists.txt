# Planning benchmarks (`quadpips bench --benchmark_filter='BM_(TorsoSearch|FootholdSearch)'`).
quadpips_bench(NAME bench_planning_torso_search SOURCES torso_search_bench.cpp
  DEPS quadpips_planning_torso_search quadpips_planning_scenes)
quadpips_bench(NAME bench_planning_foothold_search SOURCES foothold_search_bench.cpp
  DEPS quadpips_planning_foothold_search quadpips_planning_scenes)
quadpips_bench(NAME bench_planning_swing_to SOURCES swing_to_bench.cpp DEPS quadpips_planning_swing_to quadpips_source_tree)

# The same suites as a standalone executable (not built by default), for runs without the main
# binary: cmake --build <dir> --target planning_bench && <dir>/tests/bench/planning/planning_bench
if(QUADPIPS_BENCH AND TARGET benchmark::benchmark_main)
  add_executable(planning_bench EXCLUDE_FROM_ALL)
  target_link_libraries(planning_bench PRIVATE bench_planning_torso_search bench_planning_foothold_search
    benchmark::benchmark_main)
endif()
