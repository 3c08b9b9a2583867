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

INSTANTIATE_TEST_SUITE_P(Robots, WbcReferenceOnRobot, ::testing::Values("go2", "anymal_c"));

}  // namespace
}  // namespace quadpips::control::mpc
