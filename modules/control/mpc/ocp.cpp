#include "control/mpc/ocp.hpp"
#include "common/math/se3.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

namespace quadpips::control::mpc {

namespace {

using math::skew;

constexpr std::size_t uz(int i) { return static_cast<std::size_t>(i); }

// Everything the dynamics and constraints of one knot share.
struct Cache {
  Eigen::Matrix3d R;
  std::array<Eigen::Matrix3d, 3> dR;
  Eigen::Vector3d w;       // base-frame angular velocity
  Eigen::Matrix3d dw_dk;   // dw / d(k/m)
  Eigen::Matrix3d dw_dth;  // dw / dtheta (column j)
  std::array<LegKinematics, kLegs> leg;
};

void fill_cache(const SrbdModel& m, const StateVector& x, bool derivatives, Cache& c) {
  const Eigen::Vector3d th = x.segment<3>(kIdxEuler);
  rotation_zyx_derivatives(th, c.R, c.dR);
  const Eigen::Vector3d kap = x.segment<3>(kIdxMom);
  c.w = m.inertia_inv * (c.R.transpose() * kap);
  for (int i = 0; i < kLegs; ++i) {
    leg_kinematics(m.legs[uz(i)], x.segment<3>(kIdxJoints + 3 * i), c.leg[uz(i)]);
  }
  if (derivatives) {
    c.dw_dk = m.inertia_inv * c.R.transpose();
    for (int j = 0; j < 3; ++j) c.dw_dth.col(j) = m.inertia_inv * (c.dR[uz(j)].transpose() * kap);
  }
}

// Foot velocity (world) of leg i and, when asked, its derivatives: Vx (3 x 24) and Vu (3 x 24).
Eigen::Vector3d foot_velocity(const SrbdModel& m, const Cache& c, const StateVector& x, const InputVector& u, int i,
                              Eigen::Matrix<double, 3, kNx>* Vx, Eigen::Matrix<double, 3, kNu>* Vu) {
  const LegKinematics& lk = c.leg[uz(i)];
  const Eigen::Vector3d s = lk.foot - m.com;
  const Eigen::Vector3d qd = u.segment<3>(kIdxJointVel + 3 * i);
  const Eigen::Vector3d nu = c.w.cross(s) + lk.jacobian * qd;
  const Eigen::Vector3d v = x.segment<3>(kIdxVcom) + c.R * nu;
  if (Vx != nullptr) {
    Vx->setZero();
    Vu->setZero();
    Vx->block<3, 3>(0, kIdxVcom).setIdentity();
    const Eigen::Matrix3d RmS = -c.R * skew(s);
    Vx->block<3, 3>(0, kIdxMom) = RmS * c.dw_dk;
    for (int j = 0; j < 3; ++j) Vx->col(kIdxEuler + j) = c.dR[uz(j)] * nu;
    Vx->block<3, 3>(0, kIdxEuler) += RmS * c.dw_dth;
    Vx->block<3, 3>(0, kIdxJoints + 3 * i) =
        c.R * (skew(c.w) * lk.jacobian + leg_jacobian_derivative(lk, qd));
    Vu->block<3, 3>(0, kIdxJointVel + 3 * i) = c.R * lk.jacobian;
  }
  return v;
}

// Foot centre (world) of leg i and its derivative (3 x 24).
Eigen::Vector3d foot_position(const Cache& c, const StateVector& x, int i, Eigen::Matrix<double, 3, kNx>* Px) {
  const LegKinematics& lk = c.leg[uz(i)];
  if (Px != nullptr) {
    Px->setZero();
    Px->block<3, 3>(0, kIdxPos).setIdentity();
    for (int j = 0; j < 3; ++j) Px->col(kIdxEuler + j) = c.dR[uz(j)] * lk.foot;
    Px->block<3, 3>(0, kIdxJoints + 3 * i) = c.R * lk.jacobian;
  }
  return x.segment<3>(kIdxPos) + c.R * lk.foot;
}

}  // namespace

// ------------------------------------------------------------------ leg kinematics

LegChain3 LegChain3::from_description(const robot::LegChain& chain, std::size_t leg) {
  LegChain3 out;
  Eigen::Isometry3d acc = Eigen::Isometry3d::Identity();
  std::size_t joints = 0;
  for (std::size_t s = 0; s < chain.count; ++s) {
    const auto& seg = chain.segments[s];
    acc = acc * seg.parent_T_joint;
    if (seg.joint < 0) continue;
    if (joints >= 3 || static_cast<std::size_t>(seg.joint) != leg * 3 + joints) {
      throw std::runtime_error("mpc: leg " + std::to_string(leg) +
                               " is not three revolute joints HAA, HFE, KFE in order (joint index " +
                               std::to_string(seg.joint) + ")");
    }
    out.rotation[joints] = acc.linear();
    out.position[joints] = acc.translation();
    out.axis[joints] = seg.axis.normalized();
    acc = Eigen::Isometry3d::Identity();
    ++joints;
  }
  if (joints != 3) throw std::runtime_error("mpc: leg " + std::to_string(leg) + " has " + std::to_string(joints) + " joints, expected 3");
  out.foot = acc.translation();
  return out;
}

void leg_kinematics(const LegChain3& chain, const Eigen::Vector3d& q, LegKinematics& out) noexcept {
  Eigen::Matrix3d Rc = Eigen::Matrix3d::Identity();
  Eigen::Vector3d pc = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) {
    pc += Rc * chain.position[uz(k)];
    Rc = Rc * chain.rotation[uz(k)];
    out.origin[uz(k)] = pc;
    out.axis[uz(k)] = Rc * chain.axis[uz(k)];
    Rc = Rc * Eigen::AngleAxisd(q(k), chain.axis[uz(k)]).toRotationMatrix();
  }
  out.foot = pc + Rc * chain.foot;
  for (int k = 0; k < 3; ++k) out.jacobian.col(k) = out.axis[uz(k)].cross(out.foot - out.origin[uz(k)]);
}

