// Physics fixtures of the simulation (issue 3): standing holds the nominal height, zero torque
// collapses and is judged `fell`, a foot on the pit is `off_terrain` with the geom; the judge on
// synthetic ticks; the command path (limits, refusal, no allocation).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "common/config/config.hpp"
#include "common/testing/alloc_counter.hpp"
#include "sim_stub/simulator.hpp"
#include "sim_test_util.hpp"

namespace quadpips::sim {
namespace {

using testing::robot;
using testing::world_yaml;

class PerRobot : public ::testing::TestWithParam<std::string> {};

TEST_P(PerRobot, StandingFixtureHoldsNominalHeightFor5s) {
  const auto r = robot(GetParam());
  Simulator sim(r, load_world(world_yaml(GetParam(), "flat")), SimOptions{});
  ASSERT_TRUE(sim.set_command(sim.standing_command()));
  double worst = 0.0;
  for (int k = 0; k < 5000; ++k) {
    sim.step();
    worst = std::max(worst, std::abs(sim.base_pose().translation.z() - r.nominal_base_height));
  }
  EXPECT_LE(worst, 0.02) << GetParam() << ": torso left the nominal height " << r.nominal_base_height;
  EXPECT_FALSE(sim.judge().done()) << sim.judge().verdict().reason;
  EXPECT_EQ(sim.time(), 5 * kNsPerSec);
  RecordProperty("max_height_error_m", std::to_string(worst));
}

TEST_P(PerRobot, StandingAtAHalfMillisecondPhysicsStepToo) {
  const auto r = robot(GetParam());
  SimOptions o;
  o.physics_dt = 0.0005;
  Simulator sim(r, load_world(world_yaml(GetParam(), "flat")), o);
  sim.set_command(sim.standing_command());
  double worst = 0.0;
  for (int k = 0; k < 1000; ++k) {
    sim.step();
    worst = std::max(worst, std::abs(sim.base_pose().translation.z() - r.nominal_base_height));
  }
  EXPECT_LE(worst, 0.02);
  EXPECT_EQ(sim.time(), kNsPerSec) << "two physics steps per 1 ms control period";
  EXPECT_DOUBLE_EQ(sim.model()->opt.timestep, 0.0005);
  EXPECT_EQ(sim.warnings(), 0);
}

TEST_P(PerRobot, ZeroTorqueCollapsesAndIsJudgedFell) {
  Simulator sim(robot(GetParam()), load_world(world_yaml(GetParam(), "flat")), SimOptions{});
  ASSERT_TRUE(sim.set_command(msg::JointCommand{}));  // kPassive: no torque
  for (int k = 0; k < 5000 && !sim.judge().done(); ++k) sim.step();
  const Verdict& v = sim.judge().verdict();
  EXPECT_EQ(v.outcome, Outcome::kFell) << v.reason;
  EXPECT_FALSE(v.reason.empty());
  EXPECT_GT(v.t, 0);
  for (double a : sim.applied_torque()) EXPECT_EQ(a, 0.0);
}

// A platform at z = 0 ending 1 cm ahead of the LF foot sphere on the left side (the right side
// goes on); beyond that edge the pit floor (the ground, a hazard) lies 6 cm lower.
World pit_world(const robot::RobotDescription& r) {
  const auto feet = r.foot_positions(r.nominal_joints);
  const double fx = feet[0].x() + r.foot_radius + 0.01, fy = feet[0].y();
  auto box = [](double x0, double x1, double y0, double y1) {
    return "  - {shape: box, size: [" + std::to_string(x1 - x0) + ", " + std::to_string(y1 - y0) + ", 0.3], pos: [" +
           std::to_string((x0 + x1) / 2) + ", " + std::to_string((y0 + y1) / 2) + ", -0.15]}\n";
  };
  const std::string yaml = "name: pit\nstart: {x: 0, y: 0}\ngoal: {x: 3, y: 0}\ntime_limit: 20\n"
                           "ground: {z: -0.06, role: hazard}\ngeoms:\n" +
                           box(-1.5, fx, -1.0, 1.0) + box(fx, 1.5, -1.0, fy - 0.1);
  return load_world_string(yaml, "pit_inline.yaml");
}

// HFE and KFE of leg 0 that put its foot at nominal + (dx, 0, dz) in the base frame
// (Gauss-Newton on the robot description's forward kinematics).
msg::Joints lf_at(const robot::RobotDescription& r, double dx, double dz) {
  msg::Joints q = r.nominal_joints;
  const Eigen::Vector3d target = r.foot_positions(q)[0] + Eigen::Vector3d(dx, 0, dz);
  for (int it = 0; it < 30; ++it) {
    const Eigen::Vector3d p = r.foot_positions(q)[0];
    Eigen::Matrix2d J;
    for (int c = 0; c < 2; ++c) {
      msg::Joints qh = q;
      qh[static_cast<std::size_t>(1 + c)] += 1e-6;
      const Eigen::Vector3d ph = r.foot_positions(qh)[0];
      J(0, c) = (ph.x() - p.x()) / 1e-6;
      J(1, c) = (ph.z() - p.z()) / 1e-6;
    }
    const Eigen::Vector2d dq = J.colPivHouseholderQr().solve(Eigen::Vector2d(target.x() - p.x(), target.z() - p.z()));
    q[1] += dq(0);
    q[2] += dq(1);
  }
  return q;
}

// The LF foot lifts, swings forward past the edge and steps down: onto the pit floor.
TEST_P(PerRobot, FootOnThePitIsOffTerrainNamingTheGeom) {
  const auto r = robot(GetParam());
  Simulator sim(r, pit_world(r), SimOptions{});
  ASSERT_FALSE(sim.judge().done()) << "the start must be valid: " << sim.judge().verdict().reason;
  const double reach = 2.0 * r.foot_radius + 0.04;
  const msg::Joints up = lf_at(r, reach, 0.03), down = lf_at(r, reach, -0.10);
  msg::JointCommand cmd = sim.standing_command();
  for (int k = 0; k < 3000 && !sim.judge().done(); ++k) {
    const double a = std::min(1.0, k / 300.0), b = std::clamp((k - 300) / 400.0, 0.0, 1.0);
    for (std::size_t j = 1; j < 3; ++j) {
      const double lifted = (1 - a) * r.nominal_joints[j] + a * up[j];
      cmd.q[j] = (1 - b) * lifted + b * down[j];
    }
    sim.set_command(cmd);
    sim.step();
  }
  const Verdict& v = sim.judge().verdict();
  EXPECT_EQ(v.outcome, Outcome::kOffTerrain) << v.reason;
  EXPECT_EQ(v.geom, "ground");
  EXPECT_NE(v.reason.find("foot LF"), std::string::npos) << v.reason;
  EXPECT_NE(v.reason.find("hazard"), std::string::npos) << v.reason;
}

INSTANTIATE_TEST_SUITE_P(Robots, PerRobot, ::testing::Values("go2", "anymal_c"));

// A standing robot pushed sideways at 0.3 m/s, then held by its standing command: over the 2.5 s
// after the push the loaded feet creep under MuJoCo's default contact impedance (impratio 1) and
// hold at the robot YAML's sim.contact_impratio, with the same friction coefficient. ANYmal C
// only: the Go2's feet (a third of the load) creep 2 mm either way, and its YAML keeps the default.
TEST(SimContacts, AnymalCLoadedFeetHoldAtItsContactImpratio) {
  const auto r = robot("anymal_c");
  ASSERT_GT(r.contact_impratio, 1.0);
  EXPECT_DOUBLE_EQ(robot("go2").contact_impratio, 1.0);
  double creep[2] = {0, 0};
  for (int variant = 0; variant < 2; ++variant) {
    SimOptions o;
    o.noise = false;
    o.impratio = variant == 0 ? 1.0 : r.contact_impratio;
    Simulator sim(r, load_world(world_yaml("anymal_c", "flat")), o);
    ASSERT_TRUE(sim.set_command(sim.standing_command()));
    msg::GroundTruth start, now;
    sim.apply_base_velocity_change(Eigen::Vector3d(0.0, 0.3, 0.0));
    for (int k = 0; k < 3000; ++k) {
      sim.step();
      sim.ground_truth(now);
      if (k == 499) start = now;  // the push is over: what follows is creep under the held load
      if (k < 499) continue;
      for (std::size_t leg = 0; leg < msg::kLegs; ++leg) {
        const double dx = now.foot_position[leg][0] - start.foot_position[leg][0];
        const double dy = now.foot_position[leg][1] - start.foot_position[leg][1];
        creep[variant] = std::max(creep[variant], std::hypot(dx, dy));
      }
    }
    EXPECT_FALSE(sim.judge().done()) << sim.judge().verdict().reason;
  }
  std::printf("feet crept %.4f m at impratio 1, %.4f m at %.1f\n", creep[0], creep[1], r.contact_impratio);
  EXPECT_LT(creep[1], 0.5 * creep[0]);
}

TEST(SimCommands, TorqueIsLimitedAndNonFiniteCommandsAreRefused) {
  const auto r = robot("go2");
  Simulator sim(r, testing::flat_world(), SimOptions{});
  msg::JointCommand cmd = sim.standing_command();
  cmd.kp.fill(1e5);
  cmd.q[2] += 0.5;
  ASSERT_TRUE(sim.set_command(cmd));
  sim.step();
  for (std::size_t i = 0; i < msg::kJoints; ++i) EXPECT_LE(std::abs(sim.applied_torque()[i]), r.limits[i].tau_max + 1e-12);
  EXPECT_DOUBLE_EQ(std::abs(sim.applied_torque()[2]), r.limits[2].tau_max);
  msg::JointCommand bad = sim.standing_command();
  bad.tau_ff[5] = std::nan("");
  EXPECT_FALSE(sim.set_command(bad));
  sim.step();
  EXPECT_DOUBLE_EQ(std::abs(sim.applied_torque()[2]), r.limits[2].tau_max) << "the previous command stands";
}

TEST(SimSensors, ExactSensorsAtRestReadGravityAndTheTrueState) {
  SimOptions o;
  o.noise = false;
  Simulator sim(robot("go2"), testing::flat_world(), o);
  sim.set_command(sim.standing_command());
  for (int k = 0; k < 500; ++k) sim.step();
  msg::SensorSnapshot s;
  sim.read_sensors(s);
  msg::GroundTruth gt;
  sim.ground_truth(gt);
  EXPECT_EQ(s.t_sample, sim.time());
  EXPECT_EQ(s.seq, 1u);
  EXPECT_NEAR(s.imu.accel[2], 9.81, 0.05);
  EXPECT_NEAR(s.imu.accel[0], 0.0, 0.05);
  for (double w : s.imu.gyro) EXPECT_NEAR(w, 0.0, 1e-3);
  for (std::size_t k = 0; k < 4; ++k) EXPECT_DOUBLE_EQ(s.imu.orientation[k], gt.world_T_base.rotation[k]);
  double weight = 0.0;
  for (std::size_t leg = 0; leg < msg::kLegs; ++leg) {
    EXPECT_TRUE(gt.foot_contact[leg]);
    EXPECT_NEAR(gt.foot_position[leg][2], sim.robot().foot_radius, 0.005);
    weight += s.foot_force[leg];
  }
  EXPECT_NEAR(weight, sim.robot().total_mass * 9.81, 0.05 * sim.robot().total_mass * 9.81);
}

TEST(SimSensors, NoisyImuShowsItsBiasAndNoise) {
  Simulator sim(robot("go2"), testing::flat_world(), SimOptions{});
  sim.set_command(sim.standing_command());
  double sum = 0.0, sq = 0.0;
  const int n = 2000;
  for (int k = 0; k < n; ++k) {
    sim.step();
    msg::SensorSnapshot s;
    sim.read_sensors(s);
    sum += s.imu.gyro[0];
    sq += s.imu.gyro[0] * s.imu.gyro[0];
  }
  const double mean = sum / n, sd = std::sqrt(sq / n - mean * mean);
  EXPECT_LE(std::abs(mean), 0.011);
  EXPECT_NEAR(sd, 0.005, 0.0015);
}

TEST(SimRealTime, StepSensorsAndDepthDoNotAllocate) {
  Simulator sim(robot("go2"), testing::flat_world(), SimOptions{});
  sim.set_command(sim.standing_command());
  auto depth = std::make_unique<msg::DepthImage>();
  auto labels = std::make_unique<msg::LabelImage>();
  msg::SensorSnapshot s;
  msg::GroundTruth gt;
  sim.step();
  sim.render_depth(*depth, labels.get());
  quadpips::testing::AllocationCounter c;
  for (int k = 0; k < 100; ++k) {
    sim.step();
    sim.read_sensors(s);
    sim.ground_truth(gt);
  }
  sim.render_depth(*depth, labels.get());
  EXPECT_EQ(c.count(), 0u);
}

TEST(SimTrial, TimeLimitGivesTimeout) {
  Simulator sim(robot("go2"), testing::flat_world(0.2), SimOptions{});
  sim.set_command(sim.standing_command());
  for (int k = 0; k < 300; ++k) sim.step();
  EXPECT_EQ(sim.judge().verdict().outcome, Outcome::kTimeout);
  EXPECT_EQ(sim.judge().verdict().t, from_seconds(0.2));
  const std::string j = sim.trial_json();
  EXPECT_NE(j.find("\"outcome\": \"timeout\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"robot\": \"go2\""), std::string::npos) << j;
}

// ------------------------------------------------------------------ the judge on synthetic ticks

auto no_names = [](int, int) { return std::pair<std::string, std::string>("x", "y"); };

TrialJudge::Tick tick(double t, double x) {
  TrialJudge::Tick k;
  k.t = from_seconds(t);
  k.x = x;
  k.height_above_terrain = 0.3;
  return k;
}

TEST(TrialJudge, SuccessAtTheGoalWithAProgressCurve) {
  TrialJudge j;
  j.reset(0, 0, 4, 0, 0.25, 60, 0.3, {});
  for (int i = 0; i <= 400 && !j.done(); ++i) j.update(tick(i * 0.01, i * 0.01), no_names);
  EXPECT_EQ(j.verdict().outcome, Outcome::kSuccess);
  EXPECT_NEAR(to_seconds(j.verdict().t), 3.75, 0.011);
  ASSERT_GE(j.progress_t().size(), 30u);
  EXPECT_DOUBLE_EQ(j.progress_value().front(), 0.0);
  EXPECT_NEAR(j.progress_value().back(), 3.75 / 4.0, 0.01);
  for (std::size_t i = 1; i < j.progress_value().size(); ++i) EXPECT_GE(j.progress_value()[i], j.progress_value()[i - 1]);
  const std::string js = j.json();
  EXPECT_NE(js.find("\"outcome\": \"success\""), std::string::npos);
  EXPECT_NE(js.find("\"fraction\": [0.0000"), std::string::npos) << js;
}

TEST(TrialJudge, TiltNamesTheAngleAndTheFirstVerdictStands) {
  TrialJudge j;
  j.reset(0, 0, 4, 0, 0.25, 60, 0.3, {});
  auto k = tick(0.5, 1.0);
  k.pitch = -1.2;
  EXPECT_TRUE(j.update(k, no_names));
  EXPECT_EQ(j.verdict().outcome, Outcome::kFell);
  EXPECT_NE(j.verdict().reason.find("pitch -1.200 rad exceeds 1.000 rad"), std::string::npos) << j.verdict().reason;
  auto later = tick(0.6, 4.0);
  EXPECT_FALSE(j.update(later, no_names));
  EXPECT_EQ(j.verdict().outcome, Outcome::kFell);
  EXPECT_EQ(j.verdict().t, from_seconds(0.5));
}

TEST(TrialJudge, LowTorsoIsAFall) {
  TrialJudge j;
  j.reset(0, 0, 4, 0, 0.25, 60, 0.5, {});
  auto k = tick(0.1, 0.0);
  k.height_above_terrain = 0.19;  // < 0.4 * 0.5
  j.update(k, no_names);
  EXPECT_EQ(j.verdict().outcome, Outcome::kFell);
}

}  // namespace
}  // namespace quadpips::sim
