// The MPC's swings over the terrain between their ends (CentroidalMpc::set_terrain): the apex
// clears the highest terrain by swing.clearance, a swing in progress never lowers its apex, and
// without terrain the apex stays apex_height over the higher end. A swing whose height profile
// is faster than MpcConfig::max_swing_speed follows the reference's swing height.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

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

// A reference whose base (nominal joints, so its feet too) rises `rise` metres over its first
// `duration` seconds, then holds: each swing's touchdown is that much higher than its lift-off.
std::unique_ptr<msg::ReferenceTrajectory> rising_reference(const testing::RobotSetup& rs, double rise, double duration) {
  auto ref = std::make_unique<msg::ReferenceTrajectory>();
  const double dt = 0.015;
  for (double t = 0; t <= 1.5 && ref->count < msg::kMaxReferenceKnots; t += dt) {
    ref->knots[ref->count++] = testing::nominal_knot(
        rs, t, Eigen::Vector3d(0.0, 0.0, rs.robot.nominal_base_height + rise * std::min(t / duration, 1.0)),
        Eigen::Vector3d(0.0, 0.0, t < duration ? rise / duration : 0.0), ContactFlags{true, true, true, true});
  }
  ref->valid = true;
  return ref;
}

TEST(MpcSwingHeight, ASwingTooFastForTheLegsFollowsTheReferencesHeight) {
  // The trot's first swings (0.3 s) onto footholds 0.30 m higher: the quintic would rise 0.38 m in
  // 0.15 s (4.75 m/s). At 2 m/s it takes the reference's foot height, knot by knot; off, its own.
  MpcConfig cfg;
  cfg.max_swing_speed = 2.0;
  for (const bool limited : {true, false}) {
    TrotInstance trot("anymal_c", 0.0, limited ? cfg : MpcConfig{});
    const auto ref = rising_reference(trot.setup, 0.30, 0.3);
    trot.mpc->set_reference(*ref);
    trot.mpc->prepare(trot.state, trot.gait);
    const SwingPlan::Phase* first = next_swing(*trot.mpc, 0, -1.0);
    ASSERT_NE(first, nullptr);
    EXPECT_GT(first->trajectory.peak_vertical_speed(), 4.0);
    EXPECT_EQ(first->height_from_reference, limited);
    std::array<Eigen::Vector3d, kLegs> stand;
    trot.mpc->srbd().feet(trot.mpc->measured_state(), InputVector::Zero(), stand, nullptr);
    int checked = 0;
    double max_gap = 0;  // the quintic against the reference's height
    for (std::size_t k = 0; k < trot.mpc->ocp().data().size(); ++k) {
      const double t = static_cast<double>(k) * cfg.dt;
      if (t <= first->liftoff + 1e-9 || t >= first->touchdown - 1e-9) continue;
      const KnotData& kd = trot.mpc->ocp().data()[k];
      const double reference_z = stand[0].z() + 0.30 * std::min(t / 0.3, 1.0);
      const double own_z = first->trajectory.at(t - first->liftoff).position.z();
      EXPECT_NEAR(kd.swing_z[0], limited ? reference_z : own_z, 1e-9) << "t " << t;
      EXPECT_NEAR(kd.swing_vz[0], limited ? 1.0 : first->trajectory.at(t - first->liftoff).velocity.z(), 1e-9) << "t " << t;
      max_gap = std::max(max_gap, std::fabs(own_z - reference_z));
      ++checked;
    }
    EXPECT_GT(checked, 5);
    EXPECT_GT(max_gap, 0.05);  // the two profiles really differ
  }
}

TEST(MpcSwingHeight, SwingsTheLegsCanFollowKeepTheirOwnProfile) {
  // Footholds 5 cm higher (a stair): 0.13 m in 0.15 s peaks at 1.6 m/s, under the 2 m/s bound.
  MpcConfig cfg;
  cfg.max_swing_speed = 2.0;
  TrotInstance trot("anymal_c", 0.0, cfg);
  const auto ref = rising_reference(trot.setup, 0.05, 0.3);
  trot.mpc->set_reference(*ref);
  trot.mpc->prepare(trot.state, trot.gait);
  for (std::size_t leg = 0; leg < kLegs; ++leg) {
    const SwingPlan& p = trot.mpc->plan()[leg];
    ASSERT_GT(p.count, 0u);
    for (std::size_t j = 0; j < p.count; ++j) {
      EXPECT_LT(p.phase[j].trajectory.peak_vertical_speed(), 2.0) << "leg " << leg << " swing " << j;
      EXPECT_FALSE(p.phase[j].height_from_reference);
    }
  }
}

}  // namespace
}  // namespace quadpips::control::mpc
