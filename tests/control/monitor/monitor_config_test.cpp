// control/monitor load_monitor_tunables: config/control.yaml as shipped, and bad files named by
// file, line and key.
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "common/config/config.hpp"
#include "common/testing/source_tree.hpp"
#include "control/monitor/monitor.hpp"

namespace quadpips::control {
namespace {

std::string write(const std::string& text) {
  const std::string path = ::testing::TempDir() + "monitor_config_test.yaml";
  std::ofstream(path) << text;
  return path;
}

TEST(MonitorConfigFile, ReadsBothRobotsAsConfigured) {
  const std::string file = quadpips::testing::source_path("config/control.yaml");
  for (const char* robot : {"go2", "anymal_c"}) {
    const MonitorTunables t = load_monitor_tunables(file, robot);
    EXPECT_DOUBLE_EQ(t.resume_after, 0.5) << robot;
    EXPECT_EQ(t.max_resumes, 5u) << robot;
    EXPECT_DOUBLE_EQ(t.joint_velocity_factor, MonitorTunables{}.joint_velocity_factor) << robot;
    EXPECT_EQ(t.limit_samples, MonitorTunables{}.limit_samples) << robot;
  }
}

TEST(MonitorConfigFile, AMissingBlockKeepsTheDefaultsAndBadKeysAreNamed) {
  const MonitorTunables none = load_monitor_tunables(write("robots:\n  go2:\n    mpc: {friction: 0.3, iterations: 1}\n"), "go2");
  EXPECT_DOUBLE_EQ(none.resume_after, 0.0) << "no block: a hold latches, as before";
  const auto error = [](const std::string& text, const char* robot = "go2") -> std::string {
    try {
      (void)load_monitor_tunables(write(text), robot);
    } catch (const config::ConfigError& e) {
      return e.what();
    }
    return "";
  };
  const std::string range = error("robots:\n  go2:\n    monitor:\n      resume_after: -1\n");
  EXPECT_NE(range.find("monitor_config_test.yaml:4"), std::string::npos) << range;
  EXPECT_NE(range.find("robots.go2.monitor.resume_after"), std::string::npos) << range;
  const std::string unknown = error("robots:\n  go2:\n    monitor:\n      resume: 1\n");
  EXPECT_NE(unknown.find("resume"), std::string::npos) << unknown;
  EXPECT_NE(error("robots:\n  go2: {}\n", "spot").find("no robot 'spot'"), std::string::npos);
}

}  // namespace
}  // namespace quadpips::control
