# planning/swing_to (label swing_to): per robot, flat ground and stepping stones: every knot checked
# against the MPC's model by code independent of the solver callbacks; derivatives vs finite
# differences; failures reported with Ipopt's status.
quadpips_test(NAME planning_swing_to_test
  SOURCES swing_to_test.cpp
  DEPS quadpips_planning_swing_to quadpips_planning_foothold_search
  LABELS swing_to planning
  TIMEOUT 300)
