// The hierarchical whole-body controller on the MuJoCo simulation, both robots: standing, a
// base sway, allocation-free steps, and the weighted variant for comparison.
#include "control/wbc/wbc.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "common/math/se3.hpp"
#include "common/robot/robot_description.hpp"
#include "control/model/robot_model.hpp"
#include "common/testing/alloc_counter.hpp"
#include "sim_stub/simulator.hpp"
#include "common/testing/source_tree.hpp"

namespace quadpips::control {
namespace {

std::string src(const std::string& rel) { return ::quadpips::testing::source_path(rel); }

struct Rig {
  robot::RobotDescription robot;
  std::unique_ptr<model::RigidBodyModel> model;
  std::unique_ptr<sim::Simulator> sim;
  std::unique_ptr<WholeBodyController> wbc;
  WbcReference ref;
  model::ConfigVector q;
  model::VelocityVector v;
  msg::SensorSnapshot snap;
  msg::GroundTruth gt;

  explicit Rig(const std::string& name, bool hierarchical = true) {
    robot = robot::load_robot(src("config/robots/" + name + ".yaml"));
    model = std::make_unique<model::RigidBodyModel>(model::model_spec(robot));
    sim::SimOptions opt;
    opt.noise = false;
    sim = sim::Simulator::from_files(src("config/robots/" + name + ".yaml"), src("config/worlds/" + name + "/flat.yaml"), opt);
    WbcConfig cfg;
    for (std::size_t j = 0; j < msg::kJoints; ++j) cfg.torque_limit[j] = robot.limits[j].tau_max;
    cfg.hierarchical = hierarchical;
    wbc = std::make_unique<WholeBodyController>(*model, cfg);
    read_state();
    ref.base_position = q.head<3>();
    ref.base_position.z() = robot.nominal_base_height;
    ref.base_orientation = Eigen::Quaterniond(Eigen::AngleAxisd(math::yaw_of(Eigen::Quaterniond(q(3), q(4), q(5), q(6))),
                                                                Eigen::Vector3d::UnitZ()));
    for (std::size_t j = 0; j < msg::kJoints; ++j) ref.joint_position[j] = robot.nominal_joints[j];
    const double weight = model->total_mass() * 9.81 / 4.0;
    for (auto& f : ref.contact_force) f = Eigen::Vector3d(0, 0, weight);
  }

  void read_state() {
    sim->read_sensors(snap);
    sim->ground_truth(gt);
    msg::BaseState s;
    s.world_T_base = gt.world_T_base;
    s.linear_velocity = gt.linear_velocity;
    s.angular_velocity = gt.angular_velocity;
    s.q = snap.q;
    s.dq = snap.dq;
    state_to_model(s, q, v);
  }

