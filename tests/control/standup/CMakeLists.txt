# control/standup (label wbc, standup): from lying on the floor to the WBC's stance, and push
# recovery standing and trotting in place, on the MuJoCo simulation (both robots).
if(TARGET quadpips_sim_stub)
  quadpips_test(NAME control_standup_test
    SOURCES standup_test.cpp
    DEPS quadpips_control_standup quadpips_control_estimator quadpips_control_mpc quadpips_sim_stub
    LABELS wbc standup
    TIMEOUT 600)
endif()
