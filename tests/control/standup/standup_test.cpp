// Stand-up from lying and push recovery on the MuJoCo simulation, both robots (issue 6's must-
// shows): the robot starts lying with its legs folded, stands up in joint space, hands over to
// the hierarchical WBC and holds its nominal height for 10 s; standing (and trotting in place on
// the MPC), a lateral push of 0.3 m/s is recovered without a fall or a slipping foot. The Kalman
// estimator runs alongside on the noisy sensors; its height error is asserted in the same runs.
#include "control/standup/standup.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "common/testing/alloc_counter.hpp"
#include "tests/control/wbc/sim_rig.hpp"

namespace quadpips::control {
namespace {

using testing::SimRig;
using testing::SimRigOptions;
using testing::vec3;

class StandUpOnRobot : public ::testing::TestWithParam<const char*> {};

TEST_P(StandUpOnRobot, FoldedPostureIsWithinTheJointLimits) {
  const robot::RobotDescription r = robot::load_robot(testing::source_path(std::string("config/robots/") + GetParam() + ".yaml"));
  const msg::Joints q = folded_posture(r);
  for (std::size_t j = 0; j < msg::kJoints; ++j) {
    EXPECT_GT(q[j], r.limits[j].q_min) << j;
    EXPECT_LT(q[j], r.limits[j].q_max) << j;
  }
  // Folded: every foot far closer to its hip than at the nominal stance.
  const auto folded = r.foot_positions(q), nominal = r.foot_positions(r.nominal_joints);
  for (std::size_t i = 0; i < msg::kLegs; ++i) EXPECT_LT(-folded[i].z(), 0.6 * -nominal[i].z()) << i;
}

TEST_P(StandUpOnRobot, StandsUpFromLyingAndHoldsTheStanceForTenSeconds) {
  SimRigOptions o;
  o.robot = GetParam();
  o.lying = true;
  SimRig rig(o);
  const double h0 = rig.nominal_height();
  rig.sim->ground_truth(rig.gt);
  const double z_lying = rig.gt.world_T_base.translation[2];
  std::printf("%s lying: base at %.3f m (nominal %.3f m)\n", GetParam(), z_lying, h0);
  ASSERT_LT(z_lying, 0.6 * h0) << "starts lying";
  ASSERT_FALSE(rig.sim->judge_armed());
  while (!rig.standup->balancing() && rig.t() < 4.0) rig.tick();
  ASSERT_TRUE(rig.standup->balancing()) << "no hand-over to the WBC within 4 s";
  std::printf("%s: handed over to the WBC at %.3f s\n", GetParam(), rig.handover);
  EXPECT_TRUE(rig.sim->judge_armed());
  double worst = 0.0, e2 = 0.0;
  long n = 0;
  const double t_hold = rig.t();
  while (rig.t() < t_hold + 10.0 && !rig.sim->judge().done()) {
    rig.tick();
    if (rig.t() > t_hold + 1.0) {  // after a second of settling from the joint-space stand-up
      worst = std::max(worst, std::fabs(rig.gt.world_T_base.translation[2] - h0));
      e2 += std::pow(rig.estimator_height_error(), 2);
      ++n;
    }
  }
  const double rms = std::sqrt(e2 / static_cast<double>(std::max(n, 1L)));
  std::printf("%s stance: max |z - z_nominal| %.4f m over 9 s; estimator height RMS %.4f m\n", GetParam(), worst, rms);
  EXPECT_EQ(rig.sim->judge().verdict().outcome, sim::Outcome::kRunning) << rig.sim->judge().verdict().reason;
  EXPECT_LT(worst, 0.01) << "torso height within 1 cm of nominal";
  EXPECT_LT(rms, 0.01) << "estimator height RMS";
  EXPECT_EQ(rig.failures(), 0u);
  EXPECT_EQ(rig.sim->warnings(), 0);
}

TEST_P(StandUpOnRobot, AlreadyStandingHandsOverAtOnce) {
  SimRigOptions o;
  o.robot = GetParam();
  SimRig rig(o);
  rig.tick();
  EXPECT_TRUE(rig.standup->balancing());
  EXPECT_NEAR(rig.handover, 0.0, 1e-9);
}

TEST_P(StandUpOnRobot, StandUpStepsDoNotAllocate) {
  SimRigOptions o;
  o.robot = GetParam();
  o.lying = true;
  SimRig rig(o);
  for (int k = 0; k < 5; ++k) rig.tick();
  StandUp& su = *rig.standup;
  msg::JointCommand cmd;
  std::size_t allocations = 0;
  {
    quadpips::testing::AllocationCounter c;
    for (int k = 0; k < 100; ++k) su.step(rig.truth, cmd);
    allocations = c.count();
  }
  EXPECT_EQ(allocations, 0u);
}

// The simulator's hooks: a lying start is deterministic and unjudged until armed; a push adds
// exactly dv to the base velocity.
TEST_P(StandUpOnRobot, SimulatorHooks) {
  SimRigOptions o;
  o.robot = GetParam();
  o.lying = true;
  SimRig a(o), b(o);
  EXPECT_EQ(a.sim->state_hash(), b.sim->state_hash());
  for (int k = 0; k < 50; ++k) a.sim->step();  // lying, still holding the folded posture
  EXPECT_FALSE(a.sim->judge_armed());
  EXPECT_EQ(a.sim->judge().verdict().outcome, sim::Outcome::kRunning);
  EXPECT_EQ(a.sim->judge().verdict().t, 0) << "no judging while suspended";
  a.sim->arm_judge();
  EXPECT_TRUE(a.sim->judge_armed());
  EXPECT_EQ(a.sim->judge().verdict().t, a.sim->time()) << "judged from the moment it is armed";

  SimRigOptions standing;
  standing.robot = o.robot;
  SimRig c(standing);
  msg::GroundTruth before, after;
  c.sim->ground_truth(before);
  c.sim->apply_base_velocity_change(Eigen::Vector3d(0.0, 0.3, 0.0), Eigen::Vector3d(0.1, 0.0, 0.0));
  c.sim->ground_truth(after);
  EXPECT_DOUBLE_EQ(after.linear_velocity[1] - before.linear_velocity[1], 0.3);
  EXPECT_DOUBLE_EQ(after.angular_velocity[0] - before.angular_velocity[0], 0.1);
  EXPECT_DOUBLE_EQ(after.linear_velocity[0], before.linear_velocity[0]);
  c.sim->step();
  c.sim->ground_truth(after);
  EXPECT_GT(after.linear_velocity[1], 0.1) << "the push carries into the physics";
}

struct PushResult {
  double recovery = -1.0;    // s from the push until the lateral velocity (0.1 s mean) stays under 0.05 m/s
  double max_excursion = 0;  // m, lateral
  double max_slip = 0;       // m, the largest xy travel of a foot in stance since the push
  double estimator_rms = 0;  // m, base height
  sim::Verdict verdict;
};

// Pushes sideways by dv (world) at t_push after the hand-over and watches for `watch` seconds.
PushResult push(SimRig& rig, double dv, double t_push, double watch) {
  PushResult r;
  while (!rig.standup->balancing()) rig.tick();
  const double t0 = rig.handover + t_push;
  while (rig.t() < t0) rig.tick();
  rig.sim->ground_truth(rig.gt);
  const Eigen::Vector3d p0 = vec3(rig.gt.world_T_base.translation);
  std::array<Eigen::Vector3d, msg::kLegs> anchor{};
  std::array<bool, msg::kLegs> anchored{};
  for (std::size_t i = 0; i < msg::kLegs; ++i) anchor[i] = vec3(rig.gt.foot_position[i]);
  for (std::size_t i = 0; i < msg::kLegs; ++i) anchored[i] = rig.contact[i];
  rig.sim->apply_base_velocity_change(Eigen::Vector3d(0.0, dv, 0.0));
  double e2 = 0.0, last_out = t0;
  long n = 0;
  // The lateral velocity averaged over 0.1 s (a trot in place sways by itself at its own rate).
  constexpr std::size_t kWindow = 100;
  std::array<double, kWindow> vy{};
  double vy_sum = 0.0;
  while (rig.t() < t0 + watch && !rig.sim->judge().done()) {
    rig.tick();
    const Eigen::Vector3d p = vec3(rig.gt.world_T_base.translation);
    r.max_excursion = std::max(r.max_excursion, std::fabs(p.y() - p0.y()));
    const std::size_t slot = static_cast<std::size_t>(n) % kWindow;
    vy_sum += rig.gt.linear_velocity[1] - vy[slot];
    vy[slot] = rig.gt.linear_velocity[1];
    const double mean = vy_sum / static_cast<double>(std::min<std::size_t>(static_cast<std::size_t>(n) + 1, kWindow));
    if (std::fabs(mean) > 0.05) last_out = rig.t();
    // Foot slip: xy travel of a foot's sphere centre through one stance (from the stance's first
    // tick; an upper bound: it includes the sphere's rolling).
    for (std::size_t i = 0; i < msg::kLegs; ++i) {
      const Eigen::Vector3d f = vec3(rig.gt.foot_position[i]);
      const bool stance = rig.contact[i] && rig.gt.foot_contact[i];
      if (!stance) {
        anchored[i] = false;
      } else if (!anchored[i]) {
        anchored[i] = true;
        anchor[i] = f;
      } else {
        r.max_slip = std::max(r.max_slip, (f - anchor[i]).head<2>().norm());
      }
    }
    e2 += std::pow(rig.estimator_height_error(), 2);
    ++n;
  }
  r.recovery = last_out - t0;
  r.estimator_rms = std::sqrt(e2 / static_cast<double>(std::max(n, 1L)));
  r.verdict = rig.sim->judge().verdict();
  return r;
}

TEST_P(StandUpOnRobot, RecoversFromALateralPushWhileStanding) {
  SimRigOptions o;
  o.robot = GetParam();
  SimRig rig(o);
  const PushResult r = push(rig, 0.3, 1.0, 4.0);
  std::printf("%s standing, pushed 0.3 m/s: recovered after %.3f s; lateral excursion %.4f m; "
              "max foot slip %.4f m; estimator height RMS %.4f m\n",
              GetParam(), r.recovery, r.max_excursion, r.max_slip, r.estimator_rms);
  EXPECT_EQ(r.verdict.outcome, sim::Outcome::kRunning) << r.verdict.reason;
  EXPECT_LT(r.recovery, 0.5);
  EXPECT_LT(r.max_excursion, 0.03);
  EXPECT_LT(r.max_slip, 0.02) << "no foot slips more than 2 cm";
  EXPECT_LT(r.estimator_rms, 0.01);
  EXPECT_EQ(rig.failures(), 0u);
}

TEST_P(StandUpOnRobot, RecoversFromALateralPushWhileTrottingInPlace) {
  SimRigOptions o;
  o.robot = GetParam();
  o.trot_at = 0.5;
  SimRig rig(o);
  const PushResult r = push(rig, 0.3, 3.0, 5.0);
  std::printf("%s trotting, pushed 0.3 m/s: recovered after %.3f s; lateral excursion %.4f m; "
              "max stance-foot slip %.4f m; estimator height RMS %.4f m\n",
              GetParam(), r.recovery, r.max_excursion, r.max_slip, r.estimator_rms);
  EXPECT_EQ(r.verdict.outcome, sim::Outcome::kRunning) << r.verdict.reason;
  EXPECT_LT(r.recovery, 1.5);
  EXPECT_LT(r.max_excursion, 0.15);
  EXPECT_LT(r.max_slip, 0.02) << "no stance foot slips more than 2 cm";
  EXPECT_LT(r.estimator_rms, 0.01);
  EXPECT_EQ(rig.failures(), 0u);
}

INSTANTIATE_TEST_SUITE_P(Robots, StandUpOnRobot, ::testing::Values("go2", "anymal_c"));

}  // namespace
}  // namespace quadpips::control
