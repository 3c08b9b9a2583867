#include "control/model/robot_model.hpp"

#include <array>

namespace quadpips::control::model {

ModelSpec model_spec(const robot::RobotDescription& robot) {
  ModelSpec spec;
  spec.urdf = robot.urdf_xml;
  static_assert(std::tuple_size_v<decltype(spec.joints)> == std::tuple_size_v<decltype(robot.joint_names)>);
  static_assert(std::tuple_size_v<decltype(spec.feet)> == std::tuple_size_v<decltype(robot.foot_links)>);
  for (std::size_t j = 0; j < spec.joints.size(); ++j) spec.joints[j] = robot.joint_names[j];
  for (std::size_t i = 0; i < spec.feet.size(); ++i) spec.feet[i] = robot.foot_links[i];
  spec.armature = robot.armature;  // the drives' reflected inertia (the simulation adds the same)
  return spec;
}

}  // namespace quadpips::control::model
