// Closed loop in the MuJoCo simulation: Go2 on flat ground tracks the assembled swing-TO
// reference (8 chained transitions of a static walk, 4 s) with the centroidal MPC in reference
// mode (100 Hz, contact schedule from the reference) and the WBC (1 kHz), on ground truth.
// Asserted: no fall, and the base ends near the reference's last base position.
// (The ramped stepping-stones world is not covered here; see the report of issue 10.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <vector>

#include "control/estimator/estimator.hpp"
#include "control/mpc/mpc.hpp"
#include "control/wbc/wbc.hpp"
#include "planning/reference/reference.hpp"
#include "sim_stub/simulator.hpp"
#include "sim_stub/world.hpp"
#include "tests/control/mpc/mpc_fixture.hpp"
#include "tests/planning/swing_to/plans.hpp"

namespace quadpips::planning::reference {
namespace {

using control::mpc::testing::source_path;
constexpr std::size_t uz(int i) { return static_cast<std::size_t>(i); }

TEST(ReferenceWalk, Go2TracksTheSwingToReferenceOnFlatGround) {
  control::mpc::testing::RobotSetup rs("go2");
  const sim::World world = sim::load_world(source_path("config/worlds/go2/flat.yaml"));
  sim::SimOptions opt;
  opt.noise = false;
  sim::Simulator sim(rs.robot, world, opt);
  control::mpc::CentroidalMpc mpc(*rs.model, rs.robot, control::mpc::MpcConfig{});
  const control::mpc::SrbdModel& srbd = mpc.srbd();

  // The plan from where the robot stands: its feet (ground points) and its base pose.
  msg::SensorSnapshot snap;
  msg::GroundTruth gt;
  msg::BaseState truth;
  control::EstimatorInput in;
  auto measure = [&]() {
    sim.read_sensors(snap);
    sim.ground_truth(gt);
    in.t_sample = snap.t_sample;
    in.imu = snap.imu;
    in.q = snap.q;
    in.dq = snap.dq;
    for (int i = 0; i < 4; ++i) {
      control::mpc::LegKinematics lk;
      control::mpc::leg_kinematics(srbd.legs[uz(i)], Eigen::Vector3d(snap.q[uz(3 * i)], snap.q[uz(3 * i + 1)], snap.q[uz(3 * i + 2)]), lk);
      in.foot_in_base[uz(i)] = lk.foot;
      in.foot_vel_in_base[uz(i)] = lk.jacobian * Eigen::Vector3d(snap.dq[uz(3 * i)], snap.dq[uz(3 * i + 1)], snap.dq[uz(3 * i + 2)]);
    }
    control::StateEstimator::from_ground_truth(gt, in, truth);
  };
  in.contact = {true, true, true, true};
  measure();
  const control::mpc::StateVector x0 = srbd.state_from(truth, 0.0);
  std::array<Eigen::Vector3d, 4> feet;
  srbd.feet(x0, control::mpc::InputVector::Zero(), feet, nullptr);
  swing_to::testing::PlanScene sc = swing_to::testing::static_walk(srbd, false, 0.08, 9);
  const Eigen::Vector3d base0 = x0.segment<3>(control::mpc::kIdxPos);
  const msg::Stance s0 = sc.plan.stances[0];
  for (std::uint32_t k = 0; k < sc.plan.count; ++k) {
    // Shift the hand-made plan onto the robot's actual start (the sim's nominal stance).
    msg::Stance& st = sc.plan.stances[k];
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector3d g0(s0.foot[uz(i)][0], s0.foot[uz(i)][1], s0.foot[uz(i)][2]);
      const Eigen::Vector3d d = Eigen::Vector3d(st.foot[uz(i)][0], st.foot[uz(i)][1], st.foot[uz(i)][2]) - g0;
      const Eigen::Vector3d g = feet[uz(i)] - srbd.foot_radius * Eigen::Vector3d::UnitZ() + d;
      st.foot[uz(i)] = {g.x(), g.y(), world.ground.z};
    }
  }
  for (std::uint32_t k = 0; k < sc.plan.count; ++k) {
    msg::Stance& st = sc.plan.stances[k];
    const auto& t0 = s0.torso.translation;
    st.torso.translation = {base0.x() + st.torso.translation[0] - t0[0], base0.y() + st.torso.translation[1] - t0[1], base0.z()};
  }
  swing_to::SwingTrajectoryOptimizer to(srbd, swing_to::SwingToConfig{});
  std::vector<swing_to::TransitionResult> results(sc.plan.count - 1);
  // From the measured state (the wiring path), then chained.
  const std::size_t solved = to.solve_plan(sc.plan, 0, *sc.regions, results, true, &x0);
  ASSERT_EQ(solved, results.size()) << results[std::min(solved, results.size() - 1)].message;
  auto ref = std::make_unique<msg::ReferenceTrajectory>();
  AssemblyReport rep;
  ASSERT_TRUE(assemble(results, sim.time(), ReferenceConfig{}, *ref, rep));
  control::ContactSequence seq;
  contact_sequence(*ref, seq);
  control::GaitSchedule gait(control::mpc::testing::trot_gait(), 0.0);
  gait.set_sequence(seq);
  mpc.set_reference(*ref);
  mpc.set_regions(sc.regions.get());

