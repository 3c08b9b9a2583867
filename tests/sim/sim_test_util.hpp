#pragma once
// Shared helpers of the sim tests: data paths (through QUADPIPS_SOURCE_DIR) and small worlds.
#include <cstdlib>
#include <string>

#include "common/robot/robot_description.hpp"
#include "sim_stub/world.hpp"
#include "common/testing/source_tree.hpp"

namespace quadpips::sim::testing {

inline std::string source_dir() { return ::quadpips::testing::source_dir(); }
inline std::string robot_yaml(const std::string& robot) { return source_dir() + "/config/robots/" + robot + ".yaml"; }
inline std::string world_yaml(const std::string& robot, const std::string& world) {
  return source_dir() + "/config/worlds/" + robot + "/" + world + ".yaml";
}
inline robot::RobotDescription robot(const std::string& name) { return robot::load_robot(robot_yaml(name)); }

// Flat ground, start at the origin facing +x, nothing else.
inline World flat_world(double time_limit = 60.0) {
  return load_world_string("name: flat\nstart: {x: 0, y: 0, yaw: 0}\ngoal: {x: 5, y: 0, radius: 0.25}\n"
                           "time_limit: " + std::to_string(time_limit) + "\n",
                           "flat_inline.yaml");
}

}  // namespace quadpips::sim::testing
