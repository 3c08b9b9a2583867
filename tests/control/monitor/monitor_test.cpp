#include "control/monitor/monitor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "common/testing/alloc_counter.hpp"

namespace quadpips::control {
namespace {

using msg::MonitorCause;
using msg::SafetyAction;

MonitorConfig config() {
  MonitorConfig c;
  c.max_joint_torque.fill(30.0);
  c.hold_kp.fill(60.0);
  c.hold_kd.fill(3.0);
  c.damp_kd.fill(2.0);
  c.nominal_q = {0, 0.9, -1.8, 0, 0.9, -1.8, 0, 0.9, -1.8, 0, 0.9, -1.8};
  return c;
}

// A healthy standing snapshot at time t; the IMU jitters like a real one.
msg::SensorSnapshot healthy(TimeNs t) {
  msg::SensorSnapshot s;
  s.t_sample = t;
  for (std::size_t j = 0; j < msg::kJoints; ++j) s.q[j] = 0.1 * static_cast<double>(j % 3);
  s.imu.orientation = {1, 0, 0, 0};
  s.imu.gyro = {1e-4 * std::sin(static_cast<double>(t)), 0, 0};
  s.imu.accel = {0, 0, 9.81 + 1e-3 * std::cos(static_cast<double>(t) * 1e-6)};
  return s;
}

struct Harness {
  explicit Harness(const MonitorConfig& c = config()) : mon(c) {}
  SafetyMonitor mon;
  msg::SensorSnapshot snap;
  TimeNs t = 0;
  bool stop = false;  // the operator's stop request
  std::array<bool, msg::kLegs> contact{true, true, true, true};  // the tracked reference's
  msg::BaseState state{};  // at rest
  bool with_state = true;  // false: no estimate (the stop cannot tell the robot is at rest)
  const msg::DepthHealth* depth = nullptr;  // the camera task's health check
  msg::SafetyStatus tick(bool fresh = true, std::uint32_t overruns = 0) {
    t += kNsPerMs;
    MonitorInput in;
    in.now = t;
    in.snapshot_fresh = fresh;
    in.snapshot = &snap;
    in.control_overrun_streak = overruns;
    in.stop_requested = stop;
    in.reference_contact = contact;
    state.valid = true;
    in.state = with_state ? &state : nullptr;
    in.depth = depth;
    return mon.step(in);
  }
  void run_healthy(int ms) {
    for (int i = 0; i < ms; ++i) {
      snap = healthy(t + kNsPerMs);
      tick();
    }
  }
};

TEST(SafetyMonitor, HealthyRobotTriggersNothing) {
  Harness h;
  h.run_healthy(2000);
  EXPECT_EQ(h.mon.action(), SafetyAction::kNone);
  EXPECT_EQ(h.mon.triggers(), 0u);
  msg::JointCommand cmd;
  EXPECT_FALSE(h.mon.safe_command(cmd)) << "no override while healthy";
}

TEST(SafetyMonitor, NanJointHoldsStanceAndDampsOnlyThatJoint) {
  Harness h;
  h.run_healthy(100);
  const msg::Joints good_q = h.snap.q;
  for (int i = 0; i < 100; ++i) {  // persistent fault: one event, not one per step
    h.snap = healthy(h.t + kNsPerMs);
    h.snap.q[4] = std::numeric_limits<double>::quiet_NaN();
    h.tick();
  }
  EXPECT_EQ(h.mon.action(), SafetyAction::kHoldStance);
  EXPECT_EQ(h.mon.count(MonitorCause::kNotANumber), 1u);
  std::array<MonitorEvent, SafetyMonitor::kLogCapacity> ev{};
  ASSERT_EQ(h.mon.events(ev), 1u);
  EXPECT_EQ(ev[0].cause, MonitorCause::kNotANumber);
  EXPECT_EQ(ev[0].joint, 4);
  msg::JointCommand cmd;
  ASSERT_TRUE(h.mon.safe_command(cmd));
  EXPECT_EQ(cmd.mode, msg::CommandMode::kActive);
  EXPECT_EQ(cmd.kp[4], 0.0) << "a joint without a reading is damped, not servoed to garbage";
  EXPECT_GT(cmd.kd[4], 0.0);
  EXPECT_EQ(cmd.kp[0], 60.0);
  for (std::size_t j = 0; j < msg::kJoints; ++j) {
    EXPECT_TRUE(std::isfinite(cmd.q[j]));
    if (j != 4) {
      EXPECT_EQ(cmd.q[j], good_q[j]) << "hold the last good configuration";
    }
  }
}

TEST(SafetyMonitor, FrozenImuIsDetected) {
  Harness h;
  h.run_healthy(10);
  const msg::SensorSnapshot frozen = h.snap;
  for (int i = 0; i < 49; ++i) {
    h.snap = frozen;
    h.snap.t_sample = h.t + kNsPerMs;
    h.tick();
  }
  EXPECT_EQ(h.mon.action(), SafetyAction::kNone) << "49 identical samples are still tolerated";
  h.snap.t_sample = h.t + kNsPerMs;
  h.tick();
  EXPECT_EQ(h.mon.action(), SafetyAction::kHoldStance);
  EXPECT_EQ(h.mon.count(MonitorCause::kFrozenImu), 1u);
}

TEST(SafetyMonitor, MissingSnapshotsHoldThenRecoverWithoutDamping) {
  Harness h;
  h.run_healthy(100);
  for (int i = 0; i < 50; ++i) h.tick(false);  // 50 ms without snapshots
  EXPECT_EQ(h.mon.action(), SafetyAction::kHoldStance);
  EXPECT_EQ(h.mon.count(MonitorCause::kStaleSnapshot), 1u);
  h.run_healthy(3000);  // data back, robot upright: the hold stands (latched), no damping
  EXPECT_EQ(h.mon.action(), SafetyAction::kHoldStance);
  h.mon.reset();
  h.run_healthy(10);
  EXPECT_EQ(h.mon.action(), SafetyAction::kNone);
}

TEST(SafetyMonitor, TippingThatHoldCannotStopEndsInDamping) {
  Harness h;
  h.run_healthy(100);
  const double roll = 0.8;  // beyond max_roll 0.6
  for (int i = 0; i < 1200; ++i) {
    h.snap = healthy(h.t + kNsPerMs);
    h.snap.imu.orientation = {std::cos(roll / 2), std::sin(roll / 2), 0, 0};
    h.tick();
    if (i == 10) {
      EXPECT_EQ(h.mon.action(), SafetyAction::kHoldStance);
    }
  }
  EXPECT_EQ(h.mon.action(), SafetyAction::kDamp);
  EXPECT_EQ(h.mon.count(MonitorCause::kAttitude), 1u);
  msg::JointCommand cmd;
  ASSERT_TRUE(h.mon.safe_command(cmd));
  EXPECT_EQ(cmd.mode, msg::CommandMode::kDamp);
  for (std::size_t j = 0; j < msg::kJoints; ++j) EXPECT_EQ(cmd.kp[j], 0.0);
}

// Ctrl-C on a healthy, upright robot: hold the stance (stiff, at the joints of the moment), then
// damp after stop_hold although nothing is wrong, once, and stay damped through reset().
TEST(SafetyMonitor, OperatorStopHoldsThenDamps) {
  Harness h;
  h.run_healthy(100);
  const msg::Joints q_at_stop = h.snap.q;
  h.stop = true;
  h.run_healthy(1);
  EXPECT_EQ(h.mon.action(), SafetyAction::kHoldStance);
  EXPECT_TRUE(h.mon.stopping());
  msg::JointCommand cmd;
  ASSERT_TRUE(h.mon.safe_command(cmd));
  EXPECT_EQ(cmd.mode, msg::CommandMode::kActive);
  for (std::size_t j = 0; j < msg::kJoints; ++j) {
    EXPECT_EQ(cmd.kp[j], 60.0);
    EXPECT_DOUBLE_EQ(cmd.q[j], q_at_stop[j]);
  }
  h.run_healthy(990);  // still inside stop_hold (1 s): holding, although the robot is settled
  EXPECT_EQ(h.mon.action(), SafetyAction::kHoldStance);
  h.run_healthy(20);
  EXPECT_EQ(h.mon.action(), SafetyAction::kDamp);
  ASSERT_TRUE(h.mon.safe_command(cmd));
  EXPECT_EQ(cmd.mode, msg::CommandMode::kDamp);
  EXPECT_EQ(h.mon.count(MonitorCause::kOperatorStop), 1u);  // one event, not one per step
  h.mon.reset();
  h.run_healthy(10);
  EXPECT_EQ(h.mon.action(), SafetyAction::kDamp);
  std::array<MonitorEvent, SafetyMonitor::kLogCapacity> ev;
  const std::size_t n = h.mon.events(ev);
  ASSERT_EQ(n, 2u);
  EXPECT_EQ(ev[0].cause, MonitorCause::kOperatorStop);
  EXPECT_EQ(ev[0].action, SafetyAction::kHoldStance);
  EXPECT_EQ(ev[1].action, SafetyAction::kDamp);
  EXPECT_STREQ(cause_name(MonitorCause::kOperatorStop), "operator_stop");
}

// Mid-swing (a trot: two feet up) or walking, the stop lets the controller land the step and stop,
// and holds the stance the robot comes to rest in (before: it froze the joints with two feet in
// the air or at 0.5 m/s, and the Go2 fell); a robot that does not come to rest is held after
// stop_wait all the same.
TEST(SafetyMonitor, OperatorStopWaitsForTheFeetToBeDown) {
  Harness h;
  h.run_healthy(100);
  h.contact = {false, true, true, false};
  h.stop = true;
  h.state.linear_velocity = {0.5, 0, 0};
  h.run_healthy(200);
  EXPECT_EQ(h.mon.action(), SafetyAction::kNone);
  EXPECT_TRUE(h.mon.stopping());
  EXPECT_EQ(h.mon.count(MonitorCause::kOperatorStop), 0u);
  h.contact = {true, true, true, true};
  h.run_healthy(200);
  EXPECT_EQ(h.mon.action(), SafetyAction::kNone) << "all feet down, still walking";
  h.state.linear_velocity = {0.02, 0.01, 0};
  const msg::Joints q_down = healthy(h.t + kNsPerMs).q;
  h.run_healthy(1);
  EXPECT_EQ(h.mon.action(), SafetyAction::kHoldStance);
  msg::JointCommand cmd;
  ASSERT_TRUE(h.mon.safe_command(cmd));
  for (std::size_t j = 0; j < msg::kJoints; ++j) EXPECT_DOUBLE_EQ(cmd.q[j], q_down[j]);
  h.run_healthy(1000);  // stop_hold counts from the hold, not from the request
  EXPECT_EQ(h.mon.action(), SafetyAction::kDamp);

  Harness never;
  never.run_healthy(10);
  never.contact = {true, false, false, true};
  never.stop = true;
  never.run_healthy(999);
  EXPECT_EQ(never.mon.action(), SafetyAction::kNone);
  never.run_healthy(2);
  EXPECT_EQ(never.mon.action(), SafetyAction::kHoldStance);

  Harness blind;  // all feet down but no estimate: at rest cannot be told, the hold waits stop_wait
  blind.with_state = false;
  blind.run_healthy(10);
  blind.stop = true;
  blind.run_healthy(999);
  EXPECT_EQ(blind.mon.action(), SafetyAction::kNone);
  blind.run_healthy(2);
  EXPECT_EQ(blind.mon.action(), SafetyAction::kHoldStance);
}

TEST(SafetyMonitor, JointVelocityTorqueAndOverrunStreak) {
  Harness h;
  h.run_healthy(10);
  h.snap = healthy(h.t + kNsPerMs);
  h.snap.dq[2] = 40.0;
  h.snap.tau[7] = -45.0;
  h.tick(true, 3);
  EXPECT_EQ(h.mon.count(MonitorCause::kJointVelocity), 1u);
  EXPECT_EQ(h.mon.count(MonitorCause::kJointTorque), 1u);
  EXPECT_EQ(h.mon.count(MonitorCause::kOverrunStreak), 0u);
  h.snap = healthy(h.t + kNsPerMs);
  h.tick(true, 10);
  EXPECT_EQ(h.mon.count(MonitorCause::kOverrunStreak), 1u);
}

// With limit_samples, a joint rate (or torque) beyond its limit must last that many snapshots to
// count: a swing's 9 ms overshoot holds nothing, a 10 ms one is a fault.
TEST(SafetyMonitor, RateOrTorqueBeyondItsLimitCountsOnlyWhenItLasts) {
  MonitorConfig c = config();
  c.limit_samples = 10;
  for (const int lasting : {9, 10}) {
    SafetyMonitor mon(c);
    msg::SensorSnapshot snap;
    TimeNs t = 0;
    auto tick = [&](double dq, double tau) {
      t += kNsPerMs;
      snap = healthy(t);
      snap.dq[5] = dq;
      snap.tau[7] = tau;
      MonitorInput in;
      in.now = t;
      in.snapshot_fresh = true;
      in.snapshot = &snap;
      return mon.step(in);
    };
    for (int i = 0; i < 10; ++i) tick(0.0, 0.0);
    for (int i = 0; i < lasting; ++i) tick(40.0, -45.0);
    for (int i = 0; i < 10; ++i) tick(0.0, 0.0);
    const std::uint64_t expected = lasting >= 10 ? 1u : 0u;
    EXPECT_EQ(mon.count(MonitorCause::kJointVelocity), expected) << lasting << " ms";
    EXPECT_EQ(mon.count(MonitorCause::kJointTorque), expected) << lasting << " ms";
    EXPECT_EQ(mon.action() == msg::SafetyAction::kNone, lasting < 10) << lasting << " ms";
  }
}

MonitorConfig resuming() {
  MonitorConfig c = config();
  c.resume_after = 500 * kNsPerMs;
  c.max_resumes = 2;
  return c;
}

// A transient fault holds the stance; once nothing has been active and the robot settled and at
// rest for resume_after, the walk resumes (action none), and the joint it damped is servoed again.
TEST(SafetyMonitor, TransientFaultResumesOnceClearForResumeAfter) {
  Harness h(resuming());
  h.run_healthy(100);
  for (int i = 0; i < 50; ++i) {  // 50 ms of a NaN joint
    h.snap = healthy(h.t + kNsPerMs);
    h.snap.q[4] = std::numeric_limits<double>::quiet_NaN();
    h.tick();
  }
  EXPECT_EQ(h.mon.action(), SafetyAction::kHoldStance);
  h.run_healthy(499);
  EXPECT_EQ(h.mon.action(), SafetyAction::kHoldStance) << "clear for 499 ms: still holding";
  h.run_healthy(2);
  EXPECT_EQ(h.mon.action(), SafetyAction::kNone) << "clear for 500 ms: resumed";
  EXPECT_EQ(h.mon.resumes(), 1u);
  std::array<MonitorEvent, SafetyMonitor::kLogCapacity> ev{};
  ASSERT_EQ(h.mon.events(ev), 2u);
  EXPECT_EQ(ev[1].cause, MonitorCause::kNotANumber) << "the resume names the cause it held for";
  EXPECT_EQ(ev[1].action, SafetyAction::kNone);
  EXPECT_NEAR(ev[1].value, 0.55, 0.01) << "held 50 ms of fault + 500 ms clear";
  msg::JointCommand cmd;
  EXPECT_FALSE(h.mon.safe_command(cmd)) << "the controller's command stands again";
}

// What keeps a hold from resuming: a cause still active, an attitude not settled, a base still
// moving, an operator stop; and after max_resumes the next hold latches.
TEST(SafetyMonitor, HoldResumesOnlyWhenClearSettledAtRestAndWithinMaxResumes) {
  {  // persistent: the cause never clears
    Harness h(resuming());
    h.run_healthy(100);
    for (int i = 0; i < 3000; ++i) {
      h.snap = healthy(h.t + kNsPerMs);
      h.snap.q[4] = std::numeric_limits<double>::quiet_NaN();
      h.tick();
    }
    EXPECT_EQ(h.mon.action(), SafetyAction::kHoldStance);
    EXPECT_EQ(h.mon.resumes(), 0u);
  }
  {  // the base still moving (0.2 m/s): not at rest
    Harness h(resuming());
    h.run_healthy(100);
    for (int i = 0; i < 30; ++i) h.tick(false);  // stale snapshots: hold
    ASSERT_EQ(h.mon.action(), SafetyAction::kHoldStance);
    h.state.linear_velocity = {0.2, 0.0, 0.0};
    h.run_healthy(2000);
    EXPECT_EQ(h.mon.action(), SafetyAction::kHoldStance);
    h.state.linear_velocity = {0.01, 0.0, 0.0};
    h.run_healthy(600);
    EXPECT_EQ(h.mon.action(), SafetyAction::kNone) << "at rest: resumed";
  }
  {  // tilted beyond settle_factor x max_pitch (0.3 rad) but inside max_pitch: not settled
    Harness h(resuming());
    h.run_healthy(100);
    for (int i = 0; i < 30; ++i) h.tick(false);
    const double pitch = 0.4;
    for (int i = 0; i < 900; ++i) {  // inside hold_timeout: no damping yet
      h.snap = healthy(h.t + kNsPerMs);
      h.snap.imu.orientation = {std::cos(pitch / 2), 0, std::sin(pitch / 2), 0};
      h.tick();
    }
    EXPECT_EQ(h.mon.action(), SafetyAction::kHoldStance);
  }
  {  // after max_resumes (2), the third hold latches
    Harness h(resuming());
    h.run_healthy(100);
    for (int k = 0; k < 3; ++k) {
      for (int i = 0; i < 30; ++i) h.tick(false);
      h.run_healthy(1000);
    }
    EXPECT_EQ(h.mon.resumes(), 2u);
    EXPECT_EQ(h.mon.count(MonitorCause::kStaleSnapshot), 3u);
    EXPECT_EQ(h.mon.action(), SafetyAction::kHoldStance);
  }
  {  // an operator stop never resumes: it damps
    Harness h(resuming());
    h.run_healthy(100);
    h.stop = true;
    h.run_healthy(3000);
    EXPECT_EQ(h.mon.resumes(), 0u);
    EXPECT_EQ(h.mon.action(), SafetyAction::kDamp);
  }
}

// A joint past its rate limit with the sensors healthy: the controller stands the robot (kStand,
// no override: its command lands the swings); once clear and at rest, the walk resumes. A rate
// fault that outlasts stand_timeout, or another cause during the stand, holds the joints.
TEST(SafetyMonitor, RateFaultStandsTheRobotThenResumesOrEscalatesToAHold) {
  const auto overspeed = [](Harness& h, int ms) {
    for (int i = 0; i < ms; ++i) {
      h.snap = healthy(h.t + kNsPerMs);
      h.snap.dq[5] = 40.0;  // beyond max_joint_velocity 25
      h.tick();
    }
  };
  {
    MonitorConfig c = resuming();
    c.limit_samples = 10;
    Harness h(c);
    h.run_healthy(100);
    h.contact = {true, false, false, true};  // mid-trot
    overspeed(h, 15);
    EXPECT_EQ(h.mon.action(), SafetyAction::kStand);
    msg::JointCommand cmd;
    EXPECT_FALSE(h.mon.safe_command(cmd)) << "a stand is the controller's: no joint freeze mid-swing";
    h.run_healthy(1000);
    EXPECT_EQ(h.mon.action(), SafetyAction::kStand) << "the reference still has two feet up: not at rest";
    h.contact = {true, true, true, true};
    h.run_healthy(499);
    EXPECT_EQ(h.mon.action(), SafetyAction::kStand);
    h.run_healthy(2);
    EXPECT_EQ(h.mon.action(), SafetyAction::kNone) << "every foot down and clear for 500 ms: resumed";
    EXPECT_EQ(h.mon.resumes(), 1u);
  }
  {  // the rate fault persists past stand_timeout (200 ms): hold
    Harness h(resuming());
    h.run_healthy(100);
    overspeed(h, 150);
    EXPECT_EQ(h.mon.action(), SafetyAction::kStand);
    overspeed(h, 100);
    EXPECT_EQ(h.mon.action(), SafetyAction::kHoldStance);
    msg::JointCommand cmd;
    EXPECT_TRUE(h.mon.safe_command(cmd));
  }
  {  // a data fault during the stand: hold at once
    Harness h(resuming());
    h.run_healthy(100);
    overspeed(h, 2);
    ASSERT_EQ(h.mon.action(), SafetyAction::kStand);
    for (int i = 0; i < 30; ++i) h.tick(false);
    EXPECT_EQ(h.mon.action(), SafetyAction::kHoldStance);
    EXPECT_EQ(h.mon.count(MonitorCause::kStaleSnapshot), 1u);
  }
}

// No good depth frame for depth_timeout: the perception has nothing new, the controller stands the
// robot (kBadFrame, no override), and it resumes once good frames are back. Before the first good
// frame nothing is judged.
TEST(SafetyMonitor, DepthStreamGoneBadStandsTheRobotUntilItIsBack) {
  MonitorConfig c = resuming();
  c.depth_timeout = 300 * kNsPerMs;
  Harness h(c);
  msg::DepthHealth depth;
  h.depth = &depth;
  h.run_healthy(1000);
  EXPECT_EQ(h.mon.action(), SafetyAction::kNone) << "no good frame yet: not judged";
  const auto frames = [&](int ms, bool good) {
    for (int i = 0; i < ms; ++i) {
      if (good && i % 33 == 0) depth.last_good = h.t;
      h.run_healthy(1);
    }
  };
  frames(500, true);
  EXPECT_EQ(h.mon.action(), SafetyAction::kNone);
  frames(290, false);
  EXPECT_EQ(h.mon.action(), SafetyAction::kNone) << "under 300 ms without a good frame: inside depth_timeout";
  frames(20, false);
  EXPECT_EQ(h.mon.action(), SafetyAction::kStand);
  EXPECT_EQ(h.mon.count(MonitorCause::kBadFrame), 1u);
  msg::JointCommand cmd;
  EXPECT_FALSE(h.mon.safe_command(cmd));
  frames(2000, false);
  EXPECT_EQ(h.mon.action(), SafetyAction::kStand) << "a stream that stays bad keeps the robot standing";
  frames(600, true);
  EXPECT_EQ(h.mon.action(), SafetyAction::kNone) << "frames back for resume_after: walk on";
}

TEST(SafetyMonitor, StepDoesNotAllocate) {
  Harness h;
  h.run_healthy(5);
  testing::AllocationCounter c;
  for (int i = 0; i < 500; ++i) {
    h.snap = healthy(h.t + kNsPerMs);
    if (i % 50 == 0) h.snap.q[1] = std::numeric_limits<double>::quiet_NaN();
    h.tick(i % 7 != 0);
    msg::JointCommand cmd;
    h.mon.safe_command(cmd);
  }
  EXPECT_EQ(c.count(), 0u);
}

}  // namespace
}  // namespace quadpips::control
