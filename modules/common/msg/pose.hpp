#pragma once
// math::Pose <-> msg::PoseData (rotation as w, x, y, z): the one conversion between the hot side's
// poses and the plain-data messages.
#include "common/math/se3.hpp"
#include "common/msg/messages.hpp"

namespace quadpips::msg {

inline math::Pose to_pose(const PoseData& p) {
  return math::Pose{math::Quat(p.rotation[0], p.rotation[1], p.rotation[2], p.rotation[3]).normalized(),
                    math::Vec3(p.translation[0], p.translation[1], p.translation[2])};
}

inline PoseData to_data(const math::Pose& p) {
  PoseData d;
  d.rotation = {p.rotation.w(), p.rotation.x(), p.rotation.y(), p.rotation.z()};
  d.translation = {p.translation.x(), p.translation.y(), p.translation.z()};
  return d;
}

}  // namespace quadpips::msg
