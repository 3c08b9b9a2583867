#pragma once
// Shared helpers of the steppability tests: data paths through QUADPIPS_SOURCE_DIR, the Go2 and ANYmal C, the
// distance to a barrier (a capsule) and a label tally.
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "common/math/se3.hpp"
#include "common/msg/messages.hpp"
#include "common/robot/robot_description.hpp"
#include "sim_stub/world.hpp"
#include "common/testing/source_tree.hpp"

namespace quadpips::perception::stepp::testing {

inline std::string source_dir() { return ::quadpips::testing::source_dir(); }
inline const robot::RobotDescription& robot_go2() {
  static const robot::RobotDescription r = robot::load_robot(source_dir() + "/config/robots/go2.yaml");
  return r;
}
inline const robot::RobotDescription& robot_anymal_c() {
  static const robot::RobotDescription r = robot::load_robot(source_dir() + "/config/robots/anymal_c.yaml");
  return r;
}
inline std::string fixture_dir(const std::string& set) {
  return source_dir() + "/tests/perception/steppability/data/" + set;
}

// Distance of p to a capsule's axis segment.
inline double capsule_distance(const sim::WorldGeom& g, const Eigen::Vector3d& p) {
  const Eigen::Vector3d axis = math::quat_from_rpy(g.rpy.x(), g.rpy.y(), g.rpy.z()) * Eigen::Vector3d::UnitZ();
  const double half = g.length / 2 - g.radius;
  const double s = std::clamp((p - g.pos).dot(axis), -half, half);
  return (p - (g.pos + s * axis)).norm();
}

// Counts of msg::Steppability labels (unknown, steppable, passable, non-passable).
struct Tally {
  std::array<std::size_t, 4> label{};
  void add(std::uint8_t l) { ++label[std::min<std::size_t>(l, 3)]; }
  std::size_t total() const { return label[0] + label[1] + label[2] + label[3]; }
  double share(msg::Steppability s) const {
    return total() ? static_cast<double>(label[static_cast<std::size_t>(s)]) / static_cast<double>(total()) : 0.0;
  }
  // Share among the labelled (not unknown) points.
  double known_share(msg::Steppability s) const {
    const std::size_t k = total() - label[0];
    return k ? static_cast<double>(label[static_cast<std::size_t>(s)]) / static_cast<double>(k) : 0.0;
  }
};

}  // namespace quadpips::perception::stepp::testing
