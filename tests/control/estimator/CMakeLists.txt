quadpips_test(NAME control_estimator_test SOURCES estimator_test.cpp DEPS quadpips_control_estimator LABELS wbc estimator)
if(TARGET quadpips_sim_stub)
  quadpips_test(NAME control_estimator_sim_test
    SOURCES estimator_sim_test.cpp
    DEPS quadpips_control_standup quadpips_control_estimator quadpips_control_mpc quadpips_sim_stub
    LABELS wbc estimator
    TIMEOUT 600)
endif()
