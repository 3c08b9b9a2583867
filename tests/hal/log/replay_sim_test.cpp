// hal/log end to end: a simulated run (hal/sim) recorded through RecordingHal and replayed
// through ReplayHal with the same controller writes the same commands bit for bit; a perturbed
// controller is caught at the tick, field and joint where it first differs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <memory>

#include "hal/log/recording_hal.hpp"
#include "hal/log/replay_hal.hpp"
#include "hal/sim/sim_hal.hpp"
#include "log_test_util.hpp"
#include "common/testing/source_tree.hpp"

namespace quadpips::hal {
namespace {

constexpr std::int64_t kTicks = 400;  // 0.4 s: 12 depth frames at 30 Hz

std::string source_dir() { return ::quadpips::testing::source_dir(); }

SimConfig sim_config() {
  SimConfig c;
  c.robot_yaml = source_dir() + "/config/robots/go2.yaml";
  c.world_yaml = source_dir() + "/config/worlds/go2/flat.yaml";
  c.seed = 5;  // noisy sensors: the replay must serve the very samples, not a re-simulation
  c.labels = false;
  return c;
}

// A fixed PD stance in torque (tau_ff = kp (q_nom - q) - kd dq) from the snapshot, plus a small
// term from the newest depth frame, so both streams feed the command.
struct StanceController {
  msg::Joints q_nom{}, kp{}, kd{};
  std::int64_t perturb_from = -1;  // from this tick on, joint 7's torque is off by 1e-12 N m
  std::int64_t skip_tick = -1;     // writes nothing at this tick
  bool operator()(std::int64_t k, const msg::SensorSnapshot& s, const msg::DepthImage* d, msg::JointCommand& c) const {
    if (k == skip_tick) return false;
    c.t_sample = s.t_sample;
    c.mode = msg::CommandMode::kActive;
    double mean_depth = 0;
    if (d != nullptr) {
      const std::size_t n = static_cast<std::size_t>(d->width) * static_cast<std::size_t>(d->height);
      std::size_t valid = 0;
      for (std::size_t i = 0; i < n; i += 97) {
        if (std::isfinite(d->depth[i])) {
          mean_depth += static_cast<double>(d->depth[i]);
          ++valid;
        }
      }
      if (valid > 0) mean_depth /= static_cast<double>(valid);
    }
    for (std::size_t j = 0; j < msg::kJoints; ++j) {
      c.q[j] = q_nom[j];
      c.tau_ff[j] = kp[j] * (q_nom[j] - s.q[j]) - kd[j] * s.dq[j] + 1e-3 * mean_depth;
    }
    if (perturb_from >= 0 && k >= perturb_from) c.tau_ff[7] += 1e-12;
    return true;
  }
};

class ReplaySim : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    path_ = new std::string(testing::temp_log("sim_run"));
    auto sim = make_sim_hal(sim_config());
    const auto& r = sim->simulator().robot();
    for (std::size_t j = 0; j < msg::kJoints; ++j) {
      ctrl_.q_nom[j] = r.nominal_joints[j];
      ctrl_.kp[j] = r.kp[j % msg::kJointsPerLeg];
      ctrl_.kd[j] = r.kd[j % msg::kJointsPerLeg];
    }
    RecordingOptions o;
    o.mode = RecordingOptions::Mode::kSynchronous;
    o.meta.robot = r.name;
    o.meta.seed = 5;
    RecordingHal rec(*sim, *path_, o);
    recorded_ = new testing::Trace(testing::drive(rec, kTicks, ctrl_));
    stats_ = rec.stop();
  }
  static void TearDownTestSuite() {
    delete recorded_;
    delete path_;
  }
  static std::string* path_;
  static testing::Trace* recorded_;
  static StanceController ctrl_;
  static RecordingStats stats_;
};
std::string* ReplaySim::path_ = nullptr;
testing::Trace* ReplaySim::recorded_ = nullptr;
StanceController ReplaySim::ctrl_{};
RecordingStats ReplaySim::stats_{};

