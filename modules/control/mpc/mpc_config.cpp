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
  r.expect_only({"mpc"});
  const config::Node m = r.at("mpc");
  m.expect_only({"friction", "iterations"});
  MpcConfig c;
  c.weights.friction = m.get_double("friction", 0.05, 2.0);
  c.iterations = static_cast<int>(m.get_int("iterations", 1, 20));
  return c;
}

}  // namespace quadpips::control::mpc
