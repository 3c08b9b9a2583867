#pragma once
// The rigid-body model's spec from a robot description: its URDF, the joints in the
// description's order and its feet (one place for what every user of both used to spell out).
#include "common/robot/robot_description.hpp"
#include "control/model/model.hpp"

namespace quadpips::control::model {

ModelSpec model_spec(const robot::RobotDescription& robot);

}  // namespace quadpips::control::model
