# planning/reference: assembles the swing TO's transitions into the MPC's reference trajectory
# (x_ref, u_ref, contact schedule) and raises the re-plan events.
quadpips_module(NAME planning_reference
  SOURCES reference.cpp
  DEPS quadpips_planning_swing_to quadpips_control_gait quadpips_common Eigen3::Eigen)
