// The MPC's swings over the terrain between their ends (CentroidalMpc::set_terrain): the apex
// clears the highest terrain by swing.clearance, a swing in progress never lowers its apex, and
// without terrain the apex stays apex_height over the higher end.
#include <gtest/gtest.h>

#include <limits>

#include "mpc_fixture.hpp"

namespace quadpips::control::mpc {
namespace {

using testing::TrotInstance;

struct ConstantTerrain final : SwingTerrain {
  double z = -std::numeric_limits<double>::infinity();
  mutable int calls = 0;
  double highest_between(const Eigen::Vector3d&, const Eigen::Vector3d&) const noexcept override {
    ++calls;
    return z;
  }
};

// The first swing phase of leg `leg` that lifts off after t (nullptr: none in the horizon).
const SwingPlan::Phase* next_swing(const CentroidalMpc& mpc, std::size_t leg, double t) {
  const SwingPlan& p = mpc.plan()[leg];
  for (std::size_t j = 0; j < p.count; ++j) {
    if (p.phase[j].liftoff > t) return &p.phase[j];
  }
  return nullptr;
}

TEST(MpcSwingTerrain, ApexClearsTheTerrainBetweenTheEnds) {
  TrotInstance trot("anymal_c", 0.3);
  const double r = trot.setup.robot.foot_radius;
  const MpcConfig& cfg = trot.mpc->config();
  const SwingPlan::Phase* blind = next_swing(*trot.mpc, 0, 0.0);
  ASSERT_NE(blind, nullptr);
  const double ends = std::max(blind->trajectory.at(0.0).position.z(), blind->target.z());
  EXPECT_NEAR(blind->trajectory.apex_z(), ends + cfg.swing.apex_height, 1e-9);  // no terrain: the ends only

  ConstantTerrain barrier;
  barrier.z = 0.10;  // a barrier 10 cm tall between every swing's ends (ground at z = 0)
  trot.mpc->set_terrain(&barrier);
  trot.mpc->prepare(trot.state, trot.gait);
  EXPECT_GT(barrier.calls, 0);
  for (std::size_t leg = 0; leg < kLegs; ++leg) {
    const SwingPlan& p = trot.mpc->plan()[leg];
    ASSERT_GT(p.count, 0u) << "leg " << leg;
    for (std::size_t j = 0; j < p.count; ++j) {
      // The foot's bottom (centre - r) passes clearance over the barrier.
      EXPECT_NEAR(p.phase[j].trajectory.apex_z(), 0.10 + r + cfg.swing.clearance, 1e-9) << "leg " << leg << " swing " << j;
    }
  }
}

TEST(MpcSwingTerrain, SwingInProgressKeepsItsApexWhenTheTerrainDrops) {
  TrotInstance trot("anymal_c", 0.3);
  ConstantTerrain terrain;
  terrain.z = 0.10;
  trot.mpc->set_terrain(&terrain);
  trot.mpc->prepare(trot.state, trot.gait);
  const SwingPlan::Phase* first = next_swing(*trot.mpc, 0, 0.0);
  ASSERT_NE(first, nullptr);
  const double liftoff = first->liftoff, touchdown = first->touchdown;
  const double high_apex = first->trajectory.apex_z();

  // Mid-swing the terrain estimate drops (the barrier left the view): the swing in progress
  // keeps its apex; the swings after it take the new terrain.
  const double t_mid = 0.5 * (liftoff + touchdown);
  trot.mpc->prepare(trot.setup.standing(liftoff + 1e-3), trot.gait);  // just lifted off
  terrain.z = 0.0;
  trot.mpc->prepare(trot.setup.standing(t_mid), trot.gait);
  const SwingPlan& p = trot.mpc->plan()[0];
  ASSERT_GT(p.count, 0u);
  EXPECT_NEAR(p.phase[0].liftoff, liftoff, 1e-9);
  EXPECT_NEAR(p.phase[0].trajectory.apex_z(), high_apex, 1e-9);
  const SwingPlan::Phase* later = next_swing(*trot.mpc, 0, t_mid);
  ASSERT_NE(later, nullptr);
  EXPECT_LT(later->trajectory.apex_z(), high_apex - 0.02);
}

}  // namespace
}  // namespace quadpips::control::mpc
