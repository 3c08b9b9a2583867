# planning/swing_to: whole-body swing trajectory optimisation between planned stances (paper
# Sec. V-D), one Ipopt subproblem per stance transition, on the MPC's centroidal model.
quadpips_module(NAME planning_swing_to
  SOURCES swing_to.cpp
  DEPS quadpips_control_mpc quadpips_common PkgConfig::IPOPT Eigen3::Eigen)
