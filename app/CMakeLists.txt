# app/: the one binary `quadpips` and the executive. Only app/ knows the schedule.
add_library(quadpips_executive STATIC
  executive/executive.cpp executive/schedulability.cpp executive/task_stats.cpp executive/task_table.cpp)
quadpips_target_defaults(quadpips_executive)
target_include_directories(quadpips_executive PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(quadpips_executive PUBLIC quadpips_common Threads::Threads)

# The stack configuration (config/stack.yaml and its overrides), read by the stack and the CLI.
add_library(quadpips_stack_config STATIC cli/stack_config.cpp)
quadpips_target_defaults(quadpips_stack_config)
target_include_directories(quadpips_stack_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(quadpips_stack_config PUBLIC quadpips_common quadpips_hal_fault)

# The wired stack: channels, module instances and the tasks bound to the task table.
add_library(quadpips_stack STATIC stack/stack.cpp stack/plan_trace.cpp stack/tracking_trace.cpp tasks/elevation_map_task.cpp)
quadpips_target_defaults(quadpips_stack)
target_include_directories(quadpips_stack PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(quadpips_stack PUBLIC quadpips_stack_config quadpips_executive quadpips_hal quadpips_hal_fault quadpips_robot
  quadpips_control_estimator quadpips_control_monitor quadpips_control_wbc quadpips_control_standup quadpips_control_mpc quadpips_control_gait quadpips_control_model
  quadpips_perception_egocan quadpips_perception_steppability quadpips_perception_superpixels quadpips_perception_regions quadpips_perception_elevation_map quadpips_perception_depth_check
  quadpips_planning_torso_search quadpips_planning_foothold_search quadpips_planning_swing_to quadpips_planning_reference
  nlohmann_json::nlohmann_json)
# Backends that have landed are linked in; the stack config picks one (`hal:`).
foreach(backend sim go2 can log)
  if(TARGET quadpips_hal_${backend})
    string(TOUPPER ${backend} B)
    target_link_libraries(quadpips_stack PUBLIC quadpips_hal_${backend})
    target_compile_definitions(quadpips_stack PRIVATE QUADPIPS_HAVE_${B}=1)
  endif()
endforeach()

# The closed-loop benchmark's trial list, results and report (quadpips eval).
add_library(quadpips_eval STATIC eval/eval.cpp)
quadpips_target_defaults(quadpips_eval)
target_include_directories(quadpips_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(quadpips_eval PUBLIC quadpips_common nlohmann_json::nlohmann_json)

add_library(quadpips_cli STATIC
  cli/run_cmd.cpp cli/timing_cmd.cpp cli/replay_cmd.cpp cli/version_cmd.cpp
  cli/bench_cmd.cpp cli/area_cmds.cpp cli/sim_cmd.cpp cli/egocan_cmd.cpp cli/eval_cmd.cpp)
quadpips_target_defaults(quadpips_cli)
target_include_directories(quadpips_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(quadpips_cli PUBLIC quadpips_eval quadpips_stack quadpips_executive quadpips_hal quadpips_common CLI11::CLI11 ${QUADPIPS_YAML}
  benchmark::benchmark quadpips_hal_sim quadpips_sim_stub ${OpenCV_LIBS})
if(TARGET quadpips_hal_log)
  target_link_libraries(quadpips_cli PUBLIC quadpips_hal_log)
  target_compile_definitions(quadpips_cli PRIVATE QUADPIPS_HAVE_LOG=1)
endif()
target_compile_definitions(quadpips_cli PRIVATE QUADPIPS_VERSION="${PROJECT_VERSION}"
  QUADPIPS_SYSTEM_PROCESSOR="${CMAKE_SYSTEM_PROCESSOR}" QUADPIPS_BUILD_TYPE="${CMAKE_BUILD_TYPE}")

add_executable(quadpips main.cpp)
quadpips_target_defaults(quadpips)
get_property(bench_libs GLOBAL PROPERTY QUADPIPS_BENCH_LIBS)
# Benchmarks register themselves from static initialisers: link their objects whole.
target_link_libraries(quadpips PRIVATE quadpips_cli ${bench_libs})