Eigen::Matrix3d leg_jacobian_derivative(const LegKinematics& k, const Eigen::Vector3d& qd) noexcept {
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (int m = 0; m < 3; ++m) {
    const Eigen::Vector3d& am = k.axis[uz(m)];
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector3d& aj = k.axis[uz(j)];
      Eigen::Vector3d dJ;
      if (m <= j) {
        const Eigen::Vector3d r = k.foot - k.origin[uz(j)];
        dJ = am.cross(aj).cross(r) + aj.cross(am.cross(r));
      } else {
        dJ = aj.cross(am.cross(k.foot - k.origin[uz(m)]));
      }
      H.col(m) += qd(j) * dJ;
    }
  }
  return H;
}

double leg_inverse_kinematics(const LegChain3& chain, const Eigen::Vector3d& target, const Eigen::Vector3d& lower,
                              const Eigen::Vector3d& upper, Eigen::Vector3d& q) noexcept {
  LegKinematics k;
  double err = 0.0;
  for (int it = 0; it < 20; ++it) {
    leg_kinematics(chain, q, k);
    const Eigen::Vector3d e = target - k.foot;
    err = e.norm();
    if (err < 1e-9) break;
    const Eigen::Matrix3d JtJ = k.jacobian.transpose() * k.jacobian + 1e-6 * Eigen::Matrix3d::Identity();
    Eigen::Vector3d dq = JtJ.ldlt().solve(k.jacobian.transpose() * e);
    const double step = dq.norm();
    if (step > 0.3) dq *= 0.3 / step;  // stay in the basin of the current knee branch
    q = (q + dq).cwiseMax(lower).cwiseMin(upper);
  }
  leg_kinematics(chain, q, k);
  return (target - k.foot).norm();
}

// ------------------------------------------------------------------ Euler angles