TEST_F(ReplaySim, TheRecordingIsWhole) {
  EXPECT_EQ(stats_.total_dropped(), 0u);
  EXPECT_EQ(recorded_->sensors.size(), static_cast<std::size_t>(kTicks));
  EXPECT_EQ(recorded_->ground_truth.size(), static_cast<std::size_t>(kTicks));
  EXPECT_GE(recorded_->depth.size(), 11u);
  EXPECT_EQ(recorded_->commands.size(), static_cast<std::size_t>(kTicks));
  ReplayHal replay(*path_);
  EXPECT_EQ(replay.header().meta.backend, "sim");
  EXPECT_EQ(replay.header().meta.robot, "go2");
  EXPECT_TRUE(replay.complete());
  EXPECT_EQ(replay.last_time(), (kTicks - 1) * kNsPerMs);
  EXPECT_EQ(replay.end().inner.commands, static_cast<std::uint64_t>(kTicks));
}

TEST_F(ReplaySim, SameControllerZeroMismatches) {
  ReplayHal replay(*path_);
  const testing::Trace t = testing::drive(replay, kTicks, ctrl_);
  const ReplayReport r = replay.report();
  EXPECT_EQ(r.commands_written, static_cast<std::uint64_t>(kTicks));
  EXPECT_EQ(r.matches, static_cast<std::uint64_t>(kTicks));
  EXPECT_EQ(r.mismatches, 0u) << r.summary();
  EXPECT_TRUE(r.identical());
  ASSERT_EQ(t.sensors.size(), recorded_->sensors.size());
  for (std::size_t i = 0; i < t.sensors.size(); ++i) {
    ASSERT_EQ(t.sensors[i].first, recorded_->sensors[i].first);
    ASSERT_TRUE(testing::same(t.sensors[i].second, recorded_->sensors[i].second)) << i;
    ASSERT_TRUE(testing::same(t.ground_truth[i].second, recorded_->ground_truth[i].second)) << i;
  }
  EXPECT_EQ(t.depth, recorded_->depth);
}

TEST_F(ReplaySim, PerturbedControllerCaughtAtItsFirstTick) {
  ReplayHal replay(*path_);
  StanceController c = ctrl_;
  c.perturb_from = 137;
  testing::drive(replay, kTicks, c);
  const ReplayReport r = replay.report();
  EXPECT_EQ(r.matches, 137u);
  EXPECT_EQ(r.mismatches, static_cast<std::uint64_t>(kTicks - 137));
  EXPECT_EQ(r.differing, r.mismatches);
  ASSERT_TRUE(r.have_first);
  EXPECT_EQ(r.first.time, 137 * kNsPerMs);
  EXPECT_STREQ(r.first.field, "tau_ff");
  EXPECT_EQ(r.first.joint, 7);
  EXPECT_NEAR(r.first.replayed - r.first.recorded, 1e-12, 1e-15) << "the perturbation itself (to rounding)";
  EXPECT_NE(r.summary().find("first mismatch: t=0.137 s, tau_ff joint 7"), std::string::npos) << r.summary();
}

TEST_F(ReplaySim, MissingAndUnexpectedCommands) {
  {
    ReplayHal replay(*path_);
    StanceController c = ctrl_;
    c.skip_tick = 60;
    testing::drive(replay, kTicks, c);
    const ReplayReport r = replay.report();
    EXPECT_EQ(r.missing, 1u);
    EXPECT_EQ(r.mismatches, 1u);
    EXPECT_EQ(r.matches, static_cast<std::uint64_t>(kTicks - 1));
    EXPECT_EQ(r.first.time, 60 * kNsPerMs);
    EXPECT_STREQ(r.first.field, "missing");
  }
  {
    ReplayHal replay(*path_);
    testing::drive(replay, 50, ctrl_);
    replay.write_command(msg::JointCommand{});  // a second command at tick 49
    const ReplayReport r = replay.report();
    EXPECT_EQ(r.unexpected, 1u);
    EXPECT_EQ(r.first.time, 49 * kNsPerMs);
    EXPECT_STREQ(r.first.field, "unexpected");
    EXPECT_EQ(r.missing, 0u) << "ticks after 49 are not due yet";
  }
}

}  // namespace
}  // namespace quadpips::hal
