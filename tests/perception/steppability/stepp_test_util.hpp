#pragma once
// Shared helpers of the steppability tests: data paths through QUADPIPS_SOURCE_DIR, the Go2.
#include <cstdlib>
#include <string>

#include "common/robot/robot_description.hpp"

namespace quadpips::perception::stepp::testing {

inline std::string source_dir() {
  const char* s = std::getenv("QUADPIPS_SOURCE_DIR");
  return s ? s : ".";
}
inline const robot::RobotDescription& robot_go2() {
  static const robot::RobotDescription r = robot::load_robot(source_dir() + "/config/robots/go2.yaml");
  return r;
}
inline std::string fixture_dir(const std::string& set) {
  return source_dir() + "/tests/perception/steppability/data/" + set;
}

}  // namespace quadpips::perception::stepp::testing
