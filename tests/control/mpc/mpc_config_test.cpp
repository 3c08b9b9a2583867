// control/mpc load_mpc_config: config/control.yaml as shipped, and bad files named by file, line
// and key.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "common/config/config.hpp"
#include "common/testing/subprocess.hpp"
#include "control/mpc/mpc.hpp"

namespace quadpips::control::mpc {
namespace {

std::string write(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

std::string load_error(const std::string& text, const std::string& robot = "anymal_c") {
  try {
    load_mpc_config(write("control_test.yaml", text), robot);
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(MpcConfigFile, ReadsBothRobotsAsConfigured) {
  const std::string file = quadpips::testing::source_path("config/control.yaml");
  const MpcConfig go2 = load_mpc_config(file, "go2");
  EXPECT_DOUBLE_EQ(go2.weights.friction, 0.3);  // legged_control's
  EXPECT_EQ(go2.iterations, 1);
  const MpcConfig anymal = load_mpc_config(file, "anymal_c");
  EXPECT_DOUBLE_EQ(anymal.weights.friction, 0.3);
  EXPECT_EQ(anymal.iterations, 1);
  EXPECT_DOUBLE_EQ(anymal.swing.clearance, 0.05);
  EXPECT_DOUBLE_EQ(go2.swing.clearance, 0.05);
  EXPECT_DOUBLE_EQ(anymal.max_swing_speed, 2.0);  // ANYmal C's 7.5 rad/s knees
  EXPECT_DOUBLE_EQ(go2.max_swing_speed, 0.0);     // off: every swing its own profile
  // What the file does not set keeps the defaults.
  EXPECT_DOUBLE_EQ(anymal.dt, MpcConfig{}.dt);
  EXPECT_DOUBLE_EQ(anymal.weights.Q[8], MpcConfig{}.weights.Q[8]);
}

TEST(MpcConfigFile, BadFilesNameTheKey) {
  const std::string ok = "robots:\n  anymal_c:\n    mpc:\n      friction: 0.5\n      iterations: 1\n";
  EXPECT_EQ(load_error(ok), "");
  EXPECT_NE(load_error(ok, "spot").find("no robot 'spot'"), std::string::npos);
  const std::string out_of_range = load_error("robots:\n  anymal_c:\n    mpc:\n      friction: 5.0\n      iterations: 1\n");
  EXPECT_NE(out_of_range.find("control_test.yaml:4"), std::string::npos) << out_of_range;
  EXPECT_NE(out_of_range.find("robots.anymal_c.mpc.friction"), std::string::npos) << out_of_range;
  const std::string unknown = load_error("robots:\n  anymal_c:\n    mpc:\n      friction: 0.5\n      iterations: 1\n      gain: 2\n");
  EXPECT_NE(unknown.find("gain"), std::string::npos) << unknown;
  const std::string clearance = load_error("robots:\n  anymal_c:\n    mpc:\n      friction: 0.5\n      iterations: 1\n      swing_clearance: -0.1\n");
  EXPECT_NE(clearance.find("robots.anymal_c.mpc.swing_clearance"), std::string::npos) << clearance;
  const std::string planned = load_error("robots:\n  anymal_c:\n    mpc:\n      friction: 0.5\n      iterations: 1\n      track_planned_swings: 2\n");
  EXPECT_NE(planned.find("robots.anymal_c.mpc.track_planned_swings"), std::string::npos) << planned;
  const std::string speed = load_error("robots:\n  anymal_c:\n    mpc:\n      friction: 0.5\n      iterations: 1\n      max_swing_speed: -1\n");
  EXPECT_NE(speed.find("robots.anymal_c.mpc.max_swing_speed"), std::string::npos) << speed;
  const std::string missing = load_error("robots:\n  anymal_c:\n    mpc:\n      friction: 0.5\n");
  EXPECT_NE(missing.find("iterations"), std::string::npos) << missing;
}

TEST(MpcConfigFile, TrackPlannedSwingsChoosesTheWbcsSwingTargets) {
  const auto load = [](const std::string& line) {
    return load_mpc_config(write("control_swings.yaml", "robots:\n  go2:\n    mpc:\n      friction: 0.3\n      iterations: 1\n" + line), "go2");
  };
  EXPECT_FALSE(load("      track_planned_swings: true\n").swing_from_solution);
  EXPECT_TRUE(load("      track_planned_swings: false\n").swing_from_solution);
  EXPECT_EQ(load("").swing_from_solution, MpcConfig{}.swing_from_solution) << "not given: the default";
}

TEST(MpcConfigFile, FootholdWeightGoesToTheOcp) {
  const auto text = [](const std::string& line) {
    return "robots:\n  go2:\n    mpc:\n      friction: 0.3\n      iterations: 1\n" + line;
  };
  EXPECT_DOUBLE_EQ(load_mpc_config(write("control_foothold.yaml", text("      foothold_weight: 5000\n")), "go2").weights.foothold, 5000.0);
  EXPECT_DOUBLE_EQ(load_mpc_config(write("control_foothold.yaml", text("")), "go2").weights.foothold, OcpWeights{}.foothold);
  const std::string bad = load_error(text("      foothold_weight: -1\n"), "go2");
  EXPECT_NE(bad.find("robots.go2.mpc.foothold_weight"), std::string::npos) << bad;
}

TEST(MpcConfigFile, StateWeightsGoToTheirSlotsOfQ) {
  const std::string file = write("control_weights.yaml",
                                 "robots:\n  go2:\n    mpc:\n      friction: 0.3\n      iterations: 1\n      state_weights:\n"
                                 "        com_velocity: [100, 200, 30]\n        base_orientation: [1, 2, 3]\n        joints: 7\n");
  const MpcConfig c = load_mpc_config(file, "go2");
  const auto& Q = c.weights.Q;
  EXPECT_DOUBLE_EQ(Q[kIdxVcom], 100.0);
  EXPECT_DOUBLE_EQ(Q[kIdxVcom + 1], 200.0);
  EXPECT_DOUBLE_EQ(Q[kIdxEuler + 2], 3.0);
  for (int j = 0; j < 12; ++j) EXPECT_DOUBLE_EQ(Q[static_cast<std::size_t>(kIdxJoints + j)], 7.0);
  EXPECT_DOUBLE_EQ(Q[kIdxPos], OcpWeights{}.Q[kIdxPos]) << "a key not given keeps the default";
  EXPECT_DOUBLE_EQ(Q[kIdxMom + 1], OcpWeights{}.Q[kIdxMom + 1]);
  const std::string bad = load_error("robots:\n  anymal_c:\n    mpc:\n      friction: 0.3\n      iterations: 1\n      state_weights:\n"
                                     "        base_position: [1, 2]\n");
  EXPECT_NE(bad.find("state_weights.base_position"), std::string::npos) << bad;
}

}  // namespace
}  // namespace quadpips::control::mpc
