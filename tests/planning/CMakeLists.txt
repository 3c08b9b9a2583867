quadpips_add_room(scenes)
quadpips_add_room(torso_search)
quadpips_add_room(foothold_search)
quadpips_add_room(swing_to)
quadpips_add_room(reference)
# planning.yaml against the robot descriptions (stance and reach of the robot's own stand-up).
quadpips_test(NAME planning_config_test SOURCES planning_config_test.cpp
  DEPS quadpips_planning_foothold_search quadpips_robot LABELS planning)
