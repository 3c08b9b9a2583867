#include "control/swing/swing.hpp"

#include <algorithm>
#include <cmath>

namespace quadpips::control {

void quintic_blend(double u, double& s, double& ds, double& dds) noexcept {
  u = std::clamp(u, 0.0, 1.0);
  const double u2 = u * u, u3 = u2 * u;
  s = u3 * (10.0 - 15.0 * u + 6.0 * u2);
  ds = 30.0 * u2 * (1.0 - 2.0 * u + u2);
  dds = 60.0 * u * (1.0 - 3.0 * u + 2.0 * u2);
}

namespace {
// Quintic on [0, T] from (z0, v0, 0) to (z1, v1, 0): value, velocity, acceleration at t.
void quintic_segment(double z0, double v0, double z1, double v1, double T, double t, double& z, double& v,
                     double& a) noexcept {
  // Coefficients of z(t) = c0 + c1 t + c3 t^3 + c4 t^4 + c5 t^5 with zero end accelerations.
  const double h = z1 - z0;
  const double T2 = T * T, T3 = T2 * T, T4 = T3 * T, T5 = T4 * T;
  const double c0 = z0, c1 = v0;
  const double c3 = (20.0 * h - (8.0 * v1 + 12.0 * v0) * T) / (2.0 * T3);
  const double c4 = (-30.0 * h + (14.0 * v1 + 16.0 * v0) * T) / (2.0 * T4);
  const double c5 = (12.0 * h - 6.0 * (v1 + v0) * T) / (2.0 * T5);
  t = std::clamp(t, 0.0, T);
  const double t2 = t * t, t3 = t2 * t, t4 = t3 * t, t5 = t4 * t;
  z = c0 + c1 * t + c3 * t3 + c4 * t4 + c5 * t5;
  v = c1 + 3.0 * c3 * t2 + 4.0 * c4 * t3 + 5.0 * c5 * t4;
  a = 6.0 * c3 * t + 12.0 * c4 * t2 + 20.0 * c5 * t3;
}
}  // namespace

SwingTrajectory::SwingTrajectory(const Eigen::Vector3d& liftoff, const Eigen::Vector3d& touchdown,
                                 double duration, double terrain_max_z, const SwingConfig& cfg)
    : p0_(liftoff), p1_(touchdown), T_(std::max(duration, 1e-3)), vd_(cfg.touchdown_speed) {
  const double ends = std::max(liftoff.z(), touchdown.z());
  apex_ = std::max(ends + cfg.apex_height, std::isfinite(terrain_max_z) ? terrain_max_z + cfg.clearance : ends);
  ta_ = std::clamp(cfg.apex_fraction, 0.1, 0.9) * T_;
}

SwingTrajectory SwingTrajectory::through_apex(const Eigen::Vector3d& liftoff, const Eigen::Vector3d& touchdown,
                                              double duration, double apex_z, double apex_fraction,
                                              double touchdown_speed) noexcept {
  SwingTrajectory s;
  s.p0_ = liftoff;
  s.p1_ = touchdown;
  s.T_ = std::max(duration, 1e-3);
  s.apex_ = apex_z;
  s.ta_ = std::clamp(apex_fraction, 0.1, 0.9) * s.T_;
  s.vd_ = touchdown_speed;
  return s;
}

double SwingTrajectory::peak_vertical_speed() const noexcept {
  // Rise: a quintic from rest to rest peaks at its middle, 15/8 of the mean speed.
  double peak = 1.875 * std::fabs(apex_ - p0_.z()) / ta_;
  // Descent: it ends at -vd, so its peak may lie anywhere; the quartic v(t) is sampled finely.
  constexpr int kSamples = 64;
  for (int i = 0; i <= kSamples; ++i) {
    double z = 0, v = 0, a = 0;
    quintic_segment(apex_, 0.0, p1_.z(), -vd_, T_ - ta_, (T_ - ta_) * i / kSamples, z, v, a);
    peak = std::max(peak, std::fabs(v));
  }
  return peak;
}

SwingSample SwingTrajectory::at(double t) const noexcept {
  t = std::clamp(t, 0.0, T_);
  SwingSample out;
  double s = 0, ds = 0, dds = 0;
  quintic_blend(t / T_, s, ds, dds);
  out.position.head<2>() = p0_.head<2>() + s * (p1_ - p0_).head<2>();
  out.velocity.head<2>() = (ds / T_) * (p1_ - p0_).head<2>();
  out.acceleration.head<2>() = (dds / (T_ * T_)) * (p1_ - p0_).head<2>();
  double z = 0, v = 0, a = 0;
  if (t <= ta_) {
    quintic_segment(p0_.z(), 0.0, apex_, 0.0, ta_, t, z, v, a);
  } else {
    quintic_segment(apex_, 0.0, p1_.z(), -vd_, T_ - ta_, t - ta_, z, v, a);
  }
  out.position.z() = z;
  out.velocity.z() = v;
  out.acceleration.z() = a;
  return out;
}

}  // namespace quadpips::control
