#include "control/mpc/wbc_reference.hpp"

#include <algorithm>
#include <cmath>

#include "control/swing/swing.hpp"

namespace quadpips::control::mpc {

namespace {

constexpr std::size_t uz(int i) { return static_cast<std::size_t>(i); }

Eigen::Vector3d vec(const msg::Vec3f& a) { return {a[0], a[1], a[2]}; }

// The swing of leg `plan` in progress at t (null when none), and where its foot stands
// otherwise: the target of the last touchdown before t, or its stance before the first swing.
const msg::MpcLegPlan::Swing* in_swing(const msg::MpcLegPlan& plan, double t, Eigen::Vector3d& stance,
                                       Eigen::Vector3d& normal) {
  stance = vec(plan.stance);
  normal = vec(plan.stance_normal);
  const std::uint32_t n = std::min<std::uint32_t>(plan.count, msg::kMaxMpcSwings);
  for (std::uint32_t j = 0; j < n; ++j) {
    const msg::MpcLegPlan::Swing& s = plan.swing[j];
    if (t >= s.liftoff && t < s.touchdown) return &s;
    if (t >= s.touchdown) {
      stance = vec(s.target);
      normal = vec(s.normal);
    }
  }
  return nullptr;
}

}  // namespace

bool sample_wbc_reference(const SrbdModel& m, const msg::MpcSolution& sol, double t, WbcReference& out) noexcept {
  if (!sol.valid || sol.count < 2 || sol.count > msg::kMaxMpcKnots) return false;
  const int n = static_cast<int>(sol.count) - 1;  // intervals
  const double dt = sol.dt;
  const double s = std::clamp((t - to_seconds(sol.t_sample)) / dt, 0.0, static_cast<double>(n) - 1e-9);
  const int k = std::min(static_cast<int>(std::floor(s)), n - 1);
  const double a = s - k;
  const StateVector xk = Eigen::Map<const StateVector>(sol.x[uz(k)].data());
  const StateVector xk1 = Eigen::Map<const StateVector>(sol.x[uz(k + 1)].data());
  const InputVector u = Eigen::Map<const InputVector>(sol.u[uz(k)].data());
  const InputVector u1 = Eigen::Map<const InputVector>(sol.u[uz(std::min(k + 1, n - 1))].data());
  const StateVector x = (1.0 - a) * xk + a * xk1;
  out.base_position = x.segment<3>(kIdxPos);
  out.base_orientation = Eigen::Quaterniond(rotation_zyx(x.segment<3>(kIdxEuler)));
  m.base_twist(x, out.base_linear_velocity, out.base_angular_velocity);
  Eigen::Vector3d v0, w0, v1, w1;
  m.base_twist(xk, v0, w0);
  m.base_twist(xk1, v1, w1);
  out.base_linear_acceleration = (v1 - v0) / dt;
  out.base_angular_acceleration = (w1 - w0) / dt;
  std::array<Eigen::Vector3d, kLegs> pf0, pf1, vf0, vf1;
  m.feet(xk, u, pf0, &vf0);
  m.feet(xk1, u1, pf1, &vf1);
  int stance = 0;
  for (std::size_t i = 0; i < msg::kLegs; ++i) {
    Eigen::Vector3d p, normal;
    const msg::MpcLegPlan::Swing* swing = in_swing(sol.legs[i], t, p, normal);
    out.contact[i] = swing == nullptr;
    stance += swing != nullptr ? 0 : 1;
    if (swing != nullptr && sol.track_planned_swings) {
      const SwingSample planned =
          SwingTrajectory::through_apex(vec(swing->lift), vec(swing->target), swing->touchdown - swing->liftoff,
                                        swing->apex, swing->apex_fraction, swing->touchdown_speed)
              .at(t - swing->liftoff);
      out.foot_position[i] = planned.position;
      out.foot_velocity[i] = planned.velocity;
      out.foot_acceleration[i] = planned.acceleration;
      out.surface_normal[i] = Eigen::Vector3d::UnitZ();
    } else if (swing != nullptr) {
      out.foot_position[i] = (1.0 - a) * pf0[i] + a * pf1[i];
      out.foot_velocity[i] = (1.0 - a) * vf0[i] + a * vf1[i];
      out.foot_acceleration[i] = (vf1[i] - vf0[i]) / dt;
      out.surface_normal[i] = Eigen::Vector3d::UnitZ();
    } else {
      out.foot_position[i] = p;
      out.foot_velocity[i].setZero();
      out.foot_acceleration[i].setZero();
      out.surface_normal[i] = normal;
    }
  }
  const auto& knot_contact = sol.contact[uz(k)];
  const double share = stance > 0 ? m.mass * std::fabs(m.gravity.z()) / stance : 0.0;
  for (std::size_t i = 0; i < msg::kLegs; ++i) {
    if (!out.contact[i]) {
      out.contact_force[i].setZero();
    } else if (knot_contact[i]) {
      out.contact_force[i] = u.segment<3>(kIdxForce + 3 * static_cast<int>(i));
    } else {
      out.contact_force[i] = Eigen::Vector3d(0.0, 0.0, share);  // touched down between knots
    }
  }
  for (std::size_t j = 0; j < msg::kJoints; ++j) {
    out.joint_position[j] = x(kIdxJoints + static_cast<int>(j));
    out.joint_velocity[j] = u(kIdxJointVel + static_cast<int>(j));
  }
  return true;
}

}  // namespace quadpips::control::mpc
