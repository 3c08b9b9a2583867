# control/mpc tests (label mpc): derivatives against finite differences, the SQP against Ipopt
# (test-only dependency), allocation-free steps; walking in the MuJoCo simulation.
quadpips_test(NAME control_mpc_test
  SOURCES mpc_ocp_test.cpp mpc_ipopt.cpp mpc_wbc_reference_test.cpp
  DEPS quadpips_control_mpc PkgConfig::IPOPT
  LABELS mpc
  TIMEOUT 900)
if(TARGET quadpips_sim_stub)
  quadpips_test(NAME control_mpc_walk_test
    SOURCES mpc_walk_test.cpp
    DEPS quadpips_control_mpc quadpips_control_estimator quadpips_sim_stub
    LABELS mpc
    TIMEOUT 1500)
endif()
quadpips_test(NAME control_mpc_config_test
  SOURCES mpc_config_test.cpp
  DEPS quadpips_control_mpc
  LABELS mpc)
quadpips_test(NAME control_mpc_swing_terrain_test
  SOURCES mpc_swing_terrain_test.cpp
  DEPS quadpips_control_mpc
  LABELS mpc)
