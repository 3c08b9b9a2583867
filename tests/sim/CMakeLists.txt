# Simulation (issue 3): world files, physics fixtures, depth camera, determinism, HAL backend.
quadpips_test(NAME sim_world_test SOURCES world_test.cpp DEPS quadpips_sim_stub LABELS sim)
quadpips_test(NAME sim_physics_test SOURCES physics_test.cpp DEPS quadpips_sim_stub LABELS sim)
quadpips_test(NAME sim_depth_test SOURCES depth_test.cpp DEPS quadpips_sim_stub LABELS sim)
quadpips_test(NAME sim_determinism_test SOURCES determinism_test.cpp DEPS quadpips_sim_stub LABELS sim)
quadpips_test(NAME sim_hal_test SOURCES hal_sim_test.cpp DEPS quadpips_hal_sim LABELS sim)
quadpips_test(NAME sim_visualize_test SOURCES visualize_test.cpp DEPS quadpips_sim_stub LABELS sim)

# `quadpips sim render` end to end: writes its four pictures; a malformed world is one line, exit 1.
add_test(NAME sim_render_cli COMMAND quadpips sim render --robot anymal_c --world ramped_stepping_stones
  --out ${CMAKE_CURRENT_BINARY_DIR}/sim_render WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(sim_render_cli PROPERTIES LABELS sim TIMEOUT 60
  PASS_REGULAR_EXPRESSION "heightmap.png +[0-9]+x[0-9]+")
add_test(NAME sim_render_cli_bad_world COMMAND quadpips sim render --robot go2
  --world ${PROJECT_SOURCE_DIR}/tests/sim/data/malformed_world.yaml --out ${CMAKE_CURRENT_BINARY_DIR}/sim_render_bad
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(sim_render_cli_bad_world PROPERTIES LABELS sim TIMEOUT 60
  PASS_REGULAR_EXPRESSION "^quadpips sim render: [^\n]*malformed_world.yaml:7: key .geoms\\[0\\].colour.: unknown key[^\n]*\n$")
quadpips_test(NAME sim_terrain_regions_test SOURCES terrain_regions_test.cpp DEPS quadpips_sim_stub LABELS sim)