  // One 1 ms control step: WBC on the current state, command to the sim, physics.
  WbcStatus tick() {
    read_state();
    const WbcOutput& out = wbc->step(q, v, ref);
    msg::JointCommand cmd;
    wbc->command(ref, cmd);
    sim->set_command(cmd);
    sim->step();
    return out.status;
  }
};

class WbcOnRobot : public ::testing::TestWithParam<const char*> {};

TEST_P(WbcOnRobot, HoldsTheStanceForTenSeconds) {
  Rig rig(GetParam());
  double worst = 0;
  int failures = 0;
  for (int k = 0; k < 10000; ++k) {
    failures += rig.tick() == WbcStatus::kFailed ? 1 : 0;
    if (k > 1000) worst = std::max(worst, std::fabs(rig.q(2) - rig.robot.nominal_base_height));
  }
  EXPECT_EQ(failures, 0);
  EXPECT_LT(worst, 0.01) << "torso height within 1 cm of nominal";
  EXPECT_EQ(rig.sim->judge().verdict().outcome, sim::Outcome::kRunning);
}

TEST_P(WbcOnRobot, FollowsABaseSway) {
  Rig rig(GetParam());
  const Eigen::Vector3d p0 = rig.ref.base_position;
  const double yaw0 = math::yaw_of(rig.ref.base_orientation);
  const double w = 2 * M_PI * 0.5;
  double e_pos = 0, e_yaw = 0;
  int n = 0;
  for (int k = 0; k < 6000; ++k) {
    const double t = k * 1e-3;
    const double ramp = std::min(1.0, t / 1.0);  // fade the sway in over the first second
    rig.ref.base_position = p0 + Eigen::Vector3d(0, 0.05 * ramp * std::sin(w * t), 0);
    rig.ref.base_linear_velocity = Eigen::Vector3d(0, 0.05 * ramp * w * std::cos(w * t), 0);
    rig.ref.base_linear_acceleration = Eigen::Vector3d(0, -0.05 * ramp * w * w * std::sin(w * t), 0);
    const double yaw = yaw0 + 0.2 * ramp * std::sin(w * t);
    rig.ref.base_orientation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
    rig.ref.base_angular_velocity = Eigen::Vector3d(0, 0, 0.2 * ramp * w * std::cos(w * t));
    rig.ref.base_angular_acceleration = Eigen::Vector3d(0, 0, -0.2 * ramp * w * w * std::sin(w * t));
    ASSERT_NE(rig.tick(), WbcStatus::kFailed) << k;
    if (t > 1.5) {
      const Eigen::Vector3d p = rig.q.head<3>();
      e_pos += (p - rig.ref.base_position).squaredNorm();
      const double yaw_now = math::yaw_of(Eigen::Quaterniond(rig.q(3), rig.q(4), rig.q(5), rig.q(6)));
      e_yaw += std::pow(math::wrap_angle(yaw_now - yaw), 2);
      ++n;
    }
  }
  const double rms_pos = std::sqrt(e_pos / n), rms_yaw = std::sqrt(e_yaw / n);
  std::printf("%s sway: position RMS %.4f m, yaw RMS %.4f rad\n", GetParam(), rms_pos, rms_yaw);
  EXPECT_LT(rms_pos, 0.01);
  EXPECT_LT(rms_yaw, 0.02);
}

TEST_P(WbcOnRobot, StepsDoNotAllocate) {
  Rig rig(GetParam());
  for (int k = 0; k < 50; ++k) rig.tick();
  rig.read_state();
  testing::AllocationCounter c;
  for (int k = 0; k < 200; ++k) rig.wbc->step(rig.q, rig.v, rig.ref);
  EXPECT_EQ(c.count(), 0u);
}

TEST_P(WbcOnRobot, WeightedVariantAlsoStands) {
  Rig rig(GetParam(), false);
  double worst = 0;
  for (int k = 0; k < 4000; ++k) {
    ASSERT_NE(rig.tick(), WbcStatus::kFailed);
    if (k > 1000) worst = std::max(worst, std::fabs(rig.q(2) - rig.robot.nominal_base_height));
  }
  EXPECT_LT(worst, 0.015);
}

TEST_P(WbcOnRobot, TorquesRespectLimitsAndForcesTheirCones) {
  Rig rig(GetParam());
  for (int k = 0; k < 500; ++k) rig.tick();
  rig.read_state();
  const WbcOutput& out = rig.wbc->step(rig.q, rig.v, rig.ref);
  ASSERT_EQ(out.status, WbcStatus::kOk);
  double fz = 0;
  for (std::size_t i = 0; i < msg::kLegs; ++i) {
    const auto& f = out.force[i];
    EXPECT_GE(f.z(), -1e-9);
    EXPECT_LE(std::fabs(f.x()), 0.6 * f.z() + 1e-6);
    EXPECT_LE(std::fabs(f.y()), 0.6 * f.z() + 1e-6);
    fz += f.z();
  }
  EXPECT_NEAR(fz, rig.model->total_mass() * 9.81, 0.1 * rig.model->total_mass() * 9.81) << "the feet carry the weight";
  for (std::size_t j = 0; j < msg::kJoints; ++j) EXPECT_LE(std::fabs(out.tau[j]), rig.robot.limits[j].tau_max + 1e-6);
}

// The drives' damping and Coulomb friction (the robot YAML's sim values) compensated along the
// reference joint rates: tau_ff = tau_wbc + b dq_ref + c tanh(dq_ref / 0.05), and nothing when the
// coefficients are zero (the default).
TEST_P(WbcOnRobot, CompensatesDriveDampingAndFriction) {
  Rig rig(GetParam());
  for (int k = 0; k < 100; ++k) rig.tick();
  rig.read_state();
  for (std::size_t j = 0; j < msg::kJoints; ++j) rig.ref.joint_velocity[j] = 0.05 * (static_cast<double>(j) - 5.5);
  const WbcOutput& plain = rig.wbc->step(rig.q, rig.v, rig.ref);
  ASSERT_EQ(plain.status, WbcStatus::kOk);
  msg::JointCommand cmd;
  rig.wbc->command(rig.ref, cmd);
  for (std::size_t j = 0; j < msg::kJoints; ++j) EXPECT_EQ(cmd.tau_ff[j], plain.tau[j]) << j;
  WbcConfig cfg = rig.wbc->config();
  cfg.joint_damping = rig.robot.joint_damping;
  cfg.joint_friction = rig.robot.joint_friction;
  WholeBodyController comp(*rig.model, cfg);
  const WbcOutput& out = comp.step(rig.q, rig.v, rig.ref);
  ASSERT_EQ(out.status, WbcStatus::kOk);
  comp.command(rig.ref, cmd);
  for (std::size_t j = 0; j < msg::kJoints; ++j) {
    const double dq = rig.ref.joint_velocity[j];
    const double expected = out.tau[j] + rig.robot.joint_damping * dq + rig.robot.joint_friction * std::tanh(dq / 0.05);
    EXPECT_NEAR(cmd.tau_ff[j], expected, 1e-12) << j;
    EXPECT_NEAR(out.tau[j], plain.tau[j], 1e-9) << "the QPs are unchanged";
  }
}

// Joint rate limits are a hard priority-1 inequality: a swing foot told to move at 1.5 m/s, which
// needs its joints well past 1.5 rad/s, moves them no faster than a 1.5 rad/s limit allows, where the
// unlimited WBC follows the foot (ANYmal C's knees, limited to 7.5 rad/s, once reached 9 rad/s).
TEST_P(WbcOnRobot, SwingJointsStayWithinTheirRateLimits) {
  constexpr double kLimit = 1.5;  // rad/s, for the test (the robots' own are 7.5 and 30)
  auto run = [&](bool limited) {
    Rig rig(GetParam());
    for (int k = 0; k < 300; ++k) rig.tick();
    rig.read_state();
    WbcConfig cfg = rig.wbc->config();
    for (std::size_t j = 0; j < msg::kJoints; ++j) cfg.joint_velocity_limit[j] = limited ? kLimit : 0.0;
    rig.wbc = std::make_unique<WholeBodyController>(*rig.model, cfg);
    rig.wbc->step(rig.q, rig.v, rig.ref);
    const Eigen::Vector3d p0 = rig.wbc->model_data().foot_position[0];
    const Eigen::Vector3d vel(1.0, 0.0, 1.1);  // m/s, up and forward
    rig.ref.contact[0] = false;  // LF swings
    double worst = 0.0;          // largest |dq| of the swing leg
    for (int k = 0; k < 100; ++k) {
      rig.ref.foot_position[0] = p0 + 0.001 * k * vel;
      rig.ref.foot_velocity[0] = vel;
      rig.ref.foot_acceleration[0].setZero();
      rig.tick();
      for (std::size_t j = 0; j < 3; ++j) worst = std::max(worst, std::fabs(rig.snap.dq[j]));
    }
    return worst;
  };
  const double unlimited = run(false), limited = run(true);
  std::printf("%s: largest swing joint rate %.2f rad/s unlimited, %.2f with a %.1f rad/s limit\n", GetParam(), unlimited, limited, kLimit);
  EXPECT_GT(unlimited, 1.3 * kLimit) << "the motion demands more than the limit";
  EXPECT_LE(limited, 1.05 * kLimit);
}

INSTANTIATE_TEST_SUITE_P(Robots, WbcOnRobot, ::testing::Values("go2", "anymal_c"));

}  // namespace
}  // namespace quadpips::control
