# control/mpc: centroidal NMPC (multiple-shooting SQP, Riccati recursion) and blind footholds.
quadpips_module(NAME control_mpc
  SOURCES ocp.cpp sqp.cpp mpc.cpp mpc_config.cpp blind_footholds.cpp wbc_reference.cpp
  DEPS quadpips_control_model quadpips_control_gait quadpips_control_swing quadpips_control_wbc quadpips_robot quadpips_common Eigen3::Eigen)