Eigen::Matrix3d rotation_zyx(const Eigen::Vector3d& th) noexcept {
  return (Eigen::AngleAxisd(th(0), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(th(1), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(th(2), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

void rotation_zyx_derivatives(const Eigen::Vector3d& th, Eigen::Matrix3d& R, std::array<Eigen::Matrix3d, 3>& dR) noexcept {
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(th(0), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d Ry = Eigen::AngleAxisd(th(1), Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d Rx = Eigen::AngleAxisd(th(2), Eigen::Vector3d::UnitX()).toRotationMatrix();
  R = Rz * Ry * Rx;
  dR[0] = skew(Eigen::Vector3d::UnitZ()) * R;
  dR[1] = Rz * skew(Eigen::Vector3d::UnitY()) * Ry * Rx;
  dR[2] = R * skew(Eigen::Vector3d::UnitX());
}

Eigen::Vector3d euler_zyx(const Eigen::Matrix3d& R, double yaw_hint) noexcept {
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  double yaw = std::atan2(R(1, 0), R(0, 0));
  yaw += 2.0 * M_PI * std::round((yaw_hint - yaw) / (2.0 * M_PI));
  return Eigen::Vector3d(yaw, pitch, roll);
}

// ------------------------------------------------------------------ the single rigid body

SrbdModel SrbdModel::build(const model::RigidBodyModel& model, const robot::RobotDescription& robot) {
  SrbdModel m;
  model::ConfigVector q = model::RigidBodyModel::neutral_configuration();
  for (int j = 0; j < model::kNumJoints; ++j) q(7 + j) = robot.nominal_joints[uz(j)];
  const model::VelocityVector v = model::VelocityVector::Zero();
  auto d = std::make_unique<model::ModelData>();
  model.update_kinematics(q, v, *d);
  model.compute_mass_matrix(*d);
  m.mass = model.total_mass();
  m.inertia = d->centroidal_matrix.block<3, 3>(3, 3) / m.mass;  // base at identity: the locked inertia about the CoM
  m.inertia = 0.5 * (m.inertia + m.inertia.transpose()).eval();
  m.inertia_inv = m.inertia.inverse();
  m.com = d->com;
  for (std::size_t i = 0; i < msg::kLegs; ++i) m.legs[i] = LegChain3::from_description(robot.legs[i], i);
  for (std::size_t j = 0; j < msg::kJoints; ++j) {
    m.q_min[j] = robot.limits[j].q_min;
    m.q_max[j] = robot.limits[j].q_max;
    m.dq_max[j] = robot.limits[j].dq_max;
    m.nominal_joints[j] = robot.nominal_joints[j];
  }
  m.foot_radius = robot.foot_radius;
  m.nominal_base_height = robot.nominal_base_height;
  return m;
}

StateVector SrbdModel::state_from(const msg::BaseState& s, double yaw_hint) const noexcept {
  const auto& r = s.world_T_base.rotation;
  const Eigen::Matrix3d R = Eigen::Quaterniond(r[0], r[1], r[2], r[3]).normalized().toRotationMatrix();
  const Eigen::Vector3d wb(s.angular_velocity[0], s.angular_velocity[1], s.angular_velocity[2]);
  const Eigen::Vector3d vb(s.linear_velocity[0], s.linear_velocity[1], s.linear_velocity[2]);
  StateVector x;
  x.segment<3>(kIdxVcom) = vb + (R * wb).cross(R * com);
  x.segment<3>(kIdxMom) = R * (inertia * wb);
  const auto& t = s.world_T_base.translation;
  x.segment<3>(kIdxPos) = Eigen::Vector3d(t[0], t[1], t[2]);
  x.segment<3>(kIdxEuler) = euler_zyx(R, yaw_hint);
  for (int j = 0; j < model::kNumJoints; ++j) x(kIdxJoints + j) = s.q[uz(j)];
  return x;
}

void SrbdModel::base_twist(const StateVector& x, Eigen::Vector3d& v, Eigen::Vector3d& omega) const noexcept {
  const Eigen::Matrix3d R = rotation_zyx(x.segment<3>(kIdxEuler));
  omega = R * (inertia_inv * (R.transpose() * x.segment<3>(kIdxMom)));
  v = x.segment<3>(kIdxVcom) - omega.cross(R * com);
}

void SrbdModel::feet(const StateVector& x, const InputVector& u, std::array<Eigen::Vector3d, kLegs>& p,
                     std::array<Eigen::Vector3d, kLegs>* v) const noexcept {
  Cache c;
  fill_cache(*this, x, false, c);
  for (int i = 0; i < kLegs; ++i) {
    p[uz(i)] = foot_position(c, x, i, nullptr);
    if (v != nullptr) (*v)[uz(i)] = foot_velocity(*this, c, x, u, i, nullptr, nullptr);
  }
}

namespace {

void dynamics_cached(const SrbdModel& m, const Cache& c, const StateVector& x, const InputVector& u, StateVector& f,
                     StateMatrix* A, StateInputMatrix* B) {
  const double inv_m = 1.0 / m.mass;
  Eigen::Vector3d force_sum = Eigen::Vector3d::Zero(), torque = Eigen::Vector3d::Zero();
  if (A != nullptr) {
    A->setZero();
    B->setZero();
  }
  for (int i = 0; i < kLegs; ++i) {
    const Eigen::Vector3d F = u.segment<3>(kIdxForce + 3 * i);
    const Eigen::Vector3d s = c.leg[uz(i)].foot - m.com;
    const Eigen::Vector3d Rs = c.R * s;
    force_sum += F;
    torque += Rs.cross(F);
    if (A != nullptr) {
      B->block<3, 3>(kIdxVcom, kIdxForce + 3 * i).diagonal().setConstant(inv_m);
      B->block<3, 3>(kIdxMom, kIdxForce + 3 * i) = inv_m * skew(Rs);
      const Eigen::Matrix3d mSF = -inv_m * skew(F);
      A->block<3, 3>(kIdxMom, kIdxJoints + 3 * i) = mSF * c.R * c.leg[uz(i)].jacobian;
      for (int j = 0; j < 3; ++j) A->col(kIdxEuler + j).segment<3>(kIdxMom) += mSF * (c.dR[uz(j)] * s);
    }
  }
  f.segment<3>(kIdxVcom) = m.gravity + inv_m * force_sum;
  f.segment<3>(kIdxMom) = inv_m * torque;
  const Eigen::Matrix3d Sc = skew(m.com);
  f.segment<3>(kIdxPos) = x.segment<3>(kIdxVcom) + c.R * (Sc * c.w);
  // Euler rates from the base-frame angular velocity (E^-1 w).
  const double pitch = x(kIdxEuler + 1), roll = x(kIdxEuler + 2);
  const double cp = std::cos(pitch), sp = std::sin(pitch), cr = std::cos(roll), sr = std::sin(roll);
  const double tp = sp / cp;
  Eigen::Matrix3d Einv;
  Einv << 0, sr / cp, cr / cp, 0, cr, -sr, 1, tp * sr, tp * cr;
  f.segment<3>(kIdxEuler) = Einv * c.w;
  f.segment<12>(kIdxJoints) = u.segment<12>(kIdxJointVel);
  if (A != nullptr) {
    A->block<3, 3>(kIdxPos, kIdxVcom).setIdentity();
    const Eigen::Matrix3d RSc = c.R * Sc;
    A->block<3, 3>(kIdxPos, kIdxMom) = RSc * c.dw_dk;
    for (int j = 0; j < 3; ++j) A->col(kIdxEuler + j).segment<3>(kIdxPos) = c.dR[uz(j)] * (Sc * c.w);
    A->block<3, 3>(kIdxPos, kIdxEuler) += RSc * c.dw_dth;
    A->block<3, 3>(kIdxEuler, kIdxMom) = Einv * c.dw_dk;
    const Eigen::Vector3d& w = c.w;
    const double a = sr * w.y() + cr * w.z(), ad = cr * w.y() - sr * w.z();
    Eigen::Matrix3d dE;  // d(E^-1 w)/dtheta at fixed w
    dE << 0, a * sp / (cp * cp), ad / cp, 0, 0, -a, 0, a / (cp * cp), tp * ad;
    A->block<3, 3>(kIdxEuler, kIdxEuler) = dE + Einv * c.dw_dth;
    B->block<12, 12>(kIdxJoints, kIdxJointVel).setIdentity();
  }
}

}  // namespace

void SrbdModel::dynamics(const StateVector& x, const InputVector& u, StateVector& f, StateMatrix* A,
                         StateInputMatrix* B) const noexcept {
  Cache c;
  fill_cache(*this, x, A != nullptr, c);
  dynamics_cached(*this, c, x, u, f, A, B);
}

// ------------------------------------------------------------------ problem

void relaxed_barrier(double h, double mu, double delta, double& value, double& d1, double& d2) noexcept {
  if (h > delta) {
    value = -mu * std::log(h);
    d1 = -mu / h;
    d2 = mu / (h * h);
  } else {
    const double r = (h - 2.0 * delta) / delta;
    value = 0.5 * mu * (r * r - 1.0) - mu * std::log(delta);
    d1 = mu * r / delta;
    d2 = mu / (delta * delta);
  }
}

CentroidalOcp::CentroidalOcp(const SrbdModel& model, const OcpWeights& weights, double dt, int knots)
    : model_(model), w_(weights), dt_(dt), n_(knots), data_(uz(knots + 1)) {
  for (int i = 0; i < kNx; ++i) Qdiag_(i) = w_.Q[uz(i)];
  const double f_nom = model_.mass * std::fabs(model_.gravity.z()) / 4.0;
  friction_eps_ = w_.friction_eps * (f_nom / 100.0) * (f_nom / 100.0);
  friction_delta_ = w_.barrier_delta * f_nom / 100.0;
  R_.setZero();
  for (int i = 0; i < 12; ++i) R_(kIdxForce + i, kIdxForce + i) = w_.force / (f_nom * f_nom);
  for (int i = 0; i < kLegs; ++i) {
    LegKinematics lk;
    Eigen::Vector3d qn(model_.nominal_joints[uz(3 * i)], model_.nominal_joints[uz(3 * i + 1)],
                       model_.nominal_joints[uz(3 * i + 2)]);
    leg_kinematics(model_.legs[uz(i)], qn, lk);
    R_.block<3, 3>(kIdxJointVel + 3 * i, kIdxJointVel + 3 * i) =
        w_.foot_velocity * lk.jacobian.transpose() * lk.jacobian + 1e-3 * Eigen::Matrix3d::Identity();
  }
  for (auto& d : data_) {
    for (auto& n : d.normal) n = Eigen::Vector3d::UnitZ();
  }
}

int CentroidalOcp::equalities(int k) const noexcept {
  int n = 0;
  for (int i = 0; i < kLegs; ++i) n += data_[uz(k)].contact[uz(i)] ? 3 : 4;
  return n;
}

double CentroidalOcp::state_barriers(int k, const StateVector& x, StateVector* grad, StateMatrix* hess) const noexcept {
  const KnotData& kd = data_[uz(k)];
  double cost = 0.0, b = 0, d1 = 0, d2 = 0;
  for (int j = 0; j < model::kNumJoints; ++j) {
    const double q = x(kIdxJoints + j);
    const double lo = q - model_.q_min[uz(j)] - w_.joint_limit_margin;
    const double hi = model_.q_max[uz(j)] - w_.joint_limit_margin - q;
    relaxed_barrier(lo, w_.limit_mu, w_.limit_delta, b, d1, d2);
    cost += b;
    if (grad != nullptr) {
      (*grad)(kIdxJoints + j) += dt_ * d1;
      (*hess)(kIdxJoints + j, kIdxJoints + j) += dt_ * d2;
    }
    relaxed_barrier(hi, w_.limit_mu, w_.limit_delta, b, d1, d2);
    cost += b;
    if (grad != nullptr) {
      (*grad)(kIdxJoints + j) -= dt_ * d1;
      (*hess)(kIdxJoints + j, kIdxJoints + j) += dt_ * d2;
    }
  }
  bool any = false;
  for (int i = 0; i < kLegs; ++i) {
    any = any || (kd.contact[uz(i)] && (kd.halfspaces[uz(i)] > 0 || (w_.foothold > 0.0 && kd.has_foothold[uz(i)])));
  }
  if (any) {
    Cache c;
    fill_cache(model_, x, grad != nullptr, c);
    Eigen::Matrix<double, 3, kNx> Px;
    for (int i = 0; i < kLegs; ++i) {
      const bool foothold = w_.foothold > 0.0 && kd.has_foothold[uz(i)];
      if (!kd.contact[uz(i)] || (kd.halfspaces[uz(i)] == 0 && !foothold)) continue;
      const Eigen::Vector3d p = foot_position(c, x, i, grad != nullptr ? &Px : nullptr);
      if (foothold) {  // 0.5 w |p_xy - t_xy|^2 with its Gauss-Newton Hessian, as the barriers
        const Eigen::Vector2d e = (p - kd.foothold[uz(i)]).head<2>();
        cost += 0.5 * w_.foothold * e.squaredNorm();
        if (grad != nullptr) {
          const auto Pxy = Px.topRows<2>();
          grad->noalias() += dt_ * w_.foothold * Pxy.transpose() * e;
          hess->noalias() += dt_ * w_.foothold * Pxy.transpose() * Pxy;
        }
      }
      for (std::size_t h = 0; h < kd.halfspaces[uz(i)]; ++h) {
        const Eigen::Vector4d& a = kd.halfspace[uz(i)][h];
        relaxed_barrier(a.head<3>().dot(p) + a(3), w_.region_mu, w_.region_delta, b, d1, d2);
        cost += b;
        if (grad != nullptr) {
          const Eigen::Matrix<double, 1, kNx> gh = a.head<3>().transpose() * Px;
          grad->noalias() += dt_ * d1 * gh.transpose();
          hess->noalias() += dt_ * d2 * gh.transpose() * gh;
        }
      }
    }
  }
  return dt_ * cost;
}

double CentroidalOcp::stage(int k, const StateVector& x, const InputVector& u, StateVector& next, EqVector& g,
                            KnotLinearisation* lin) const noexcept {
  const KnotData& kd = data_[uz(k)];
  const bool deriv = lin != nullptr;
  Cache c;
  fill_cache(model_, x, deriv, c);

  // Dynamics, explicit Euler.
  StateVector f;
  if (deriv) {
    dynamics_cached(model_, c, x, u, f, &lin->A, &lin->B);
    lin->A *= dt_;
    lin->A.diagonal().array() += 1.0;
    lin->B *= dt_;
  } else {
    dynamics_cached(model_, c, x, u, f, nullptr, nullptr);
  }
  next = x + dt_ * f;

  // Equality constraints, leg by leg.
  const int ne = equalities(k);
  g.resize(ne);
  if (deriv) {
    lin->C.setZero(ne, kNx);
    lin->D.setZero(ne, kNu);
  }
  Eigen::Matrix<double, 3, kNx> Vx, Px;
  Eigen::Matrix<double, 3, kNu> Vu;
  int row = 0;
  for (int i = 0; i < kLegs; ++i) {
    const Eigen::Vector3d v = foot_velocity(model_, c, x, u, i, deriv ? &Vx : nullptr, deriv ? &Vu : nullptr);
    if (kd.contact[uz(i)]) {
      g.segment<3>(row) = v;
      if (deriv) {
        lin->C.block<3, kNx>(row, 0) = Vx;
        lin->D.block<3, kNu>(row, 0) = Vu;
      }
      row += 3;
    } else {
      g.segment<3>(row) = u.segment<3>(kIdxForce + 3 * i);
      if (deriv) lin->D.block<3, 3>(row, kIdxForce + 3 * i).setIdentity();
      const Eigen::Vector3d p = foot_position(c, x, i, deriv ? &Px : nullptr);
      const double kz = w_.swing_height_gain;
      g(row + 3) = v.z() - kd.swing_vz[uz(i)] - kz * (kd.swing_z[uz(i)] - p.z());
      if (deriv) {
        lin->C.row(row + 3) = Vx.row(2) + kz * Px.row(2);
        lin->D.row(row + 3) = Vu.row(2);
      }
      row += 4;
    }
  }

  // Cost: tracking, input weight, barriers (all times dt).
  const StateVector dx = x - kd.x_ref;
  const InputVector du = u - kd.u_ref;
  const InputVector Rdu = R_ * du;
  double cost = 0.5 * dx.dot(Qdiag_.cwiseProduct(dx)) + 0.5 * du.dot(Rdu);
  if (deriv) {
    lin->qx = dt_ * Qdiag_.cwiseProduct(dx);
    lin->Qxx.setZero();
    lin->Qxx.diagonal() = dt_ * Qdiag_;
    lin->ru = dt_ * Rdu;
    lin->Ruu = dt_ * R_;
    lin->Pux.setZero();
  }
  double b = 0, d1 = 0, d2 = 0;
  for (int i = 0; i < kLegs; ++i) {
    if (!kd.contact[uz(i)]) continue;
    const Eigen::Vector3d F = u.segment<3>(kIdxForce + 3 * i);
    const Eigen::Vector3d& n = kd.normal[uz(i)];
    const double fn = n.dot(F);
    const Eigen::Vector3d t = F - fn * n;
    const double rho = std::sqrt(t.squaredNorm() + friction_eps_);
    relaxed_barrier(w_.friction * fn - rho, w_.barrier_mu, friction_delta_, b, d1, d2);
    cost += b;
    if (deriv) {
      const Eigen::Vector3d gh = w_.friction * n - t / rho;
      const Eigen::Matrix3d Hh = -(Eigen::Matrix3d::Identity() - n * n.transpose() - t * t.transpose() / (rho * rho)) / rho;
      lin->ru.segment<3>(kIdxForce + 3 * i) += dt_ * d1 * gh;
      lin->Ruu.block<3, 3>(kIdxForce + 3 * i, kIdxForce + 3 * i) += dt_ * (d2 * gh * gh.transpose() + d1 * Hh);
    }
  }
  for (int j = 0; j < model::kNumJoints; ++j) {
    const double qd = u(kIdxJointVel + j), lim = model_.dq_max[uz(j)];
    relaxed_barrier(lim - qd, w_.limit_mu, w_.limit_delta * 10.0, b, d1, d2);
    cost += b;
    if (deriv) {
      lin->ru(kIdxJointVel + j) -= dt_ * d1;
      lin->Ruu(kIdxJointVel + j, kIdxJointVel + j) += dt_ * d2;
    }
    relaxed_barrier(lim + qd, w_.limit_mu, w_.limit_delta * 10.0, b, d1, d2);
    cost += b;
    if (deriv) {
      lin->ru(kIdxJointVel + j) += dt_ * d1;
      lin->Ruu(kIdxJointVel + j, kIdxJointVel + j) += dt_ * d2;
    }
  }
  cost *= dt_;
  cost += state_barriers(k, x, deriv ? &lin->qx : nullptr, deriv ? &lin->Qxx : nullptr);
  if (deriv) {
    lin->cost = cost;
    lin->next = next;
    lin->g = g;
  }
  return cost;
}

double CentroidalOcp::terminal(const StateVector& x, StateVector* grad, StateMatrix* hess) const noexcept {
  const KnotData& kd = data_[uz(n_)];
  const StateVector dx = x - kd.x_ref;
  const double s = w_.terminal * dt_;
  double cost = 0.5 * s * dx.dot(Qdiag_.cwiseProduct(dx));
  if (grad != nullptr) {
    *grad = s * Qdiag_.cwiseProduct(dx);
    hess->setZero();
    hess->diagonal() = s * Qdiag_;
  }
  cost += state_barriers(n_, x, grad, hess);
  return cost;
}

CentroidalOcp::Evaluation CentroidalOcp::evaluate(const StateVector& x0, const std::vector<StateVector>& x,
                                                  const std::vector<InputVector>& u) const noexcept {
  Evaluation e;
  e.dynamics_violation = (x[0] - x0).lpNorm<1>();
  StateVector next;
  EqVector g;
  for (int k = 0; k < n_; ++k) {
    e.cost += stage(k, x[uz(k)], u[uz(k)], next, g, nullptr);
    e.dynamics_violation += (next - x[uz(k + 1)]).lpNorm<1>();
    e.equality_violation += g.lpNorm<1>();
  }
  e.cost += terminal(x[uz(n_)], nullptr, nullptr);
  return e;
}

}  // namespace quadpips::control::mpc
