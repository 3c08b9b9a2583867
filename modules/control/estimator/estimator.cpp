#include "control/estimator/estimator.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

namespace quadpips::control {

namespace {
constexpr int kM = 7 * static_cast<int>(msg::kLegs);  // per leg: position 3, velocity 3, height 1
using MeasVec = Eigen::Matrix<double, kM, 1>;
using MeasMat = Eigen::Matrix<double, kM, StateEstimator::kN>;
using MeasCov = Eigen::Matrix<double, kM, kM>;

Eigen::Quaterniond quat(const msg::Quatd& q) { return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized(); }
Eigen::Vector3d vec(const msg::Vec3f& v) { return Eigen::Vector3d(v[0], v[1], v[2]); }
msg::Vec3f arr(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
}  // namespace

StateEstimator::StateEstimator(const EstimatorConfig& cfg) : cfg_(cfg) {}

void StateEstimator::reset(const Eigen::Vector3d& base_position, const EstimatorInput& in) {
  const Eigen::Matrix3d R = quat(in.imu.orientation).toRotationMatrix();
  x_.setZero();
  x_.segment<3>(0) = base_position;
  for (std::size_t i = 0; i < msg::kLegs; ++i) {
    x_.segment<3>(6 + 3 * static_cast<int>(i)) = base_position + R * in.foot_in_base[i];
  }
  P_ = StateMat::Identity() * 1e-4;
  initialised_ = true;
}

void StateEstimator::step(const EstimatorInput& in, msg::BaseState& out) noexcept {
  const Eigen::Quaterniond q = quat(in.imu.orientation);
  const Eigen::Matrix3d R = q.toRotationMatrix();
  const Eigen::Vector3d w = vec(in.imu.gyro);
  if (!initialised_) {
    // Without a known start, the base starts above its stance feet at the ground height.
    double mean_foot_z = 0.0;
    for (const auto& r : in.foot_in_base) mean_foot_z += (R * r).z() / static_cast<double>(msg::kLegs);
    reset(Eigen::Vector3d(0.0, 0.0, cfg_.ground_height - mean_foot_z), in);
  }
  const double dt = in.dt;

  // --- predict
  const Eigen::Vector3d a = R * vec(in.imu.accel) + Eigen::Vector3d(0.0, 0.0, -cfg_.gravity);
  x_.segment<3>(0) += x_.segment<3>(3) * dt + 0.5 * dt * dt * a;
  x_.segment<3>(3) += a * dt;
  StateMat F = StateMat::Identity();
  F.block<3, 3>(0, 3) = Eigen::Matrix3d::Identity() * dt;
  StateMat Q = StateMat::Zero();
  Q.block<3, 3>(0, 0).diagonal().setConstant(cfg_.imu_position_noise * dt);
  Q.block<3, 3>(3, 3).diagonal().setConstant(cfg_.imu_accel_noise * cfg_.imu_accel_noise * dt);
  for (std::size_t i = 0; i < msg::kLegs; ++i) {
    const double n = in.contact[i] ? cfg_.foot_process_noise : cfg_.swing_process_noise;
    Q.block<3, 3>(6 + 3 * static_cast<int>(i), 6 + 3 * static_cast<int>(i)).diagonal().setConstant(n * n * dt);
  }
  P_ = F * P_ * F.transpose() + Q;

  // --- update
  MeasMat H = MeasMat::Zero();
  MeasVec y = MeasVec::Zero();
  MeasVec r_diag = MeasVec::Zero();
  constexpr double kUntrusted = 1e6;  // variance of a measurement a swing foot cannot give
  for (std::size_t i = 0; i < msg::kLegs; ++i) {
    const int li = static_cast<int>(i);
    const int row = 7 * li;
    const int foot = 6 + 3 * li;
    const Eigen::Vector3d r = R * in.foot_in_base[i];
    const Eigen::Vector3d v_rel = R * (w.cross(in.foot_in_base[i]) + in.foot_vel_in_base[i]);
    // Foot position relative to the base (every foot).
    H.block<3, 3>(row, 0) = -Eigen::Matrix3d::Identity();
    H.block<3, 3>(row, foot) = Eigen::Matrix3d::Identity();
    y.segment<3>(row) = r;
    r_diag.segment<3>(row).setConstant(cfg_.foot_position_noise * cfg_.foot_position_noise);
    // Base velocity from a non-slipping stance foot.
    H.block<3, 3>(row + 3, 3) = Eigen::Matrix3d::Identity();
    y.segment<3>(row + 3) = -v_rel;
    r_diag.segment<3>(row + 3).setConstant(in.contact[i] ? cfg_.foot_velocity_noise * cfg_.foot_velocity_noise
                                                         : kUntrusted);
    // Stance foot on the ground.
    H(row + 6, foot + 2) = 1.0;
    y(row + 6) = cfg_.ground_height;
    r_diag(row + 6) = in.contact[i] && cfg_.use_foot_height ? cfg_.foot_height_noise * cfg_.foot_height_noise
                                                            : kUntrusted;
  }
  const MeasVec innovation = y - H * x_;
  MeasCov S = H * P_ * H.transpose();
  S.diagonal() += r_diag;
  const Eigen::LDLT<MeasCov> ldlt(S);
  const Eigen::Matrix<double, kM, kN> SinvH = ldlt.solve(H);
  const MeasVec Sinv_innov = ldlt.solve(innovation);
  x_ += P_ * H.transpose() * Sinv_innov;
  P_ = (StateMat::Identity() - P_ * H.transpose() * SinvH) * P_;
  P_ = 0.5 * (P_ + P_.transpose()).eval();

  out.t_sample = in.t_sample;
  out.world_T_base.rotation = {q.w(), q.x(), q.y(), q.z()};
  out.world_T_base.translation = arr(x_.segment<3>(0));
  out.linear_velocity = arr(x_.segment<3>(3));
  out.angular_velocity = in.imu.gyro;
  out.q = in.q;
  out.dq = in.dq;
  for (std::size_t i = 0; i < msg::kLegs; ++i) {
    out.foot_position[i] = arr(x_.segment<3>(6 + 3 * static_cast<int>(i)));
  }
  out.contact = in.contact;
  out.valid = x_.allFinite();
}

void StateEstimator::from_ground_truth(const msg::GroundTruth& gt, const EstimatorInput& in,
                                       msg::BaseState& out) noexcept {
  out.t_sample = gt.t_sample;
  out.world_T_base = gt.world_T_base;
  out.linear_velocity = gt.linear_velocity;
  out.angular_velocity = gt.angular_velocity;
  out.q = in.q;
  out.dq = in.dq;
  out.foot_position = gt.foot_position;
  out.contact = gt.foot_contact;
  out.valid = true;
}

LegOdometry::LegOdometry(const model::RigidBodyModel& model, double foot_radius)
    : model_(model), radius_(foot_radius), d_(std::make_unique<model::ModelData>()) {}

LegOdometry::~LegOdometry() = default;

void LegOdometry::compute(EstimatorInput& in) noexcept {
  // The model with its base at the origin, at rest: world coordinates are base coordinates and
  // the foot velocities are relative to the base.
  model::ConfigVector q = model::ConfigVector::Zero();
  q(3) = 1.0;
  model::VelocityVector v = model::VelocityVector::Zero();
  for (std::size_t j = 0; j < msg::kJoints; ++j) {
    q(7 + static_cast<Eigen::Index>(j)) = in.q[j];
    v(6 + static_cast<Eigen::Index>(j)) = in.dq[j];
  }
  model_.update_kinematics(q, v, *d_);
  model_.compute_foot_jacobians(*d_);
  const Eigen::Matrix3d Rb = quat(in.imu.orientation).toRotationMatrix();  // world_R_base
  const Eigen::Vector3d w = vec(in.imu.gyro);                                // base rate, base axes
  const Eigen::Vector3d down = Rb.transpose() * Eigen::Vector3d(0.0, 0.0, -radius_);
  for (std::size_t i = 0; i < msg::kLegs; ++i) {
    const auto b = static_cast<std::size_t>(model_.foot_body(static_cast<int>(i)));
    const Eigen::Matrix3d& R = d_->body[b].rotation;                    // base_R_link
    const Eigen::Vector3d omega = R * d_->velocity[b].head<3>();        // link rate, base axes
    if (!in.contact[i] || !was_contact_[i]) sole_[i] = R.transpose() * down;
    was_contact_[i] = in.contact[i];
    const Eigen::Vector3d& c = d_->foot_position[i];
    const Eigen::Vector3d dc = d_->foot_jacobian[i] * v;
    const Eigen::Vector3d arm = R * sole_[i];
    // Horizontally the touched-down point; vertically the sphere's lowest point (the held point
    // rises by r (1 - cos theta) as the link turns by theta, which would bias the height: 1.3 cm
    // after an ANYmal's stand-up from lying). Velocities in the world, as the filter uses them.
    Eigen::Vector3d p = c + arm;
    p += Rb.transpose() * Eigen::Vector3d(0.0, 0.0, -radius_ - (Rb * arm).z());
    const Eigen::Vector3d v_point = Rb * (w.cross(c + arm) + dc + omega.cross(arm));
    const Eigen::Vector3d v_centre = Rb * (w.cross(c) + dc);
    const Eigen::Vector3d v_world(v_point.x(), v_point.y(), v_centre.z());
    in.foot_in_base[i] = p;
    in.foot_vel_in_base[i] = Rb.transpose() * v_world - w.cross(p);  // the filter forms R (w x p + dp)
  }
}

}  // namespace quadpips::control
