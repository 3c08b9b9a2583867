# Legged egocan: geometry, propagation, flags, config, allocations; retention on a simulated walk;
# asynchronous labels (persistence, labels of an older frame applied after the robot moved).
quadpips_test(NAME perception_egocan_test
  SOURCES egocan_test.cpp egocan_walk_test.cpp egocan_labels_test.cpp floor_profile_test.cpp
  DEPS quadpips_perception_egocan quadpips_test_depth_scene quadpips_robot
  LABELS egocan)

# Simulator frames for the perception tests (egocan, regions): a benchmark world compiled by
# sim_stub, its depth camera at any pose (with the simulator's noise model), geometric truth.
add_library(quadpips_test_sim_frames STATIC sim_frames.cpp)
quadpips_target_defaults(quadpips_test_sim_frames)
target_link_libraries(quadpips_test_sim_frames PUBLIC quadpips_sim_stub quadpips_common Eigen3::Eigen)

# The must-shows on the simulator's frames: normals beside FALS with the simulator's noise,
# footprint retention walking flat ground and up the stairs.
quadpips_test(NAME perception_egocan_sim_test
  SOURCES egocan_sim_test.cpp egocan_fixes_test.cpp
  DEPS quadpips_perception_egocan quadpips_test_sim_frames quadpips_test_depth_scene
  LABELS egocan)
