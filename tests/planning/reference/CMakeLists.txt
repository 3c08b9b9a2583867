# planning/reference (label swing_to): assembly, junction smoothing, contact schedule, re-plan events.
quadpips_test(NAME planning_reference_test
  SOURCES reference_test.cpp
  DEPS quadpips_planning_reference
  LABELS swing_to planning
  TIMEOUT 300)
if(TARGET quadpips_sim_stub)
  # Go2 tracking the assembled reference with the MPC + WBC in the MuJoCo simulation (flat ground).
  quadpips_test(NAME planning_reference_walk_test
    SOURCES reference_walk_test.cpp
    DEPS quadpips_planning_reference quadpips_control_estimator quadpips_sim_stub
    LABELS swing_to planning
    TIMEOUT 600)
endif()
