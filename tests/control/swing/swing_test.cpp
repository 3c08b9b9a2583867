#include "control/swing/swing.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace quadpips::control {
namespace {

TEST(Swing, EndsExactlyWithZeroHorizontalVelocity) {
  const Eigen::Vector3d a(0.1, 0.2, 0.02), b(0.35, 0.15, 0.07);
  SwingTrajectory s(a, b, 0.4, -std::numeric_limits<double>::infinity(), SwingConfig{});
  EXPECT_LT((s.at(0.0).position - a).norm(), 1e-12);
  EXPECT_LT((s.at(0.4).position - b).norm(), 1e-12);
  EXPECT_LT(s.at(0.0).velocity.norm(), 1e-12);
  EXPECT_LT(s.at(0.4).velocity.norm(), 1e-12);
  EXPECT_NEAR(s.apex_z(), 0.07 + 0.08, 1e-12);
  EXPECT_NEAR(s.at(0.2).position.z(), s.apex_z(), 1e-12);
}

TEST(Swing, ClearsTheHighestTerrainBetweenTheFootholds) {
  // Stepping over a 0.12 m edge between two footholds at ground level.
  const Eigen::Vector3d a(0, 0, 0.02), b(0.3, 0, 0.02);
  SwingConfig cfg;
  cfg.apex_height = 0.05;
  SwingTrajectory s(a, b, 0.35, 0.12, cfg);
  EXPECT_NEAR(s.apex_z(), 0.12 + cfg.clearance, 1e-12);
  double zmax = -1;
  for (double t = 0; t <= 0.35; t += 0.001) zmax = std::max(zmax, s.at(t).position.z());
  EXPECT_GE(zmax, 0.12 + cfg.clearance - 1e-9);
}

TEST(Swing, TouchdownSpeedAndDerivativesMatchFiniteDifferences) {
  SwingConfig cfg;
  cfg.touchdown_speed = 0.3;
  SwingTrajectory s(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.2, -0.1, -0.05), 0.3, 0.0, cfg);
  EXPECT_NEAR(s.at(0.3).velocity.z(), -0.3, 1e-9);
  const double h = 1e-6;
  for (double t = 0.01; t < 0.3; t += 0.013) {
    const auto m = s.at(t - h), p = s.at(t + h), c = s.at(t);
    EXPECT_LT(((p.position - m.position) / (2 * h) - c.velocity).norm(), 1e-5) << t;
    EXPECT_LT(((p.velocity - m.velocity) / (2 * h) - c.acceleration).norm(), 1e-3) << t;
  }
  // Continuous through the apex.
  const double ta = 0.15;
  EXPECT_LT((s.at(ta - 1e-7).position - s.at(ta + 1e-7).position).norm(), 1e-6);
  EXPECT_LT((s.at(ta - 1e-7).velocity - s.at(ta + 1e-7).velocity).norm(), 1e-4);
}

TEST(Swing, ThroughItsApexRebuildsTheSameTrajectory) {
  // What a copy of a planned swing carries (lift-off, touchdown, duration, apex, its timing and
  // the touchdown speed) gives the planned trajectory back, sample for sample.
  SwingConfig cfg;
  cfg.touchdown_speed = 0.2;
  cfg.apex_fraction = 0.4;
  const SwingTrajectory planned(Eigen::Vector3d(0.1, 0.0, 0.03), Eigen::Vector3d(0.4, 0.05, 0.1), 0.36, 0.2, cfg);
  const SwingTrajectory copy = SwingTrajectory::through_apex(planned.liftoff(), planned.at(0.36).position, 0.36,
                                                             planned.apex_z(), planned.apex_fraction(),
                                                             planned.touchdown_speed());
  for (double t = 0.0; t <= 0.36; t += 0.009) {
    EXPECT_LT((copy.at(t).position - planned.at(t).position).norm(), 1e-12) << t;
    EXPECT_LT((copy.at(t).velocity - planned.at(t).velocity).norm(), 1e-9) << t;
    EXPECT_LT((copy.at(t).acceleration - planned.at(t).acceleration).norm(), 1e-7) << t;
  }
  EXPECT_NEAR(planned.apex_z(), 0.2 + cfg.clearance, 1e-12);
}

TEST(Swing, PeakVerticalSpeedIsTheFastestSampledRate) {
  // A 0.30 m step up in 0.4 s (ANYmal C onto a pegboard block: the rise alone is 0.38 m in
  // 0.2 s) and a step down that presses in at touchdown: the peak equals a dense sampling of v_z.
  SwingConfig cfg;
  const SwingTrajectory up(Eigen::Vector3d(0, 0, 0.03), Eigen::Vector3d(0.15, 0, 0.33), 0.4,
                           -std::numeric_limits<double>::infinity(), cfg);
  cfg.touchdown_speed = 0.5;
  const SwingTrajectory down(Eigen::Vector3d(0, 0, 0.33), Eigen::Vector3d(0.15, 0, 0.03), 0.4,
                             -std::numeric_limits<double>::infinity(), cfg);
  for (const SwingTrajectory* s : {&up, &down}) {
    double sampled = 0;
    for (int i = 0; i <= 100000; ++i) sampled = std::max(sampled, std::fabs(s->at(0.4 * i / 100000).velocity.z()));
    EXPECT_NEAR(s->peak_vertical_speed(), sampled, 1e-3 * sampled);
  }
  EXPECT_NEAR(up.peak_vertical_speed(), 1.875 * 0.38 / 0.2, 1e-9);  // 3.56 m/s: more than the legs give
  EXPECT_GT(down.peak_vertical_speed(), 1.875 * 0.08 / 0.2);        // the descent is the longer way
}

TEST(Swing, QuinticBlendBoundaryConditions) {
  double s, ds, dds;
  quintic_blend(0.0, s, ds, dds);
  EXPECT_EQ(s, 0.0);
  EXPECT_EQ(ds, 0.0);
  EXPECT_EQ(dds, 0.0);
  quintic_blend(1.0, s, ds, dds);
  EXPECT_NEAR(s, 1.0, 1e-15);
  EXPECT_NEAR(ds, 0.0, 1e-12);
  EXPECT_NEAR(dds, 0.0, 1e-12);
}

}  // namespace
}  // namespace quadpips::control
