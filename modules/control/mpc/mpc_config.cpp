#include "common/config/config.hpp"
#include "control/mpc/mpc.hpp"

namespace quadpips::control::mpc {

MpcConfig load_mpc_config(const std::string& file, std::string_view robot) {
  const config::Node root = config::Node::load_file(file);
  root.expect_only({"robots"});
  const config::Node robots = root.at("robots");
  robots.expect_only({"go2", "anymal_c"});
  if (!robots.has(robot)) robots.fail("no robot '" + std::string(robot) + "' (expected go2 or anymal_c)");
  const config::Node r = robots.at(robot);
  r.expect_only({"mpc", "monitor"});  // monitor: control/monitor's load_monitor_tunables
  const config::Node m = r.at("mpc");
  m.expect_only({"friction", "iterations", "swing_clearance", "track_planned_swings", "foothold_weight", "state_weights", "max_swing_speed"});
  MpcConfig c;
  c.weights.friction = m.get_double("friction", 0.05, 2.0);
  c.iterations = static_cast<int>(m.get_int("iterations", 1, 20));
  c.swing.clearance = m.get_double_or("swing_clearance", c.swing.clearance, 0.0, 0.5);
  c.swing_from_solution = !m.get_bool_or("track_planned_swings", !c.swing_from_solution);
  c.weights.foothold = m.get_double_or("foothold_weight", c.weights.foothold, 0.0, 1e6);
  c.max_swing_speed = m.get_double_or("max_swing_speed", c.max_swing_speed, 0.0, 20.0);
  if (const auto w = m.find("state_weights")) {
    // Q's diagonal in the state's layout (ocp.hpp): v_G, k/m, p, theta (yaw, pitch, roll), q_j.
    w->expect_only({"com_velocity", "angular_momentum", "base_position", "base_orientation", "joints"});
    auto& Q = c.weights.Q;
    const auto put = [&](std::string_view key, int first) {
      if (!w->has(key)) return;
      const auto v = w->get_array<3>(key, 0.0, 1e6);
      for (int i = 0; i < 3; ++i) Q[static_cast<std::size_t>(first + i)] = v[static_cast<std::size_t>(i)];
    };
    put("com_velocity", kIdxVcom);
    put("angular_momentum", kIdxMom);
    put("base_position", kIdxPos);
    put("base_orientation", kIdxEuler);
    if (w->has("joints")) {
      const double q = w->get_double("joints", 0.0, 1e6);
      for (int i = 0; i < 12; ++i) Q[static_cast<std::size_t>(kIdxJoints + i)] = q;
    }
  }
  return c;
}

}  // namespace quadpips::control::mpc
