// hal/driver: reading joint limits (robot YAML or inline) and the command check both drivers use.
#include "hal/driver/command_limits.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

#include "common/testing/alloc_counter.hpp"
#include "hal/driver/logical_epoch.hpp"
#include "common/testing/source_tree.hpp"

using namespace quadpips;
using hal::CommandCheck;

namespace {

std::string source_dir() { return ::quadpips::testing::source_dir(); }

hal::CommandLimits table_limits() {
  const auto n = config::Node::load_string(R"(
joint_limits:
  q_min: [-1, -1.5, -2.7, -1, -1.5, -2.7, -1, -0.5, -2.7, -1, -0.5, -2.7]
  q_max: [1, 3.4, -0.8, 1, 3.4, -0.8, 1, 4.5, -0.8, 1, 4.5, -0.8]
  dq_max: [30, 30, 20, 30, 30, 20, 30, 30, 20, 30, 30, 20]
  tau_max: [23, 23, 35, 23, 23, 35, 23, 23, 35, 23, 23, 35]
kp_max: 100
kd_max: 8
)",
                                           "limits.yaml");
  return hal::read_command_limits(n);
}

msg::JointCommand standing() {
  msg::JointCommand c;
  c.mode = msg::CommandMode::kActive;
  for (std::size_t j = 0; j < msg::kJoints; ++j) {
    const std::size_t k = j % 3;
    c.q[j] = k == 0 ? 0.0 : (k == 1 ? 0.9 : -1.8);
    c.kp[j] = 60;
    c.kd[j] = 5;
  }
  return c;
}

}  // namespace

TEST(CommandLimits, InlineTable) {
  const auto l = table_limits();
  EXPECT_DOUBLE_EQ(l.joint[7].q_min, -0.5);
  EXPECT_DOUBLE_EQ(l.joint[7].q_max, 4.5);
  EXPECT_DOUBLE_EQ(l.joint[2].dq_max, 20);
  EXPECT_DOUBLE_EQ(l.joint[11].tau_max, 35);
  EXPECT_DOUBLE_EQ(l.kp_max, 100);
  EXPECT_DOUBLE_EQ(l.kd_max, 8);
}

TEST(CommandLimits, FromRobotYaml) {
  // The Go2 description's URDF limits (ROBOTS.md): hip +-1.0472, hind thigh -0.5236..4.5379.
  const auto n =
      config::Node::load_string("robot: " + source_dir() + "/config/robots/go2.yaml\n", "go2.yaml");
  const auto l = hal::read_command_limits(n);
  EXPECT_NEAR(l.joint[0].q_max, 1.0472, 1e-4);
  EXPECT_NEAR(l.joint[7].q_min, -0.5236, 1e-4);
  EXPECT_NEAR(l.joint[7].q_max, 4.5379, 1e-4);
  EXPECT_NEAR(l.joint[2].q_max, -0.83776, 1e-4);
  EXPECT_GT(l.joint[2].tau_max, 30.0);
}

TEST(CommandLimits, ErrorsNameTheKey) {
  const auto both = config::Node::load_string("robot: x.yaml\njoint_limits: {}\n", "both.yaml");
  try {
    hal::read_command_limits(both);
    FAIL() << "expected a ConfigError";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("exactly one of 'robot'"), std::string::npos) << e.what();
  }
  const auto short_list = config::Node::load_string(
      "joint_limits: {q_min: [0], q_max: [1], dq_max: [1], tau_max: [1]}\n", "short.yaml");
  try {
    hal::read_command_limits(short_list);
    FAIL() << "expected a ConfigError";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("joint_limits.q_min"), std::string::npos) << e.what();
  }
}

TEST(CommandCheck, AcceptsAndRefuses) {
  const auto l = table_limits();
  msg::JointCommand c = standing();
  EXPECT_EQ(hal::check_command(c, l), CommandCheck::kOk);

  auto with = [&](auto edit) {
    msg::JointCommand x = standing();
    edit(x);
    return hal::check_command(x, l);
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(with([&](auto& x) { x.q[4] = nan; }), CommandCheck::kNonFinite);
  EXPECT_EQ(with([&](auto& x) { x.tau_ff[11] = std::numeric_limits<double>::infinity(); }),
            CommandCheck::kNonFinite);
  EXPECT_EQ(with([](auto& x) { x.q[0] = 1.2; }), CommandCheck::kPositionLimit);
  EXPECT_EQ(with([](auto& x) {
              x.q[0] = 1.2;
              x.kp[0] = 0;
            }),
            CommandCheck::kOk);  // q unused at kp 0
  EXPECT_EQ(with([](auto& x) { x.dq[2] = 25; }), CommandCheck::kVelocityLimit);
  EXPECT_EQ(with([](auto& x) {
              x.dq[2] = 25;
              x.kd[2] = 0;
            }),
            CommandCheck::kOk);
  EXPECT_EQ(with([](auto& x) { x.tau_ff[1] = -24; }), CommandCheck::kTorqueLimit);
  EXPECT_EQ(with([](auto& x) { x.kp[5] = 101; }), CommandCheck::kGainLimit);
  EXPECT_EQ(with([](auto& x) { x.kd[5] = -1; }), CommandCheck::kGainLimit);
  EXPECT_EQ(with([](auto& x) { x.mode = static_cast<msg::CommandMode>(7); }), CommandCheck::kBadMode);

  // Going limp is never refused; damping checks only kd.
  EXPECT_EQ(with([&](auto& x) {
              x.mode = msg::CommandMode::kPassive;
              x.q[0] = nan;
              x.kd[0] = nan;
            }),
            CommandCheck::kOk);
  EXPECT_EQ(with([&](auto& x) {
              x.mode = msg::CommandMode::kDamp;
              x.q[0] = nan;
            }),
            CommandCheck::kOk);
  EXPECT_EQ(with([&](auto& x) {
              x.mode = msg::CommandMode::kDamp;
              x.kd[3] = nan;
            }),
            CommandCheck::kNonFinite);
  EXPECT_EQ(with([&](auto& x) {
              x.mode = msg::CommandMode::kDamp;
              x.kd[3] = 9;
            }),
            CommandCheck::kGainLimit);
}

TEST(CommandCheck, AllocationFree) {
  const auto l = table_limits();
  const msg::JointCommand c = standing();
  quadpips::testing::AllocationCounter a;
  int ok = 0;
  for (int i = 0; i < 100; ++i) ok += hal::check_command(c, l) == CommandCheck::kOk ? 1 : 0;
  EXPECT_EQ(a.count(), 0u);
  EXPECT_EQ(ok, 100);
}

TEST(LogicalEpoch, SmallestOffsetWins) {
  hal::LogicalEpoch e;
  EXPECT_FALSE(e.known());
  EXPECT_EQ(e.to_logical(12345), 12345);  // unknown: stays monotonic
  e.observe(0);                           // "tick 0 is now"
  ASSERT_TRUE(e.known());
  const TimeNs t = e.to_logical(monotonic_now());
  EXPECT_GE(t, 0);
  EXPECT_LT(t, 100 * kNsPerMs);
  e.observe(-kNsPerSec);  // a later (impossible) observation with a larger offset is ignored
  EXPECT_LT(e.to_logical(monotonic_now()), kNsPerSec / 2);
}
