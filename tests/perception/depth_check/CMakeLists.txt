quadpips_test(NAME perception_depth_check_test
  SOURCES depth_check_test.cpp
  DEPS quadpips_perception_depth_check quadpips_test_depth_scene
  LABELS egocan monitor)
