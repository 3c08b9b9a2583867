#include "control/standup/standup.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "common/math/se3.hpp"
#include "common/math/interpolation.hpp"

namespace quadpips::control {

namespace {

Eigen::Quaterniond quat(const msg::Quatd& q) { return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized(); }

// Height of the base origin over its feet (mean over the legs, foot spheres' bottoms) from the
// leg kinematics and the attitude: independent of the terrain's height and of the base position.
double height_over_feet(const robot::RobotDescription& robot, const msg::BaseState& s) {
  const Eigen::Matrix3d R = quat(s.world_T_base.rotation).toRotationMatrix();
  const auto feet = robot.foot_positions(s.q);
  double h = 0.0;
  for (const auto& f : feet) h += -(R * f).z() + robot.foot_radius;
  return h / static_cast<double>(feet.size());
}

}  // namespace

msg::Joints static_stance_torques(const model::RigidBodyModel& model, const robot::RobotDescription& robot) {
  model::ModelData d;
  model::ConfigVector q = model::RigidBodyModel::neutral_configuration();
  q(2) = robot.nominal_base_height;
  for (std::size_t j = 0; j < msg::kJoints; ++j) q(7 + static_cast<Eigen::Index>(j)) = robot.nominal_joints[j];
  const model::VelocityVector v = model::VelocityVector::Zero();
  model.compute_all(q, v, d);
  // h = S' tau + J' f with J the stacked foot Jacobians: the base rows fix f (least norm), the
  // joint rows then give tau.
  Eigen::Matrix<double, 3 * model::kNumLegs, model::kNv> J;
  for (int i = 0; i < model::kNumLegs; ++i) J.middleRows<3>(3 * i) = d.foot_jacobian[static_cast<std::size_t>(i)];
  const Eigen::Matrix<double, 6, 3 * model::kNumLegs> A = J.leftCols<6>().transpose();
  const Eigen::Matrix<double, 6, 6> AAt = A * A.transpose();
  const Eigen::Matrix<double, 3 * model::kNumLegs, 1> f = A.transpose() * AAt.ldlt().solve(d.bias.head<6>());
  const model::VelocityVector jtf = J.transpose() * f;
  msg::Joints tau{};
  for (std::size_t j = 0; j < msg::kJoints; ++j) {
    const auto k = static_cast<Eigen::Index>(6 + j);
    tau[j] = std::clamp(d.bias(k) - jtf(k), -robot.limits[j].tau_max, robot.limits[j].tau_max);
  }
  return tau;
}

msg::Joints folded_posture(const robot::RobotDescription& robot) {
  constexpr double kKneeMargin = 0.2, kHipMargin = 0.1;  // rad from the joint limits
  msg::Joints q = robot.nominal_joints;
  for (std::size_t leg = 0; leg < msg::kLegs; ++leg) {
    const std::size_t hfe = 3 * leg + 1, kfe = 3 * leg + 2;
    const double kn = robot.nominal_joints[kfe];
    const double kf = kn < 0.0 ? robot.limits[kfe].q_min + kKneeMargin : robot.limits[kfe].q_max - kKneeMargin;
    q[kfe] = kf;
    const double scale = std::fabs(kn) > 1e-3 ? kf / kn : 1.0;
    q[hfe] = std::clamp(robot.nominal_joints[hfe] * scale, robot.limits[hfe].q_min + kHipMargin,
                        robot.limits[hfe].q_max - kHipMargin);
  }
  return q;
}

StandUp::StandUp(const model::RigidBodyModel& model, const robot::RobotDescription& robot, const StandUpConfig& cfg,
                 WholeBodyController& wbc)
    : robot_(robot), cfg_(cfg), wbc_(wbc), tau_hold_(static_stance_torques(model, robot)) {
  for (std::size_t j = 0; j < msg::kJoints; ++j) ref_.joint_position[j] = robot.nominal_joints[j];
  const double weight = model.total_mass() * 9.81 / static_cast<double>(msg::kLegs);
  for (auto& f : ref_.contact_force) f = Eigen::Vector3d(0, 0, weight);
}

void StandUp::step(const msg::BaseState& state, msg::JointCommand& cmd) noexcept {
  const double height = height_over_feet(robot_, state);
  if (t0_ < 0) {
    t0_ = state.t_sample;
    start_ = state.q;
    if (height > cfg_.already_standing_ratio * robot_.nominal_base_height) t0_ -= from_seconds(cfg_.duration);
  }
  if (!balancing_) {
    const double s = std::clamp(to_seconds(state.t_sample - t0_) / cfg_.duration, 0.0, 1.0);
    const double blend = math::smoothstep(s);
    const double rate = math::smoothstep_rate(s) / cfg_.duration;  // its time derivative
    cmd.mode = msg::CommandMode::kActive;
    for (std::size_t j = 0; j < msg::kJoints; ++j) {
      const double span = robot_.nominal_joints[j] - start_[j];
      cmd.q[j] = start_[j] + blend * span;
      cmd.dq[j] = rate * span;
      cmd.kp[j] = robot_.kp[j % msg::kJointsPerLeg];
      cmd.kd[j] = robot_.kd[j % msg::kJointsPerLeg];
      cmd.tau_ff[j] = blend * tau_hold_[j];
    }
    if (s >= 1.0 && height > cfg_.handover_height_ratio * robot_.nominal_base_height) {
      balancing_ = true;
      t_handover_ = state.t_sample;
      // The stance target: the nominal height over the feet' mean height, where it stood up.
      const auto& p = state.world_T_base.translation;
      ref_.base_position = Eigen::Vector3d(p[0], p[1], p[2] - height + robot_.nominal_base_height);
      const double yaw = math::yaw_of(quat(state.world_T_base.rotation));
      ref_.base_orientation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
    }
  }
  if (balancing_) {
    state_to_model(state, q_, v_);
    out_ = &wbc_.step(q_, v_, ref_);
    if (out_->status == WbcStatus::kFailed) ++failures_;
    wbc_.command(ref_, cmd);
  }
  cmd.t_sample = state.t_sample;
}

}  // namespace quadpips::control