  control::WbcConfig wcfg;
  for (std::size_t j = 0; j < msg::kJoints; ++j) wcfg.torque_limit[j] = rs.robot.limits[j].tau_max;
  control::WholeBodyController wbc(*rs.model, wcfg);
  control::WbcReference wref;
  control::model::ConfigVector q;
  control::model::VelocityVector v;
  msg::JointCommand cmd;
  int wbc_failures = 0;
  const double duration = 4.5;
  const auto ticks = static_cast<int>(std::lround(duration / 1e-3));
  for (int k = 0; k < ticks && !sim.judge().done(); ++k) {
    const double t = to_seconds(sim.time());
    in.contact = k == 0 ? std::array<bool, 4>{true, true, true, true} : wref.contact;
    measure();
    if (k % 10 == 0) mpc.step(truth, gait);
    mpc.wbc_reference(t, wref);
    control::state_to_model(truth, q, v);
    if (wbc.step(q, v, wref).status == control::WbcStatus::kFailed) ++wbc_failures;
    wbc.command(wref, cmd);
    for (std::size_t j = 0; j < msg::kJoints; ++j) {
      const double dq = wref.joint_velocity[j];
      cmd.tau_ff[j] += rs.robot.joint_damping * dq + rs.robot.joint_friction * std::tanh(dq / 0.05);
    }
    sim.set_command(cmd);
    sim.step();
    if (std::getenv("QUADPIPS_TRACE") != nullptr && k % 25 == 0) {
      swing_to::StateVector xr;
      reference_state(*ref, t, xr);
      std::printf("t %.3f z %.3f ref z %.3f x %.3f ref x %.3f contact %d%d%d%d q2 %.2f ref q2 %.2f sqp %d\n", t, truth.world_T_base.translation[2], xr(8),
                  truth.world_T_base.translation[0], xr(6), wref.contact[0], wref.contact[1], wref.contact[2], wref.contact[3], truth.q[2], xr(14),
                  static_cast<int>(mpc.solution().valid));
    }
  }
  sim.ground_truth(gt);
  const sim::Verdict verdict = sim.judge().verdict();
  const Eigen::Vector3d end(gt.world_T_base.translation[0], gt.world_T_base.translation[1], gt.world_T_base.translation[2]);
  const auto& last = ref->knots[ref->count - 1].x;
  const Eigen::Vector3d goal(last[6], last[7], last[8]);
  std::printf("go2 flat, swing-TO reference (%u knots): %s at %.2f s (%s); end (%.3f, %.3f, %.3f), reference end (%.3f, %.3f, %.3f); "
              "WBC failures %d\n",
              ref->count, sim::outcome_name(verdict.outcome), to_seconds(sim.time()), verdict.reason.c_str(), end.x(), end.y(), end.z(),
              goal.x(), goal.y(), goal.z(), wbc_failures);
  EXPECT_EQ(verdict.outcome, sim::Outcome::kRunning) << verdict.reason;
  EXPECT_LT((end - goal).head<2>().norm(), 0.05);
  EXPECT_EQ(wbc_failures, 0);
}

}  // namespace
}  // namespace quadpips::planning::reference
