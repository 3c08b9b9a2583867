// The contact-aided Kalman estimator in the MuJoCo simulation, both robots, on noisy sensors,
// the controller closing its loop on the estimate (not the ground truth): 10 s standing on the
// WBC and 10 s trotting in place on the MPC. The base height error against the simulation's
// ground truth stays under 1 cm RMS (issue 6); the leg odometry works on the feet's contact
// points (LegOdometry), so the filter's ground height is the terrain's.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "common/testing/alloc_counter.hpp"
#include "tests/control/wbc/sim_rig.hpp"

namespace quadpips::control {
namespace {

using testing::SimRig;
using testing::SimRigOptions;
using testing::vec3;

struct Tracking {
  double height_rms = 0, height_max = 0, velocity_rms = 0, xy_drift = 0;
};

Tracking run(SimRig& rig, double seconds) {
  Tracking r;
  double h2 = 0, v2 = 0;
  long n = 0;
  const double t_end = rig.t() + seconds;
  while (rig.t() < t_end && !rig.sim->judge().done()) {
    rig.tick();
    const double e = rig.estimator_height_error();
    h2 += e * e;
    r.height_max = std::max(r.height_max, std::fabs(e));
    v2 += (vec3(rig.estimate.linear_velocity) - vec3(rig.gt.linear_velocity)).squaredNorm();
    ++n;
  }
  r.height_rms = std::sqrt(h2 / static_cast<double>(n));
  r.velocity_rms = std::sqrt(v2 / static_cast<double>(n));
  r.xy_drift = (vec3(rig.estimate.world_T_base.translation) - vec3(rig.gt.world_T_base.translation)).head<2>().norm();
  return r;
}

class EstimatorInSim : public ::testing::TestWithParam<const char*> {};

TEST_P(EstimatorInSim, TracksTheHeightStanding) {
  SimRigOptions o;
  o.robot = GetParam();
  o.control_on_estimator = true;
  SimRig rig(o);
  const Tracking r = run(rig, 10.0);
  std::printf("%s standing on the estimator: height RMS %.4f m (max %.4f), velocity RMS %.4f m/s, xy drift %.4f m\n",
              GetParam(), r.height_rms, r.height_max, r.velocity_rms, r.xy_drift);
  EXPECT_EQ(rig.sim->judge().verdict().outcome, sim::Outcome::kRunning) << rig.sim->judge().verdict().reason;
  EXPECT_LT(r.height_rms, 0.01);
  EXPECT_LT(r.velocity_rms, 0.05);
  EXPECT_LT(r.xy_drift, 0.02);
  EXPECT_EQ(rig.failures(), 0u);
}

TEST_P(EstimatorInSim, TracksTheHeightTrottingInPlace) {
  SimRigOptions o;
  o.robot = GetParam();
  o.control_on_estimator = true;
  o.trot_at = 0.0;
  SimRig rig(o);
  const Tracking r = run(rig, 10.0);
  std::printf("%s trotting on the estimator: height RMS %.4f m (max %.4f), velocity RMS %.4f m/s, xy drift %.4f m\n",
              GetParam(), r.height_rms, r.height_max, r.velocity_rms, r.xy_drift);
  EXPECT_TRUE(rig.trotting());
  EXPECT_EQ(rig.sim->judge().verdict().outcome, sim::Outcome::kRunning) << rig.sim->judge().verdict().reason;
  EXPECT_LT(r.height_rms, 0.01);
  EXPECT_LT(r.velocity_rms, 0.1);
  EXPECT_LT(r.xy_drift, 0.05);
  EXPECT_EQ(rig.failures(), 0u);
}

// The odometry's point is the foot sphere's contact point: at rest on flat ground its world
// height (estimate of base + R r) is the terrain's, not the foot radius above it.
TEST_P(EstimatorInSim, OdometryGivesContactPoints) {
  SimRigOptions o;
  o.robot = GetParam();
  o.noise = false;
  SimRig rig(o);
  for (int k = 0; k < 200; ++k) rig.tick();
  const Eigen::Quaterniond R(rig.gt.world_T_base.rotation[0], rig.gt.world_T_base.rotation[1], rig.gt.world_T_base.rotation[2],
                             rig.gt.world_T_base.rotation[3]);
  for (std::size_t i = 0; i < msg::kLegs; ++i) {
    const Eigen::Vector3d p = vec3(rig.gt.world_T_base.translation) + R * rig.in.foot_in_base[i];
    EXPECT_NEAR(p.z(), rig.sim->world().ground.z, 2e-3) << "leg " << i;  // contact softness: ~1 mm
    EXPECT_LT(rig.in.foot_vel_in_base[i].norm(), 0.02) << "leg " << i;
  }
}

TEST_P(EstimatorInSim, OdometryAndFilterStepsDoNotAllocate) {
  SimRigOptions o;
  o.robot = GetParam();
  SimRig rig(o);
  for (int k = 0; k < 20; ++k) rig.tick();
  EstimatorInput in = rig.in;
  msg::BaseState out;
  std::size_t allocations = 0;
  {
    quadpips::testing::AllocationCounter c;
    for (int k = 0; k < 100; ++k) {
      in.contact[0] = (k / 10) % 2 == 0;  // lift-offs and touchdowns re-anchor the contact point
      rig.odometry->compute(in);
      rig.estimator->step(in, out);
    }
    allocations = c.count();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_TRUE(out.valid);
}

INSTANTIATE_TEST_SUITE_P(Robots, EstimatorInSim, ::testing::Values("go2", "anymal_c"));

}  // namespace
}  // namespace quadpips::control
