// The WBC's reference sampled from a published MPC solution (control/mpc/wbc_reference.hpp): the
// message alone carries what the 1 kHz task needs, so a copy keeps giving the same reference
// after the MPC has moved on, its contact switches are the gait's (not the knots'), and stance
// feet stay where the plan put them.
#include <gtest/gtest.h>

#include "control/mpc/wbc_reference.hpp"
#include "tests/control/mpc/mpc_fixture.hpp"

namespace quadpips::control::mpc {
namespace {

class WbcReferenceOnRobot : public ::testing::TestWithParam<const char*> {};

TEST_P(WbcReferenceOnRobot, APublishedCopyGivesTheMpcsOwnReference) {
  testing::TrotInstance inst(GetParam(), 0.4);
  inst.mpc->step(inst.state, inst.gait);
  const msg::MpcSolution published = inst.mpc->solution();  // what the LET channel carries
  // The samples of the MPC itself, before it moves on.
  std::vector<WbcReference> want(600);
  for (std::size_t k = 0; k < want.size(); ++k) inst.mpc->wbc_reference(1e-3 * static_cast<double>(k), want[k]);
  // The MPC moves on (another command, a later state) ...
  msg::TwistCommand turn;
  turn.yaw_rate = 0.5;
  inst.mpc->set_command(turn);
  msg::BaseState later = inst.setup.standing(0.02);
  inst.mpc->step(later, inst.gait);
  // ... and the copy still gives exactly the reference the MPC gave for its solution.
  const SrbdModel& m = inst.mpc->srbd();
  for (std::size_t k = 0; k < want.size(); ++k) {
    WbcReference got;
    ASSERT_TRUE(sample_wbc_reference(m, published, 1e-3 * static_cast<double>(k), got));
    EXPECT_EQ(got.contact, want[k].contact) << k;
    EXPECT_EQ(got.base_position, want[k].base_position) << k;
    EXPECT_EQ(got.joint_position, want[k].joint_position) << k;
    for (std::size_t i = 0; i < msg::kLegs; ++i) {
      EXPECT_EQ(got.foot_position[i], want[k].foot_position[i]) << k << " leg " << i;
      EXPECT_EQ(got.contact_force[i], want[k].contact_force[i]) << k << " leg " << i;
    }
  }
}

TEST_P(WbcReferenceOnRobot, ContactsSwitchAtTheGaitsTimesAndStanceFeetStayPut) {
  testing::TrotInstance inst(GetParam(), 0.4);
  const msg::MpcSolution& sol = inst.mpc->step(inst.state, inst.gait);
  const SrbdModel& m = inst.mpc->srbd();
  std::array<Eigen::Vector3d, msg::kLegs> held{};
  std::array<bool, msg::kLegs> was_stance{};
  int switches = 0;
  for (int k = 0; k < 900; ++k) {
    const double t = 1e-3 * k + 5e-4;  // between the gait's mode boundaries (multiples of 0.3 s)
    WbcReference r;
    ASSERT_TRUE(sample_wbc_reference(m, sol, t, r));
    const ContactFlags want = inst.gait.contact(t);
    for (std::size_t i = 0; i < msg::kLegs; ++i) {
      ASSERT_EQ(r.contact[i], want[i]) << "t " << t << " leg " << i;
      if (r.contact[i] && was_stance[i]) {
        EXPECT_EQ(r.foot_position[i], held[i]) << "a stance foot does not move, t " << t;
      }
      if (r.contact[i] != was_stance[i] && k > 0) ++switches;
      if (r.contact[i]) {
        held[i] = r.foot_position[i];
        EXPECT_EQ(r.foot_velocity[i], Eigen::Vector3d::Zero());
      } else {
        EXPECT_EQ(r.contact_force[i], Eigen::Vector3d::Zero());
      }
      was_stance[i] = r.contact[i];
    }
  }
  EXPECT_GE(switches, 8) << "a trot over 0.9 s switches every leg at least twice";
  WbcReference untouched;
  untouched.base_position = Eigen::Vector3d(1, 2, 3);
  msg::MpcSolution invalid = sol;
  invalid.valid = false;
  EXPECT_FALSE(sample_wbc_reference(m, invalid, 0.1, untouched));
  EXPECT_EQ(untouched.base_position, Eigen::Vector3d(1, 2, 3));
}

TEST_P(WbcReferenceOnRobot, PlannedSwingsAreTrackedFromTheMessageAndEndOnTheirTargets) {
  // MpcConfig::swing_from_solution false: the swing feet follow the MPC's planned swing
  // trajectories (lift-off to the planned foothold), which the published message carries, so the
  // 1 kHz task tracks a swing that ends on its foothold whatever x*, u* do.
  MpcConfig cfg;
  cfg.swing_from_solution = false;
  testing::TrotInstance inst(GetParam(), 0.4, cfg);
  const msg::MpcSolution& sol = inst.mpc->step(inst.state, inst.gait);
  ASSERT_TRUE(sol.track_planned_swings);
  const SrbdModel& m = inst.mpc->srbd();
  int swings = 0;
  for (std::size_t i = 0; i < msg::kLegs; ++i) {
    const SwingPlan& plan = inst.mpc->plan()[i];
    for (std::size_t j = 0; j < plan.count; ++j) {
      const SwingPlan::Phase& ph = plan.phase[j];
      for (double u : {0.0, 0.25, 0.5, 0.75, 0.999}) {
        const double t = ph.liftoff + u * (ph.touchdown - ph.liftoff) + 1e-9;
        if (t > to_seconds(sol.t_sample) + sol.dt * static_cast<double>(sol.count - 1)) continue;
        WbcReference r;
        ASSERT_TRUE(sample_wbc_reference(m, sol, t, r));
        ASSERT_FALSE(r.contact[i]) << "leg " << i << " t " << t;
        const SwingSample want = ph.trajectory.at(t - ph.liftoff);
        EXPECT_LT((r.foot_position[i] - want.position).norm(), 1e-9) << "leg " << i << " t " << t;
        EXPECT_LT((r.foot_velocity[i] - want.velocity).norm(), 1e-9) << "leg " << i << " t " << t;
        if (u > 0.99) {
          EXPECT_LT((r.foot_position[i] - ph.target).norm(), 1e-4) << "lands on its foothold, leg " << i;
        }
      }
      ++swings;
    }
  }
  EXPECT_GE(swings, 4) << "a trot's horizon swings every leg";
  // The same solution marked for the feet of x*, u* gives another swing foot mid-swing.
  msg::MpcSolution from_solution = sol;
  from_solution.track_planned_swings = false;
  const SwingPlan::Phase& first = inst.mpc->plan()[0].phase[0];
  const double mid = 0.5 * (first.liftoff + first.touchdown);
  WbcReference a, b;
  ASSERT_TRUE(sample_wbc_reference(m, sol, mid, a));
  ASSERT_TRUE(sample_wbc_reference(m, from_solution, mid, b));
  EXPECT_GT((a.foot_position[0] - b.foot_position[0]).norm(), 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Robots, WbcReferenceOnRobot, ::testing::Values("go2", "anymal_c"));

}  // namespace
}  // namespace quadpips::control::mpc
