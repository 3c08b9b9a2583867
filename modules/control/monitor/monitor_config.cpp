#include "common/config/config.hpp"
#include "control/monitor/monitor.hpp"

namespace quadpips::control {

MonitorTunables load_monitor_tunables(const std::string& file, std::string_view robot) {
  MonitorTunables t;
  const config::Node root = config::Node::load_file(file);
  const config::Node robots = root.at("robots");
  if (!robots.has(robot)) robots.fail("no robot '" + std::string(robot) + "' (expected go2 or anymal_c)");
  const auto m = robots.at(robot).find("monitor");
  if (!m) return t;
  m->expect_only({"joint_velocity_factor", "joint_torque_factor", "limit_samples", "resume_after", "max_resumes", "depth_timeout"});
  t.joint_velocity_factor = m->get_double_or("joint_velocity_factor", t.joint_velocity_factor, 1.0, 5.0);
  t.joint_torque_factor = m->get_double_or("joint_torque_factor", t.joint_torque_factor, 1.0, 5.0);
  t.limit_samples = static_cast<std::uint32_t>(m->get_int_or("limit_samples", t.limit_samples, 1, 1000));
  t.resume_after = m->get_double_or("resume_after", t.resume_after, 0.0, 60.0);
  t.depth_timeout = m->get_double_or("depth_timeout", t.depth_timeout, 0.0, 60.0);
  t.max_resumes = static_cast<std::uint32_t>(m->get_int_or("max_resumes", t.max_resumes, 0, 1000));
  return t;
}

}  // namespace quadpips::control
