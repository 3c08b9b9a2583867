// Reference assembly: the solved transitions of a Go2 stepping-stones plan concatenated into the
// MPC's reference (times, contact schedule, continuity at the junctions, the subproblems' knots
// kept away from them), refusal of a failed transition with the planner's re-plan request, the
// contact sequence the gait schedule takes, and the monitor's events. Reference mode of the MPC
// accepts it (set_reference, one step).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <memory>
#include <vector>

#include "control/mpc/mpc.hpp"
#include "planning/reference/reference.hpp"
#include "tests/control/mpc/mpc_fixture.hpp"
#include "tests/planning/swing_to/plans.hpp"

namespace quadpips::planning::reference {
namespace {

using swing_to::kKnots;
using swing_to::TransitionResult;
constexpr std::size_t uz(int i) { return static_cast<std::size_t>(i); }

struct Solved {
  control::mpc::testing::RobotSetup setup{"go2"};
  control::mpc::SrbdModel srbd = control::mpc::SrbdModel::build(*setup.model, setup.robot);
  swing_to::testing::PlanScene scene = swing_to::testing::static_walk(srbd, true, 0.08, 5);
  std::vector<TransitionResult> results;      // chained (the planner's path)
  std::vector<TransitionResult> independent;  // each from rest: junction jumps to smooth
  Solved() {
    swing_to::SwingTrajectoryOptimizer to(srbd, swing_to::SwingToConfig{});
    results.resize(scene.plan.count - 1);
    independent.resize(scene.plan.count - 1);
    to.solve_plan(scene.plan, 0, *scene.regions, results, true);
    to.solve_plan(scene.plan, 0, *scene.regions, independent, false);
  }
};

const Solved& solved() {
  static const auto s = std::make_unique<Solved>();
  return *s;
}

TEST(ReferenceAssembly, ChainedTransitionsJoinWithoutJumps) {
  const Solved& s = solved();
  for (const auto& r : s.results) ASSERT_TRUE(r.ok()) << r.message;
  auto ref = std::make_unique<msg::ReferenceTrajectory>();
  AssemblyReport rep;
  ASSERT_TRUE(assemble(s.results, 0, ReferenceConfig{}, *ref, rep));
  EXPECT_EQ(rep.max_junction_jump, 0.0);
  for (std::size_t j = 0; j < 4; ++j)
    for (int k = 0; k <= kKnots; ++k) {
      const auto& kn = ref->knots[j * kKnots + uz(k)];
      for (int c = 0; c < 24; ++c) ASSERT_DOUBLE_EQ(kn.x[uz(c)], s.results[j].x[uz(k)](c));
    }
}

TEST(ReferenceAssembly, ConcatenatesIndependentTransitionsWithSmoothedJunctions) {
  const Solved& s = solved();
  for (const auto& r : s.independent) ASSERT_TRUE(r.ok()) << r.message;
  auto ref = std::make_unique<msg::ReferenceTrajectory>();
  AssemblyReport rep;
  const TimeNs t0 = from_seconds(3.0);
  ASSERT_TRUE(assemble(s.independent, t0, ReferenceConfig{}, *ref, rep));
  EXPECT_GT(rep.max_junction_jump, 1e-4) << "independent subproblems do not meet exactly";
  EXPECT_EQ(rep.status, AssemblyStatus::kOk);
  EXPECT_EQ(rep.stride, 1u);
  ASSERT_EQ(ref->count, 4u * kKnots + 1);
  EXPECT_TRUE(ref->valid);
  EXPECT_EQ(ref->t_sample, t0);
  const double dt = s.results[0].dt;
  for (std::uint32_t i = 0; i < ref->count; ++i) EXPECT_NEAR(ref->knots[i].t, i * dt, 1e-12);
  // Away from the junctions (beyond the blend) the knots are the subproblems' own.
  const ReferenceConfig cfg;
  const int far = static_cast<int>(std::ceil(cfg.blend / dt)) + 1;
  for (std::size_t j = 0; j < 4; ++j) {
    for (int k = far; k <= kKnots - far; ++k) {
      const auto& kn = ref->knots[j * kKnots + uz(k)];
      for (int c = 0; c < 24; ++c) {
        ASSERT_DOUBLE_EQ(kn.x[uz(c)], s.independent[j].x[uz(k)](c));
        ASSERT_DOUBLE_EQ(kn.u[uz(c)], s.independent[j].u[uz(k)](c));
      }
      ASSERT_EQ(kn.contact, s.independent[j].contact[uz(k)]);
    }
  }
  // Continuity: no step between neighbouring knots larger than the subproblems' own largest step
  // plus a share of the junction jump spread over the blend.
  double own = 0.0;
  for (const auto& r : s.independent)
    for (int k = 0; k < kKnots; ++k) own = std::max(own, (r.x[uz(k + 1)] - r.x[uz(k)]).cwiseAbs().maxCoeff());
  double worst = 0.0;
  for (std::uint32_t i = 0; i + 1 < ref->count; ++i)
    for (int c = 0; c < 24; ++c) worst = std::max(worst, std::fabs(ref->knots[i + 1].x[uz(c)] - ref->knots[i].x[uz(c)]));
  std::printf("largest junction jump %.3e (smoothed), largest knot step %.3e (subproblems' own %.3e)\n", rep.max_junction_jump,
              worst, own);
  EXPECT_LE(worst, own + rep.max_junction_jump * 0.5 * 1.5 * dt / cfg.blend + 1e-12);
}

TEST(ReferenceAssembly, RefusesAFailedTransitionAndAsksForAnotherPlan) {
  const Solved& s = solved();
  std::vector<TransitionResult> r = s.results;
  r[2].status = swing_to::SolveStatus::kNotConverged;
  r[2].ipopt_status = -1;  // Maximum_Iterations_Exceeded
  auto ref = std::make_unique<msg::ReferenceTrajectory>();
  AssemblyReport rep;
  EXPECT_FALSE(assemble(r, 0, ReferenceConfig{}, *ref, rep));
  EXPECT_FALSE(ref->valid);
  EXPECT_EQ(rep.status, AssemblyStatus::kFailedTransition);
  EXPECT_EQ(rep.request.cause, msg::ReplanCause::kSwingToFailed);
  EXPECT_EQ(rep.request.transition, 2u);
  EXPECT_EQ(rep.request.ipopt_status, -1);
  // Out of order.
  std::vector<TransitionResult> swapped{s.results[1], s.results[0]};
  EXPECT_FALSE(assemble(swapped, 0, ReferenceConfig{}, *ref, rep));
  EXPECT_EQ(rep.status, AssemblyStatus::kNotContiguous);
  EXPECT_FALSE(assemble(std::span<const TransitionResult>(), 0, ReferenceConfig{}, *ref, rep));
}

// A receding plan: the last transition of one plan re-stated, then a newer plan numbered from
// its own stance 0. Refused without saying where the newer plan begins, and a run out of order
// within either plan is still refused.
TEST(ReferenceAssembly, AcceptsTheSeamOfARecedingPlanWhereItIsNamed) {
  const Solved& s = solved();
  std::vector<TransitionResult> r{s.results[3], s.results[0], s.results[1]};
  r[0].transition = 7;
  auto ref = std::make_unique<msg::ReferenceTrajectory>();
  AssemblyReport rep;
  EXPECT_FALSE(assemble(r, 0, ReferenceConfig{}, *ref, rep));
  EXPECT_EQ(rep.status, AssemblyStatus::kNotContiguous);
  EXPECT_EQ(rep.transition, 0u);
  ASSERT_TRUE(assemble(r, 0, ReferenceConfig{}, *ref, rep, 1));
  EXPECT_TRUE(ref->valid);
  EXPECT_EQ(rep.status, AssemblyStatus::kOk);
  std::swap(r[1], r[2]);
  EXPECT_FALSE(assemble(r, 0, ReferenceConfig{}, *ref, rep, 1));
  EXPECT_EQ(rep.status, AssemblyStatus::kNotContiguous);
  EXPECT_EQ(rep.transition, 0u);
}

TEST(ReferenceAssembly, ManyTransitionsAreStridedIntoTheFixedCapacity) {
  const Solved& s = solved();
  std::vector<TransitionResult> r;
  for (std::uint32_t j = 0; j < 8; ++j) {
    r.push_back(s.results[j % 4]);
    r.back().transition = j;
  }
  auto ref = std::make_unique<msg::ReferenceTrajectory>();
  AssemblyReport rep;
  ASSERT_TRUE(assemble(r, 0, ReferenceConfig{}, *ref, rep));
  EXPECT_EQ(rep.stride, 2u);
  EXPECT_LE(ref->count, msg::kMaxReferenceKnots);
  EXPECT_NEAR(ref->knots[ref->count - 1].t, 8 * kKnots * s.results[0].dt, 1e-12) << "the last knot is kept";
}

TEST(ReferenceAssembly, ContactSequenceFollowsTheKnots) {
  const Solved& s = solved();
  auto ref = std::make_unique<msg::ReferenceTrajectory>();
  AssemblyReport rep;
  ASSERT_TRUE(assemble(s.results, from_seconds(1.0), ReferenceConfig{}, *ref, rep));
  control::ContactSequence seq;
  contact_sequence(*ref, seq);
  // Per transition: all four, three (one foot in the air), all four: 4 transitions -> 9 modes.
  ASSERT_EQ(seq.count, 9u);
  control::Gait g;
  g.count = 1;
  g.modes[0] = {1.0, {true, true, true, true}};
  control::GaitSchedule gait(g, 0.0);
  gait.set_sequence(seq);
  for (std::uint32_t i = 0; i < ref->count; ++i) {
    const double t = 1.0 + ref->knots[i].t + 1e-9;
    EXPECT_EQ(gait.contact(t), ref->knots[i].contact) << "knot " << i;
  }
  EXPECT_NEAR(seq.start[1], 1.0 + 0.1, 1e-9);  // the first lift-off
}

TEST(ReplanEvents, CompletedAndTipping) {
  const Solved& s = solved();
  auto ref = std::make_unique<msg::ReferenceTrajectory>();
  AssemblyReport rep;
  ASSERT_TRUE(assemble(s.results, from_seconds(2.0), ReferenceConfig{}, *ref, rep));
  const ReplanMonitor mon(ReferenceConfig{});
  auto state_at = [&](double t, double roll) {
    msg::BaseState st;
    st.t_sample = from_seconds(t);
    swing_to::StateVector x;
    reference_state(*ref, t, x);
    st.world_T_base.translation = {x(6), x(7), x(8)};
    const Eigen::Matrix3d R = control::mpc::rotation_zyx(x.segment<3>(9)) * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()).toRotationMatrix();
    const Eigen::Quaterniond q(R);
    st.world_T_base.rotation = {q.w(), q.x(), q.y(), q.z()};
    st.valid = true;
    return st;
  };
  EXPECT_EQ(mon.check(*ref, state_at(2.5, 0.0)).cause, msg::ReplanCause::kNone);
  EXPECT_EQ(mon.check(*ref, state_at(2.5, 0.5)).cause, msg::ReplanCause::kTipping);
  EXPECT_EQ(mon.check(*ref, state_at(2.0 + 4 * 0.5, 0.0)).cause, msg::ReplanCause::kReferenceCompleted);
  msg::BaseState off = state_at(2.5, 0.0);
  off.world_T_base.translation[0] += 0.3;
  EXPECT_EQ(mon.check(*ref, off).cause, msg::ReplanCause::kTipping);
}

TEST(ReferenceAssembly, TheMpcTakesItInReferenceMode) {
  const Solved& s = solved();
  auto ref = std::make_unique<msg::ReferenceTrajectory>();
  AssemblyReport rep;
  ASSERT_TRUE(assemble(s.results, 0, ReferenceConfig{}, *ref, rep));
  control::mpc::CentroidalMpc mpc(*s.setup.model, s.setup.robot, control::mpc::MpcConfig{});
  mpc.set_reference(*ref);
  mpc.set_regions(s.scene.regions.get());
  control::ContactSequence seq;
  contact_sequence(*ref, seq);
  control::GaitSchedule gait(control::mpc::testing::trot_gait(), 0.0);
  gait.set_sequence(seq);
  msg::BaseState st = s.setup.standing(0.0);
  const swing_to::StateVector& x0 = s.results[0].x[0];
  st.world_T_base.translation = {x0(6), x0(7), x0(8)};
  for (int j = 0; j < 12; ++j) st.q[uz(j)] = x0(12 + j);
  const msg::MpcSolution& sol = mpc.step(st, gait);
  ASSERT_TRUE(sol.valid);
  // The MPC's plan of the swing leg (LH first) lands near the reference's touchdown.
  const auto& plan = mpc.plan()[2];
  ASSERT_GE(plan.count, 1u);
  std::array<Eigen::Vector3d, 4> feet;
  s.srbd.feet(s.results[0].x[uz(kKnots)], control::mpc::InputVector::Zero(), feet, nullptr);
  EXPECT_LT((plan.phase[0].target - feet[2]).head<2>().norm(), 0.02);
  EXPECT_NEAR(plan.phase[0].liftoff, 0.1, 1e-6);
  EXPECT_NEAR(plan.phase[0].touchdown, 0.4, 1e-6);
}

}  // namespace
}  // namespace quadpips::planning::reference
