# control/model: floating-base rigid-body model from the URDF (kinematics, Jacobians, CRBA, RNEA,
# centroidal momentum). urdfdom is used at construction only.
quadpips_module(NAME control_model
  SOURCES model.cpp robot_model.cpp
  DEPS quadpips_robot Eigen3::Eigen ${urdfdom_LIBRARIES})
target_include_directories(quadpips_control_model SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS})
