#include "control/wbc/wbc.hpp"

#include <Eigen/Geometry>
#include <Eigen/QR>
#include <cmath>

namespace quadpips::control {

namespace {
constexpr int kMaxX = model::kNv + 3 * static_cast<int>(msg::kLegs);  // 30
constexpr int kMaxRows = 48;  // inequalities: 12 torques + 5 x 4 feet + 12 rates
using Mat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxRows, kMaxX>;
using SqMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxX, kMaxX>;
using Vec = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxRows, 1>;
using XVec = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxX, 1>;
using Qp = qp::WbcQp;
constexpr double kInf = std::numeric_limits<double>::infinity();

// Rotation vector of R (log map), robust near identity and pi.
Eigen::Vector3d log_map(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}
}  // namespace

struct WholeBodyController::Work {
  Qp qp;
  Qp::Problem prob;
  int n = 0, ns = 0;                       // variables, stance feet
  std::array<int, msg::kLegs> slot{};      // stance foot -> its force block index, -1 swing
  Mat A1, C, A2;
  Vec b1, l, u, b2;
  XVec x, target, weight;
  SqMat Z, Znext;
  Mat AZ;
};

WholeBodyController::WholeBodyController(const model::RigidBodyModel& model, const WbcConfig& cfg)
    : model_(model), cfg_(cfg), data_(std::make_unique<model::ModelData>()), w_(std::make_unique<Work>()) {}

WholeBodyController::~WholeBodyController() = default;

void state_to_model(const msg::BaseState& s, model::ConfigVector& q, model::VelocityVector& v) noexcept {
  const auto& t = s.world_T_base.translation;
  const auto& r = s.world_T_base.rotation;
  q.setZero();
  q.head<3>() = Eigen::Vector3d(t[0], t[1], t[2]);
  q.segment<4>(3) = Eigen::Vector4d(r[0], r[1], r[2], r[3]);
  for (int j = 0; j < model::kNumJoints; ++j) q(7 + j) = s.q[static_cast<std::size_t>(j)];
  v.setZero();
  v.head<3>() = Eigen::Vector3d(s.linear_velocity[0], s.linear_velocity[1], s.linear_velocity[2]);
  v.segment<3>(3) = Eigen::Vector3d(s.angular_velocity[0], s.angular_velocity[1], s.angular_velocity[2]);
  for (int j = 0; j < model::kNumJoints; ++j) v(6 + j) = s.dq[static_cast<std::size_t>(j)];
}

namespace {

// Null-space basis of the rows of A (columns of the result), via a rank-revealing QR of A'.
template <class MatA, class MatZ>
int null_space(const MatA& A, int n, MatZ& Z) {
  if (A.rows() == 0) {
    Z.setIdentity(n, n);
    return n;
  }
  Eigen::ColPivHouseholderQR<SqMat> qr(A.transpose());
  qr.setThreshold(1e-9);
  const int rank = static_cast<int>(qr.rank());
  SqMat Q = qr.householderQ();
  Z = Q.rightCols(n - rank);
  return n - rank;
}

}  // namespace

const WbcOutput& WholeBodyController::step(const model::ConfigVector& q, const model::VelocityVector& v,
                                           const WbcReference& ref) noexcept {
  Work& w = *w_;
  model::ModelData& d = *data_;
  model_.compute_all(q, v, d);

  // Decision variables: vdot (18) then the force of each stance foot.
  w.ns = 0;
  for (std::size_t i = 0; i < msg::kLegs; ++i) w.slot[i] = ref.contact[i] ? w.ns++ : -1;
  const int n = model::kNv + 3 * w.ns;
  w.n = n;
  const int nv = model::kNv;

  // ---- priority 1: equations of motion (base rows), stance feet still; torque and friction limits
  const int m1 = 6 + 3 * w.ns;
  w.A1.setZero(m1, n);
  w.b1.setZero(m1);
  w.A1.block(0, 0, 6, nv) = d.mass_matrix.topRows<6>();
  w.b1.head(6) = -d.bias.head<6>();
  // Inequality rows: joint torques (12), then 5 per stance foot, then joint rates (12).
  const int mi = model::kNumJoints + 5 * w.ns + model::kNumJoints;
  w.C.setZero(mi, n);
  w.l.setZero(mi);
  w.u.setZero(mi);
  w.C.block(0, 0, model::kNumJoints, nv) = d.mass_matrix.bottomRows<model::kNumJoints>();
  for (std::size_t i = 0; i < msg::kLegs; ++i) {
    const int s = w.slot[i];
    if (s < 0) continue;
    const auto& J = d.foot_jacobian[i];
    const int col = nv + 3 * s;
    w.A1.block(0, col, 6, 3) = -J.leftCols<6>().transpose();          // base rows of J' f
    w.C.block(0, col, model::kNumJoints, 3) = -J.rightCols<model::kNumJoints>().transpose();
    w.A1.block(6 + 3 * s, 0, 3, nv) = J;                               // J vdot + Jdot v = 0
    w.b1.segment(6 + 3 * s, 3) = -d.foot_bias_acceleration[i];
    // Friction pyramid about the surface normal.
    Eigen::Vector3d nrm = ref.surface_normal[i].squaredNorm() > 0.5 ? ref.surface_normal[i].normalized()
                                                                     : Eigen::Vector3d::UnitZ();
    Eigen::Vector3d t1 = nrm.cross(Eigen::Vector3d::UnitX());
    if (t1.norm() < 1e-6) t1 = nrm.cross(Eigen::Vector3d::UnitY());
    t1.normalize();
    const Eigen::Vector3d t2 = nrm.cross(t1);
    const int r = model::kNumJoints + 5 * s;
    w.C.block(r, col, 1, 3) = nrm.transpose();
    w.l(r) = 0.0;
    w.u(r) = cfg_.max_normal_force;
    const Eigen::Vector3d rows[4] = {t1 - cfg_.friction * nrm, -t1 - cfg_.friction * nrm, t2 - cfg_.friction * nrm,
                                     -t2 - cfg_.friction * nrm};
    for (int k = 0; k < 4; ++k) {
      w.C.block(r + 1 + k, col, 1, 3) = rows[k].transpose();
      w.l(r + 1 + k) = -kInf;
      w.u(r + 1 + k) = 0.0;
    }
  }
  for (int j = 0; j < model::kNumJoints; ++j) {
    const double h = d.bias(6 + j);
    w.l(j) = -cfg_.torque_limit[static_cast<std::size_t>(j)] - h;
    w.u(j) = cfg_.torque_limit[static_cast<std::size_t>(j)] - h;
  }
  // Joint rate limits: the rate a horizon ahead stays inside them, |dq + ddq h| <= dq_max (the
  // drives' hard limit; the swing tracking gives way instead).
  const int rv = model::kNumJoints + 5 * w.ns;
  for (int j = 0; j < model::kNumJoints; ++j) {
    const double lim = cfg_.joint_velocity_limit[static_cast<std::size_t>(j)];
    w.C(rv + j, 6 + j) = 1.0;
    w.l(rv + j) = lim > 0.0 ? (-lim - v(6 + j)) / cfg_.velocity_limit_horizon : -kInf;
    w.u(rv + j) = lim > 0.0 ? (lim - v(6 + j)) / cfg_.velocity_limit_horizon : kInf;
  }

  // ---- priority 2: base and swing-foot motion
  const Eigen::Matrix3d R = d.body[0].rotation;
  const Eigen::Vector3d p = d.body[0].position;
  const Eigen::Vector3d v_lin = v.head<3>();
  const Eigen::Vector3d w_world = R * v.segment<3>(3);
  const Eigen::Vector3d a_lin = ref.base_linear_acceleration +
                                cfg_.kp_base_linear.cwiseProduct(ref.base_position - p) +
                                cfg_.kd_base_linear.cwiseProduct(ref.base_linear_velocity - v_lin);
  const Eigen::Vector3d rot_err = log_map(ref.base_orientation.toRotationMatrix() * R.transpose());
  const Eigen::Vector3d alpha = ref.base_angular_acceleration + cfg_.kp_base_angular.cwiseProduct(rot_err) +
                                cfg_.kd_base_angular.cwiseProduct(ref.base_angular_velocity - w_world);
  const int m2 = 6 + 3 * (static_cast<int>(msg::kLegs) - w.ns);
  w.A2.setZero(m2, n);
  w.b2.setZero(m2);
  w.A2.block(0, 0, 6, 6).setIdentity();
  w.b2.head<3>() = a_lin;
  w.b2.segment<3>(3) = R.transpose() * alpha;  // body-frame angular acceleration (see model.hpp)
  int row = 6;
  for (std::size_t i = 0; i < msg::kLegs; ++i) {
    if (ref.contact[i]) continue;
    const auto& J = d.foot_jacobian[i];
    const Eigen::Vector3d pf = d.foot_position[i];
    const Eigen::Vector3d vf = J * v;
    const Eigen::Vector3d af = ref.foot_acceleration[i] + cfg_.kp_swing * (ref.foot_position[i] - pf) +
                               cfg_.kd_swing * (ref.foot_velocity[i] - vf);
    w.A2.block(row, 0, 3, nv) = J;
    w.b2.segment<3>(row) = af - d.foot_bias_acceleration[i];
    row += 3;
  }

  // ---- priority 3: contact forces towards the reference, small accelerations
  w.target.setZero(n);
  w.weight.setConstant(n, cfg_.regularisation);
  for (std::size_t i = 0; i < msg::kLegs; ++i) {
    const int s = w.slot[i];
    if (s < 0) continue;
    w.target.segment<3>(nv + 3 * s) = ref.contact_force[i];
    w.weight.segment<3>(nv + 3 * s).setConstant(cfg_.force_weight + cfg_.regularisation);
  }

  out_.status = WbcStatus::kOk;
  out_.qp_iterations = 0;
  bool relaxed = false;
  bool ok = false;
  for (int attempt = 0; attempt < 2 && !ok; ++attempt) {
    if (attempt == 1) {  // infeasible with the torque and rate limits: drop them, say so
      for (int j = 0; j < model::kNumJoints; ++j) {
        w.l(j) = w.l(rv + j) = -kInf;
        w.u(j) = w.u(rv + j) = kInf;
      }
      relaxed = true;
    }
    if (cfg_.hierarchical) {
      // Level 1: any x satisfying the hard constraints, smallest in the level-3 metric.
      w.prob.resize(n, m1, mi);
      w.prob.H.setZero();
      w.prob.H.diagonal() = w.weight;
      w.prob.g = -w.weight.cwiseProduct(w.target);
      w.prob.A_eq = w.A1;
      w.prob.b_eq = w.b1;
      w.prob.C = w.C;
      w.prob.l = w.l;
      w.prob.u = w.u;
      if (w.qp.solve(w.prob, true) != qp::QpStatus::kOptimal) continue;
      out_.qp_iterations += w.qp.iterations();
      w.x = w.qp.x();
      int k = null_space(w.A1, n, w.Z);
      // Levels 2 and 3 in the remaining null space, the level-1 inequalities kept.
      for (int level = 2; level <= 3 && k > 0; ++level) {
        w.prob.resize(k, 0, mi);
        if (level == 2) {
          w.AZ = w.A2 * w.Z;
          w.prob.H = w.AZ.transpose() * w.AZ;
          w.prob.g = w.AZ.transpose() * (w.A2 * w.x - w.b2);
        } else {
          w.prob.H = w.Z.transpose() * w.weight.asDiagonal() * w.Z;
          w.prob.g = w.Z.transpose() * w.weight.cwiseProduct(w.x - w.target);
        }
        w.prob.H.diagonal().array() += cfg_.regularisation;
        w.prob.C = w.C * w.Z;
        const Vec cx = w.C * w.x;
        w.prob.l = w.l - cx;
        w.prob.u = w.u - cx;
        if (w.qp.solve(w.prob, false) != qp::QpStatus::kOptimal) break;  // keep the level above
        out_.qp_iterations += w.qp.iterations();
        w.x += w.Z * w.qp.x();
        if (level == 2) {
          SqMat N;
          const int kn = null_space(w.AZ, k, N);
          w.Znext = w.Z * N.leftCols(kn);
          w.Z = w.Znext;
          k = kn;
        }
      }
      ok = true;
    } else {
      // Weighted: one QP, the same hard constraints, priorities 2 and 3 as weighted costs.
      w.prob.resize(n, m1, mi);
      w.prob.H = 1e2 * w.A2.transpose() * w.A2;
      w.prob.H.diagonal() += w.weight;
      w.prob.g = -1e2 * w.A2.transpose() * w.b2 - w.weight.cwiseProduct(w.target);
      w.prob.A_eq = w.A1;
      w.prob.b_eq = w.b1;
      w.prob.C = w.C;
      w.prob.l = w.l;
      w.prob.u = w.u;
      if (w.qp.solve(w.prob, true) != qp::QpStatus::kOptimal) continue;
      out_.qp_iterations += w.qp.iterations();
      w.x = w.qp.x();
      ok = true;
    }
  }
  if (!ok) {
    out_.status = WbcStatus::kFailed;
    return out_;
  }
  out_.status = relaxed ? WbcStatus::kTorqueLimitsRelaxed : WbcStatus::kOk;
  out_.vdot = w.x.head(nv);
  model::VelocityVector gen = d.mass_matrix * out_.vdot + d.bias;
  for (std::size_t i = 0; i < msg::kLegs; ++i) {
    const int s = w.slot[i];
    out_.force[i] = s < 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(w.x.segment<3>(nv + 3 * s));
    if (s >= 0) gen -= d.foot_jacobian[i].transpose() * out_.force[i];
  }
  for (int j = 0; j < model::kNumJoints; ++j) out_.tau[static_cast<std::size_t>(j)] = gen(6 + j);
  return out_;
}

void WholeBodyController::command(const WbcReference& ref, msg::JointCommand& out) const noexcept {
  out.mode = msg::CommandMode::kActive;
  for (std::size_t j = 0; j < msg::kJoints; ++j) {
    const double dq = ref.joint_velocity[j];
    const double drive = cfg_.joint_damping * dq + cfg_.joint_friction * std::tanh(dq / cfg_.friction_velocity);
    out.tau_ff[j] = out_.status == WbcStatus::kFailed ? 0.0 : out_.tau[j] + drive;
    out.q[j] = ref.joint_position[j];
    out.dq[j] = ref.joint_velocity[j];
    out.kp[j] = cfg_.kp_feedthrough;
    out.kd[j] = cfg_.kd_feedthrough;
  }
}

}  // namespace quadpips::control
