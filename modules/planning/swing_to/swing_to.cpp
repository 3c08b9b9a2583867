#include "planning/swing_to/swing_to.hpp"

#include "common/config/config.hpp"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wsign-conversion"
#pragma GCC diagnostic ignored "-Wnon-virtual-dtor"
#pragma GCC diagnostic ignored "-Wold-style-cast"
#include <coin/IpIpoptApplication.hpp>
#include <coin/IpIpoptData.hpp>
#include <coin/IpTNLP.hpp>
#pragma GCC diagnostic pop

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "control/mpc/blind_footholds.hpp"
#include "common/math/se3.hpp"
#include "common/math/interpolation.hpp"

namespace quadpips::planning::swing_to {

using control::mpc::kIdxEuler;
using control::mpc::kIdxForce;
using control::mpc::kIdxJoints;
using control::mpc::kIdxJointVel;
using control::mpc::kIdxMom;
using control::mpc::kIdxPos;
using control::mpc::kIdxVcom;
using control::mpc::LegKinematics;
using control::mpc::SrbdModel;
using control::mpc::StateInputMatrix;

namespace {

constexpr std::size_t uz(int i) { return static_cast<std::size_t>(i); }
constexpr int kBlock = kNx + kNu;  // [x_k u_k]
using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;
using BlockMatrix = Eigen::Matrix<double, kBlock, kBlock>;

using math::skew;

// R = Rz(yaw) Ry(pitch) Rx(roll), its first (the MPC's function) and second derivatives.
struct Rotation {
  Mat3 R;
  std::array<Mat3, 3> d;
  std::array<std::array<Mat3, 3>, 3> dd;
};

void rotation_with_second(const Vec3& th, Rotation& r) {
  control::mpc::rotation_zyx_derivatives(th, r.R, r.d);
  const Mat3 Rz = Eigen::AngleAxisd(th(0), Vec3::UnitZ()).toRotationMatrix();
  const Mat3 Ry = Eigen::AngleAxisd(th(1), Vec3::UnitY()).toRotationMatrix();
  const Mat3 Rx = Eigen::AngleAxisd(th(2), Vec3::UnitX()).toRotationMatrix();
  const Mat3 Sz = skew(Vec3::UnitZ()), Sy = skew(Vec3::UnitY()), Sx = skew(Vec3::UnitX());
  r.dd[0][0] = Sz * Sz * r.R;
  r.dd[0][1] = Sz * r.d[1];
  r.dd[0][2] = Sz * r.R * Sx;
  r.dd[1][1] = Rz * Sy * Sy * Ry * Rx;
  r.dd[1][2] = r.d[1] * Sx;
  r.dd[2][2] = r.R * Sx * Sx;
  r.dd[1][0] = r.dd[0][1];
  r.dd[2][0] = r.dd[0][2];
  r.dd[2][1] = r.dd[1][2];
}

// E^-1 (Euler rates from the base-frame angular velocity, as in the MPC's dynamics) and its
// first and second derivatives in theta (yaw does not enter).
struct EulerMap {
  Mat3 E;
  std::array<Mat3, 3> d;
  std::array<std::array<Mat3, 3>, 3> dd;
};

void euler_map(const Vec3& th, EulerMap& e) {
  const double cp = std::cos(th(1)), sp = std::sin(th(1)), cr = std::cos(th(2)), sr = std::sin(th(2));
  const double tp = sp / cp, c2 = cp * cp, c3 = c2 * cp;
  e.E << 0, sr / cp, cr / cp, 0, cr, -sr, 1, tp * sr, tp * cr;
  for (auto& m : e.d) m.setZero();
  for (auto& row : e.dd)
    for (auto& m : row) m.setZero();
  e.d[1] << 0, sr * sp / c2, cr * sp / c2, 0, 0, 0, 0, sr / c2, cr / c2;
  e.d[2] << 0, cr / cp, -sr / cp, 0, -sr, -cr, 0, tp * cr, -tp * sr;
  const double g = (c2 + 2.0 * sp * sp) / c3;
  e.dd[1][1] << 0, sr * g, cr * g, 0, 0, 0, 0, 2.0 * sr * sp / c3, 2.0 * cr * sp / c3;
  e.dd[1][2] << 0, cr * sp / c2, -sr * sp / c2, 0, 0, 0, 0, cr / c2, -sr / c2;
  e.dd[2][1] = e.dd[1][2];
  e.dd[2][2] << 0, -sr / cp, -cr / cp, 0, -cr, sr, 0, -tp * sr, -tp * cr;
}

// Foot centre (world) p + R foot(q) of a leg and, when asked, its Jacobian in x (3 x 24).
Vec3 foot_world(const Rotation& r, const Vec3& p, const LegKinematics& lk, int leg, Eigen::Matrix<double, 3, kNx>* Px) {
  if (Px != nullptr) {
    Px->setZero();
    Px->block<3, 3>(0, kIdxPos).setIdentity();
    for (int j = 0; j < 3; ++j) Px->col(kIdxEuler + j) = r.d[uz(j)] * lk.foot;
    Px->block<3, 3>(0, kIdxJoints + 3 * leg) = r.R * lk.jacobian;
  }
  return p + r.R * lk.foot;
}

// Hessian (in [x u] block coordinates) of w' R(theta) v(q_leg) with dv/dq = J and the second
// derivatives of the foot point of the leg's revolute chain.
void add_rotated_point_hessian(BlockMatrix& H, const Vec3& w, const Vec3& v, const LegKinematics& lk, const Rotation& r,
                               int leg) {
  for (int j = 0; j < 3; ++j) {
    for (int l = 0; l < 3; ++l) H(kIdxEuler + j, kIdxEuler + l) += w.dot(r.dd[uz(j)][uz(l)] * v);
    const Eigen::RowVector3d wd = w.transpose() * r.d[uz(j)] * lk.jacobian;
    for (int a = 0; a < 3; ++a) {
      H(kIdxJoints + 3 * leg + a, kIdxEuler + j) += wd(a);
      H(kIdxEuler + j, kIdxJoints + 3 * leg + a) += wd(a);
    }
  }
  const Vec3 b = r.R.transpose() * w;
  for (int a = 0; a < 3; ++a) {
    for (int c = a; c < 3; ++c) {
      // d2 foot / dq_a dq_c = w_a x (w_c x (foot - o_c)) for a <= c (a nearer the base).
      const Vec3 d2 = lk.axis[uz(a)].cross(lk.axis[uz(c)].cross(lk.foot - lk.origin[uz(c)]));
      const double h = b.dot(d2);
      H(kIdxJoints + 3 * leg + a, kIdxJoints + 3 * leg + c) += h;
      if (c != a) H(kIdxJoints + 3 * leg + c, kIdxJoints + 3 * leg + a) += h;
    }
  }
}

void tangents(const Vec3& n, Vec3& t1, Vec3& t2) {
  const Vec3 ref = std::fabs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  t1 = (ref - ref.dot(n) * n).normalized();
  t2 = n.cross(t1);
}

// A stance force in face coordinates w = (a, b, c): the pyramid's faces mu_p n'f + t1'f,
// mu_p n'f - t1'f and mu_p n'f + t2'f, so f = M w and the pyramid is a, b, c >= 0 (bounds) and
// a + b - c >= 0 (the fourth face, mu_p n'f - t2'f: one inequality row). The same set and the same
// barrier as four face rows, but one slack instead of four per stance leg and knot in the KKT system.
constexpr int kLam = 3 * kLegs;            // face coordinates per knot
constexpr int kStage = kNx + kLam + 12;    // NLP variables of a knot: [x_k, w_k, q_j-dot_k]
constexpr int kOffLam = kNx, kOffRate = kNx + kLam;
using FaceMap = Eigen::Matrix3d;
using StageMatrix = Eigen::Matrix<double, kStage, kStage>;

// f = M w: n'f = (a + b) / (2 mu_p), t1'f = (a - b) / 2, t2'f = c - (a + b) / 2.
FaceMap face_map(const Vec3& n, double mu_p) {
  Vec3 t1, t2;
  tangents(n, t1, t2);
  FaceMap M;
  M.col(0) = n / (2.0 * mu_p) + 0.5 * t1 - 0.5 * t2;
  M.col(1) = n / (2.0 * mu_p) - 0.5 * t1 - 0.5 * t2;
  M.col(2) = t2;
  return M;
}

// The MPC's input u_k = [f, q_j-dot] of a knot's NLP variables zk = z + kStage k.
InputVector stage_input(const double* zk, const std::array<FaceMap, kLegs>& M) {
  InputVector u;
  for (int i = 0; i < kLegs; ++i) u.segment<3>(kIdxForce + 3 * i) = M[uz(i)] * Eigen::Map<const Vec3>(zk + kOffLam + 3 * i);
  u.segment<12>(kIdxJointVel) = Eigen::Map<const Eigen::Matrix<double, 12, 1>>(zk + kOffRate);
  return u;
}

using math::smoothstep;
using math::smoothstep_rate;

Vec3 normal_at(const TransitionProblem& p, int k, int leg) {
  return (p.swing[uz(leg)] && k >= p.touchdown_knot) ? p.normal_end[uz(leg)] : p.normal[uz(leg)];
}

Vec3 v3(const msg::Vec3f& a) { return Vec3(a[0], a[1], a[2]); }

const char* ipopt_status_name(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates: return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found: return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option: return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception: return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown: return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory: return "Insufficient_Memory";
    case Ipopt::Internal_Error: return "Internal_Error";
    default: return "Unknown_Ipopt_Status";
  }
}

}  // namespace

const char* to_string(SolveStatus s) {
  switch (s) {
    case SolveStatus::kNone: return "none";
    case SolveStatus::kSuccess: return "success";
    case SolveStatus::kBadInput: return "bad input";
    case SolveStatus::kInfeasibleStance: return "infeasible stance (IK)";
    case SolveStatus::kNotConverged: return "not converged";
    case SolveStatus::kViolated: return "constraints violated";
  }
  return "?";
}

Vec3 swing_spline(const Vec3& a, const Vec3& b, double apex, double s) {
  s = std::clamp(s, 0.0, 1.0);
  const double h = smoothstep(s);  // cubic Hermite, zero end velocities
  Vec3 p = a + h * (b - a);
  const double z_top = std::max(a.z(), b.z()) + apex;
  // z: two cubics, lift-off -> apex at s = 1/2 -> touchdown, at rest at the three points.
  p.z() = s < 0.5 ? a.z() + (z_top - a.z()) * smoothstep(2.0 * s) : z_top + (b.z() - z_top) * smoothstep(2.0 * s - 1.0);
  return p;
}

// ================================================================== the NLP

TransitionNlp::TransitionNlp(const SrbdModel& model, const SwingToConfig& cfg, const StateMatrix& Qf,
                             const TransitionProblem& p)
    : model_(model), cfg_(cfg), Qf_(Qf), p_(p) {
  n_ = kStage * kKnots + kNx;
  const double f_nom = model_.mass * std::fabs(model_.gravity.z()) / 4.0;
  for (int i = 0; i < 12; ++i) Rdiag_(kIdxForce + i) = cfg_.R_force / (f_nom * f_nom);
  for (int i = 0; i < 12; ++i) Rdiag_(kIdxJointVel + i) = cfg_.R_joint_rate;
  const double mu_p = cfg_.friction / std::sqrt(2.0);
  face_map_.resize(uz(kKnots));
  for (int k = 0; k < kKnots; ++k)
    for (int i = 0; i < kLegs; ++i) face_map_[uz(k)][uz(i)] = face_map(normal_at(p_, k, i), mu_p);

  // Dynamics Jacobian pattern: the union of the nonzeros of [I + dt A, dt B] at a few generic points.
  Eigen::Matrix<bool, kNx, kBlock> mask = Eigen::Matrix<bool, kNx, kBlock>::Constant(false);
  for (int trial = 0; trial < 3; ++trial) {
    StateVector x = StateVector::Zero();
    InputVector u = InputVector::Zero();
    for (int j = 0; j < kNx; ++j) x(j) = 0.1 + 0.05 * std::sin(1.3 * j + trial);
    for (int j = 0; j < kNu; ++j) u(j) = 1.0 + 0.5 * std::cos(0.7 * j + 2.1 * trial);
    for (int j = 0; j < 12; ++j) x(kIdxJoints + j) = model_.nominal_joints[uz(j)] + 0.1 * std::sin(j + trial);
    StateVector f;
    StateMatrix A;
    StateInputMatrix B;
    model_.dynamics(x, u, f, &A, &B);
    for (int r = 0; r < kNx; ++r) {
      mask(r, r) = true;
      for (int c = 0; c < kNx; ++c) mask(r, c) = mask(r, c) || A(r, c) != 0.0;
      for (int c = 0; c < kNu; ++c) mask(r, kNx + c) = mask(r, kNx + c) || B(r, c) != 0.0;
    }
  }
  // In the NLP's variables: a leg's force columns become its three face-coordinate columns.
  Eigen::Matrix<bool, kNx, kStage> smask = Eigen::Matrix<bool, kNx, kStage>::Constant(false);
  for (int r = 0; r < kNx; ++r) {
    for (int c = 0; c < kNx; ++c) smask(r, c) = mask(r, c);
    for (int i = 0; i < kLegs; ++i) {
      const bool any = mask(r, kNx + kIdxForce + 3 * i) || mask(r, kNx + kIdxForce + 3 * i + 1) || mask(r, kNx + kIdxForce + 3 * i + 2);
      for (int j = 0; j < 3; ++j) smask(r, kOffLam + 3 * i + j) = any;
    }
    for (int j = 0; j < 12; ++j) smask(r, kOffRate + j) = mask(r, kNx + kIdxJointVel + j);
  }
  for (int r = 0; r < kNx; ++r)
    for (int c = 0; c < kStage; ++c)
      if (smask(r, c)) fill_.push_back({r, c});

  // Rows: per knot, its dynamics, then the no-slip, touchdown and friction (fourth face) rows.
  int row = 0;
  for (int k = 0; k <= kKnots; ++k) {
    if (k < kKnots) {
      dyn_row_.push_back(row);
      row += kNx;
      for (int i = 0; i < kLegs; ++i) {
        if (p_.contact[uz(k)][uz(i)] && p_.contact[uz(k + 1)][uz(i)]) {
          rows_.push_back({Kind::kNoSlip, k, i, 0, row});
          row += 3;
        }
      }
    }
    for (int i = 0; i < kLegs; ++i) {
      if (!p_.swing[uz(i)] || k != p_.touchdown_knot || !p_.has_region[uz(i)]) continue;
      rows_.push_back({Kind::kPlane, k, i, 0, row++});
      for (int h = 0; h < p_.halfspaces[uz(i)]; ++h) rows_.push_back({Kind::kHalfspace, k, i, h, row++});
    }
    if (k < kKnots) {
      for (int i = 0; i < kLegs; ++i)
        if (p_.contact[uz(k)][uz(i)]) rows_.push_back({Kind::kFriction, k, i, 3, row++});
    }
  }
  m_ = row;

  // Jacobian structure, in the order jacobian_values fills it.
  for (int k = 0; k < kKnots; ++k) {
    const int r0 = dyn_row_[uz(k)];
    for (const auto& e : fill_) {
      jrow_.push_back(r0 + e[0]);
      jcol_.push_back(kStage * k + e[1]);
    }
    for (int r = 0; r < kNx; ++r) {
      jrow_.push_back(r0 + r);
      jcol_.push_back(kStage * (k + 1) + r);
    }
  }
  // A foot row on x_knot: p (its own axis c, or all three), theta (3), q_leg (3).
  auto foot_row = [&](int r, int knot, int leg, int axis) {
    const int base = kStage * knot;
    if (axis >= 0) {
      jrow_.push_back(r);
      jcol_.push_back(base + kIdxPos + axis);
    } else {
      for (int c = 0; c < 3; ++c) {
        jrow_.push_back(r);
        jcol_.push_back(base + kIdxPos + c);
      }
    }
    for (int c = 0; c < 3; ++c) {
      jrow_.push_back(r);
      jcol_.push_back(base + kIdxEuler + c);
    }
    for (int c = 0; c < 3; ++c) {
      jrow_.push_back(r);
      jcol_.push_back(base + kIdxJoints + 3 * leg + c);
    }
  };
  for (const Row& rw : rows_) {
    switch (rw.kind) {
      case Kind::kNoSlip:
        for (int a = 0; a < 3; ++a) {
          foot_row(rw.row + a, rw.knot, rw.leg, a);
          foot_row(rw.row + a, rw.knot + 1, rw.leg, a);
        }
        break;
      case Kind::kPlane:
      case Kind::kHalfspace: foot_row(rw.row, rw.knot, rw.leg, -1); break;
      case Kind::kFriction:
        for (int c = 0; c < 3; ++c) {
          jrow_.push_back(rw.row);
          jcol_.push_back(kStage * rw.knot + kOffLam + 3 * rw.leg + c);
        }
        break;
    }
  }

  // Hessian pattern of a stage block: the diagonal (cost), and where the dynamics and the foot
  // constraints are nonlinear: theta-theta, k-theta, theta-q, q_leg-q_leg, w_leg-theta, w_leg-q_leg;
  // and the force cost in face coordinates, w_leg-w_leg (M'M).
  Eigen::Matrix<bool, kStage, kStage> hm = Eigen::Matrix<bool, kStage, kStage>::Constant(false);
  for (int r = 0; r < kStage; ++r) hm(r, r) = true;
  auto set_block = [&](int r0, int c0, int nr, int nc) {
    for (int r = 0; r < nr; ++r)
      for (int c = 0; c < nc; ++c) {
        hm(r0 + r, c0 + c) = true;
        hm(c0 + c, r0 + r) = true;
      }
  };
  set_block(kIdxEuler, kIdxEuler, 3, 3);
  set_block(kIdxMom, kIdxEuler, 3, 3);
  set_block(kIdxJoints, kIdxEuler, 12, 3);
  for (int i = 0; i < kLegs; ++i) {
    set_block(kIdxJoints + 3 * i, kIdxJoints + 3 * i, 3, 3);
    set_block(kOffLam + 3 * i, kIdxEuler, 3, 3);
    set_block(kOffLam + 3 * i, kIdxJoints + 3 * i, 3, 3);
    set_block(kOffLam + 3 * i, kOffLam + 3 * i, 3, 3);
  }
  for (int r = 0; r < kStage; ++r)
    for (int c = 0; c <= r; ++c)
      if (hm(r, c)) hfill_.push_back({r, c});
  for (int r = 0; r < kNx; ++r)
    for (int c = 0; c <= r; ++c) hfill_last_.push_back({r, c});  // Qf is dense
  for (int k = 0; k < kKnots; ++k) {
    for (const auto& e : hfill_) {
      hrow_.push_back(kStage * k + e[0]);
      hcol_.push_back(kStage * k + e[1]);
    }
  }
  for (const auto& e : hfill_last_) {
    hrow_.push_back(kStage * kKnots + e[0]);
    hcol_.push_back(kStage * kKnots + e[1]);
  }
}

void TransitionNlp::bounds(double* x_l, double* x_u, double* g_l, double* g_u) const {
  constexpr double kInf = 1e19;
  for (int j = 0; j < n_; ++j) {
    x_l[j] = -kInf;
    x_u[j] = kInf;
  }
  for (int j = 0; j < kNx; ++j) x_l[j] = x_u[j] = p_.x_init(j);  // x_0 fixed
  for (int k = 1; k <= kKnots; ++k) {
    for (int j = 0; j < 12; ++j) {
      x_l[kStage * k + kIdxJoints + j] = model_.q_min[uz(j)] + cfg_.joint_limit_margin;
      x_u[kStage * k + kIdxJoints + j] = model_.q_max[uz(j)] - cfg_.joint_limit_margin;
    }
  }
  for (int k = 0; k < kKnots; ++k) {
    for (int j = 0; j < 12; ++j) {
      x_l[kStage * k + kOffRate + j] = -cfg_.joint_rate_fraction * model_.dq_max[uz(j)];
      x_u[kStage * k + kOffRate + j] = cfg_.joint_rate_fraction * model_.dq_max[uz(j)];
    }
    // Stance: three faces as bounds, w >= 0; swing: f = 0 (w fixed at 0).
    for (int i = 0; i < kLegs; ++i)
      for (int j = 0; j < 3; ++j) {
        x_l[kStage * k + kOffLam + 3 * i + j] = 0.0;
        x_u[kStage * k + kOffLam + 3 * i + j] = p_.contact[uz(k)][uz(i)] ? kInf : 0.0;
      }
  }
  for (int r = 0; r < m_; ++r) g_l[r] = g_u[r] = 0.0;
  for (const Row& rw : rows_) {
    if (rw.kind == Kind::kHalfspace || rw.kind == Kind::kFriction) {
      g_l[rw.row] = 0.0;
      g_u[rw.row] = kInf;
    }
  }
}

void TransitionNlp::initial_point(double* z) const {
  const double mu_p = cfg_.friction / std::sqrt(2.0);
  for (int k = 0; k <= kKnots; ++k) {
    for (int j = 0; j < kNx; ++j) z[kStage * k + j] = k == 0 ? p_.x_init(j) : p_.x_guess[uz(k)](j);
    if (k == kKnots) break;
    const InputVector& u = p_.u_guess[uz(k)];
    for (int j = 0; j < 12; ++j) z[kStage * k + kOffRate + j] = u(kIdxJointVel + j);
    // The guessed forces in face coordinates (kept >= 0).
    for (int i = 0; i < kLegs; ++i) {
      const Vec3 f = u.segment<3>(kIdxForce + 3 * i);
      const Vec3 n = normal_at(p_, k, i);
      Vec3 t1, t2;
      tangents(n, t1, t2);
      const double fn = mu_p * n.dot(f);
      const Vec3 w(fn + t1.dot(f), fn - t1.dot(f), fn + t2.dot(f));
      for (int j = 0; j < 3; ++j) z[kStage * k + kOffLam + 3 * i + j] = p_.contact[uz(k)][uz(i)] ? std::max(0.0, w(j)) : 0.0;
    }
  }
  // Keep the guess inside the bounds.
  for (int k = 1; k <= kKnots; ++k)
    for (int j = 0; j < 12; ++j) {
      double& q = z[kStage * k + kIdxJoints + j];
      q = std::clamp(q, model_.q_min[uz(j)] + cfg_.joint_limit_margin, model_.q_max[uz(j)] - cfg_.joint_limit_margin);
    }
  for (int k = 0; k < kKnots; ++k)
    for (int j = 0; j < 12; ++j) {
      double& v = z[kStage * k + kOffRate + j];
      v = std::clamp(v, -cfg_.joint_rate_fraction * model_.dq_max[uz(j)], cfg_.joint_rate_fraction * model_.dq_max[uz(j)]);
    }
}

void TransitionNlp::unpack(const double* z, std::array<StateVector, kKnots + 1>& x, std::array<InputVector, kKnots>& u) const {
  for (int k = 0; k <= kKnots; ++k) {
    x[uz(k)] = Eigen::Map<const StateVector>(z + kStage * k);
    if (k < kKnots) u[uz(k)] = stage_input(z + kStage * k, face_map_[uz(k)]);
  }
}

double TransitionNlp::objective(const double* z) const {
  double f = 0.0;
  for (int k = 0; k < kKnots; ++k) {
    const Eigen::Map<const StateVector> x(z + kStage * k);
    const InputVector u = stage_input(z + kStage * k, face_map_[uz(k)]);
    const StateVector e = x - p_.x_des[uz(k)];
    f += 0.5 * p_.dt * (e.cwiseProduct(e).dot(Eigen::Map<const StateVector>(cfg_.Q.data())) + u.cwiseProduct(u).dot(Rdiag_));
  }
  const StateVector e = Eigen::Map<const StateVector>(z + kStage * kKnots) - p_.x_des[uz(kKnots)];
  return f + 0.5 * e.dot(Qf_ * e);
}

void TransitionNlp::gradient(const double* z, double* grad) const {
  const Eigen::Map<const StateVector> Q(cfg_.Q.data());
  for (int k = 0; k < kKnots; ++k) {
    const Eigen::Map<const StateVector> x(z + kStage * k);
    const InputVector u = stage_input(z + kStage * k, face_map_[uz(k)]);
    Eigen::Map<StateVector>(grad + kStage * k) = p_.dt * Q.cwiseProduct(x - p_.x_des[uz(k)]);
    const InputVector gu = p_.dt * Rdiag_.cwiseProduct(u);
    for (int i = 0; i < kLegs; ++i)
      Eigen::Map<Vec3>(grad + kStage * k + kOffLam + 3 * i) = face_map_[uz(k)][uz(i)].transpose() * gu.segment<3>(kIdxForce + 3 * i);
    Eigen::Map<Eigen::Matrix<double, 12, 1>>(grad + kStage * k + kOffRate) = gu.segment<12>(kIdxJointVel);
  }
  Eigen::Map<StateVector>(grad + kStage * kKnots) = Qf_ * (Eigen::Map<const StateVector>(z + kStage * kKnots) - p_.x_des[uz(kKnots)]);
}

void TransitionNlp::constraints(const double* z, double* g) const {
  StateVector f;
  for (int k = 0; k < kKnots; ++k) {
    const Eigen::Map<const StateVector> x(z + kStage * k);
    const InputVector u = stage_input(z + kStage * k, face_map_[uz(k)]);
    const Eigen::Map<const StateVector> xn(z + kStage * (k + 1));
    model_.dynamics(x, u, f, nullptr, nullptr);
    Eigen::Map<StateVector>(g + dyn_row_[uz(k)]) = x + p_.dt * f - xn;
  }
  // Foot positions of every knot (cheap enough to compute for all).
  std::array<std::array<Vec3, kLegs>, kKnots + 1> feet;
  for (int k = 0; k <= kKnots; ++k) model_.feet(Eigen::Map<const StateVector>(z + kStage * k), InputVector::Zero(), feet[uz(k)], nullptr);
  for (const Row& rw : rows_) {
    const Vec3& pf = feet[uz(rw.knot)][uz(rw.leg)];
    switch (rw.kind) {
      case Kind::kNoSlip: Eigen::Map<Vec3>(g + rw.row) = feet[uz(rw.knot + 1)][uz(rw.leg)] - pf; break;
      case Kind::kPlane: {
        const Eigen::Vector4d& pl = p_.plane[uz(rw.leg)];
        g[rw.row] = pl.head<3>().dot(pf) + pl(3);
        break;
      }
      case Kind::kHalfspace: {
        const Eigen::Vector4d& h = p_.halfspace[uz(rw.leg)][uz(rw.index)];
        g[rw.row] = h.head<3>().dot(pf) + h(3);
        break;
      }
      case Kind::kFriction: {
        const double* w = z + kStage * rw.knot + kOffLam + 3 * rw.leg;
        g[rw.row] = w[0] + w[1] - w[2];
        break;
      }
    }
  }
}

void TransitionNlp::jacobian_structure(int* rows, int* cols) const {
  std::copy(jrow_.begin(), jrow_.end(), rows);
  std::copy(jcol_.begin(), jcol_.end(), cols);
}

void TransitionNlp::jacobian_values(const double* z, double* values) const {
  std::size_t e = 0;
  StateVector f;
  StateMatrix A;
  StateInputMatrix B;
  for (int k = 0; k < kKnots; ++k) {
    const Eigen::Map<const StateVector> x(z + kStage * k);
    const InputVector u = stage_input(z + kStage * k, face_map_[uz(k)]);
    model_.dynamics(x, u, f, &A, &B);
    for (const auto& c : fill_) {
      double v = 0.0;
      if (c[1] < kNx) {
        v = p_.dt * A(c[0], c[1]) + (c[0] == c[1] ? 1.0 : 0.0);
      } else if (c[1] < kOffRate) {  // d f_i / d w_i = M_i
        const int i = (c[1] - kOffLam) / 3, j = (c[1] - kOffLam) % 3;
        v = p_.dt * B.block<1, 3>(c[0], kIdxForce + 3 * i).dot(face_map_[uz(k)][uz(i)].col(j));
      } else {
        v = p_.dt * B(c[0], kIdxJointVel + c[1] - kOffRate);
      }
      values[e++] = v;
    }
    for (int r = 0; r < kNx; ++r) values[e++] = -1.0;
  }
  // Foot Jacobians of every knot.
  std::array<std::array<Eigen::Matrix<double, 3, kNx>, kLegs>, kKnots + 1> P;
  for (int k = 0; k <= kKnots; ++k) {
    const Eigen::Map<const StateVector> x(z + kStage * k);
    Rotation r;
    control::mpc::rotation_zyx_derivatives(x.segment<3>(kIdxEuler), r.R, r.d);
    for (int i = 0; i < kLegs; ++i) {
      LegKinematics lk;
      control::mpc::leg_kinematics(model_.legs[uz(i)], x.segment<3>(kIdxJoints + 3 * i), lk);
      foot_world(r, x.segment<3>(kIdxPos), lk, i, &P[uz(k)][uz(i)]);
    }
  }
  auto put = [&](const Eigen::RowVectorXd& d, int leg, int axis) {
    if (axis >= 0) {
      values[e++] = d(kIdxPos + axis);
    } else {
      for (int c = 0; c < 3; ++c) values[e++] = d(kIdxPos + c);
    }
    for (int c = 0; c < 3; ++c) values[e++] = d(kIdxEuler + c);
    for (int c = 0; c < 3; ++c) values[e++] = d(kIdxJoints + 3 * leg + c);
  };
  for (const Row& rw : rows_) {
    switch (rw.kind) {
      case Kind::kNoSlip:
        for (int a = 0; a < 3; ++a) {
          put(-P[uz(rw.knot)][uz(rw.leg)].row(a), rw.leg, a);
          put(P[uz(rw.knot + 1)][uz(rw.leg)].row(a), rw.leg, a);
        }
        break;
      case Kind::kPlane: put(p_.plane[uz(rw.leg)].head<3>().transpose() * P[uz(rw.knot)][uz(rw.leg)], rw.leg, -1); break;
      case Kind::kHalfspace:
        put(p_.halfspace[uz(rw.leg)][uz(rw.index)].head<3>().transpose() * P[uz(rw.knot)][uz(rw.leg)], rw.leg, -1);
        break;
      case Kind::kFriction:
        values[e++] = 1.0;
        values[e++] = 1.0;
        values[e++] = -1.0;
        break;
    }
  }
}

void TransitionNlp::hessian_structure(int* rows, int* cols) const {
  std::copy(hrow_.begin(), hrow_.end(), rows);
  std::copy(hcol_.begin(), hcol_.end(), cols);
}

void TransitionNlp::hessian_values(const double* z, double obj_factor, const double* lambda, double* values) const {
  // Multipliers of the foot-position rows, gathered per knot and leg as a world vector w:
  // the rows' Lagrangian term is w' p_i(x_k) (+ terms linear in x).
  std::array<std::array<Vec3, kLegs>, kKnots + 1> w{};
  for (auto& a : w)
    for (auto& v : a) v.setZero();
  for (const Row& rw : rows_) {
    switch (rw.kind) {
      case Kind::kNoSlip: {
        const Vec3 s(lambda[rw.row], lambda[rw.row + 1], lambda[rw.row + 2]);
        w[uz(rw.knot + 1)][uz(rw.leg)] += s;
        w[uz(rw.knot)][uz(rw.leg)] -= s;
        break;
      }
      case Kind::kPlane: w[uz(rw.knot)][uz(rw.leg)] += lambda[rw.row] * p_.plane[uz(rw.leg)].head<3>(); break;
      case Kind::kHalfspace:
        w[uz(rw.knot)][uz(rw.leg)] += lambda[rw.row] * p_.halfspace[uz(rw.leg)][uz(rw.index)].head<3>();
        break;
      case Kind::kFriction: break;  // linear
    }
  }
  const Mat3 Sc = skew(model_.com);
  const Mat3 M = Sc * model_.inertia_inv;
  const double inv_m = 1.0 / model_.mass;
  std::size_t e = 0;
  BlockMatrix H;
  StageMatrix S;
  for (int k = 0; k <= kKnots; ++k) {
    H.setZero();
    const Eigen::Map<const StateVector> x(z + kStage * k);
    Rotation r;
    rotation_with_second(x.segment<3>(kIdxEuler), r);
    std::array<LegKinematics, kLegs> lk;
    for (int i = 0; i < kLegs; ++i) control::mpc::leg_kinematics(model_.legs[uz(i)], x.segment<3>(kIdxJoints + 3 * i), lk[uz(i)]);
    if (k < kKnots) {
      const InputVector u = stage_input(z + kStage * k, face_map_[uz(k)]);
      const double* lam = lambda + dyn_row_[uz(k)];
      const Vec3 mu = p_.dt * inv_m * Vec3(lam[kIdxMom], lam[kIdxMom + 1], lam[kIdxMom + 2]);
      const Vec3 nu = p_.dt * Vec3(lam[kIdxPos], lam[kIdxPos + 1], lam[kIdxPos + 2]);
      const Vec3 rho = p_.dt * Vec3(lam[kIdxEuler], lam[kIdxEuler + 1], lam[kIdxEuler + 2]);
      // Angular momentum rate sum (R s_i) x f_i / m, s_i = foot_i - c: mu'(R s x f) = (f x mu)' R s.
      for (int i = 0; i < kLegs; ++i) {
        const Vec3 F = u.segment<3>(kIdxForce + 3 * i);
        const Vec3 s = lk[uz(i)].foot - model_.com;
        add_rotated_point_hessian(H, F.cross(mu), s, lk[uz(i)], r, i);
        // d/df of the term is mu x (R s): its derivatives in theta and q_leg.
        const int fi = kNx + kIdxForce + 3 * i;
        for (int j = 0; j < 3; ++j) {
          const Vec3 d = mu.cross(r.d[uz(j)] * s);
          for (int c = 0; c < 3; ++c) {
            H(fi + c, kIdxEuler + j) += d(c);
            H(kIdxEuler + j, fi + c) += d(c);
          }
        }
        const Mat3 Dq = skew(mu) * r.R * lk[uz(i)].jacobian;
        for (int a = 0; a < 3; ++a)
          for (int c = 0; c < 3; ++c) {
            H(fi + c, kIdxJoints + 3 * i + a) += Dq(c, a);
            H(kIdxJoints + 3 * i + a, fi + c) += Dq(c, a);
          }
      }
      // Base rate R Sc I^-1 R' k and Euler rates E^-1 I^-1 R' k: nu' G3(theta) k + rho' G4(theta) k.
      EulerMap em;
      euler_map(x.segment<3>(kIdxEuler), em);
      const Vec3 kap = x.segment<3>(kIdxMom);
      const Mat3 Bm = model_.inertia_inv * r.R.transpose();
      std::array<Mat3, 3> dG;
      for (int j = 0; j < 3; ++j) {
        const Mat3 dB = model_.inertia_inv * r.d[uz(j)].transpose();
        dG[uz(j)] = r.d[uz(j)] * M * r.R.transpose() + r.R * M * r.d[uz(j)].transpose();
        const Mat3 dG4 = em.d[uz(j)] * Bm + em.E * dB;
        const Eigen::RowVector3d g = nu.transpose() * dG[uz(j)] + rho.transpose() * dG4;
        for (int c = 0; c < 3; ++c) {
          H(kIdxMom + c, kIdxEuler + j) += g(c);
          H(kIdxEuler + j, kIdxMom + c) += g(c);
        }
        for (int l = 0; l < 3; ++l) {
          const Mat3 dBl = model_.inertia_inv * r.d[uz(l)].transpose();
          const Mat3 ddB = model_.inertia_inv * r.dd[uz(j)][uz(l)].transpose();
          const Mat3 ddG3 = r.dd[uz(j)][uz(l)] * M * r.R.transpose() + r.d[uz(j)] * M * r.d[uz(l)].transpose() +
                            r.d[uz(l)] * M * r.d[uz(j)].transpose() + r.R * M * r.dd[uz(j)][uz(l)].transpose();
          const Mat3 ddG4 = em.dd[uz(j)][uz(l)] * Bm + em.d[uz(j)] * dBl + em.d[uz(l)] * dB + em.E * ddB;
          H(kIdxEuler + j, kIdxEuler + l) += nu.dot(ddG3 * kap) + rho.dot(ddG4 * kap);
        }
      }
    }
    // Foot-position constraints on x_k.
    for (int i = 0; i < kLegs; ++i) {
      if (w[uz(k)][uz(i)].squaredNorm() == 0.0) continue;
      add_rotated_point_hessian(H, w[uz(k)][uz(i)], lk[uz(i)].foot, lk[uz(i)], r, i);
    }
    if (k < kKnots) {
      for (int j = 0; j < kNx; ++j) H(j, j) += obj_factor * p_.dt * cfg_.Q[uz(j)];
      for (int j = 0; j < kNu; ++j) H(kNx + j, kNx + j) += obj_factor * p_.dt * Rdiag_(j);
      // [x u] -> [x w q_j-dot]: f_i = M_i w_i is linear, so the Hessian is T' H T.
      // (H has no f_i-f_j or f-q_j-dot terms besides the diagonal cost.)
      S.setZero();
      S.topLeftCorner<kNx, kNx>() = H.topLeftCorner<kNx, kNx>();
      for (int i = 0; i < kLegs; ++i) {
        const FaceMap& G = face_map_[uz(k)][uz(i)];
        const int fi = kNx + kIdxForce + 3 * i, li = kOffLam + 3 * i;
        S.block<3, kNx>(li, 0) = G.transpose() * H.block<3, kNx>(fi, 0);
        S.block<kNx, 3>(0, li) = S.block<3, kNx>(li, 0).transpose();
        S.block<3, 3>(li, li) = G.transpose() * H.block<3, 3>(fi, fi) * G;
      }
      S.block<12, 12>(kOffRate, kOffRate) = H.block<12, 12>(kNx + kIdxJointVel, kNx + kIdxJointVel);
      for (const auto& c : hfill_) values[e++] = S(c[0], c[1]);
    } else {
      H.topLeftCorner<kNx, kNx>() += obj_factor * Qf_;
      for (const auto& c : hfill_last_) values[e++] = H(c[0], c[1]);
    }
  }
}

// ================================================================== independent re-check

ConstraintViolation worst_violation(const SrbdModel& model, const SwingToConfig& cfg, const TransitionProblem& p,
                                    const std::array<StateVector, kKnots + 1>& x, const std::array<InputVector, kKnots>& u) {
  ConstraintViolation w;
  auto note = [&w](double v, const char* what, int knot, int leg, int joint) {
    if (std::isnan(v)) v = std::numeric_limits<double>::infinity();  // a NaN never passes the re-check
    if (v > w.value) w = ConstraintViolation{v, what, knot, leg, joint};
  };
  note((x[0] - p.x_init).cwiseAbs().maxCoeff(), "initial state", 0, -1, -1);
  StateVector f;
  std::array<std::array<Vec3, kLegs>, kKnots + 1> feet;
  for (int k = 0; k <= kKnots; ++k) model.feet(x[uz(k)], InputVector::Zero(), feet[uz(k)], nullptr);
  const double mu_p = cfg.friction / std::sqrt(2.0);
  for (int k = 0; k <= kKnots; ++k) {
    if (k < kKnots) {
      model.dynamics(x[uz(k)], u[uz(k)], f, nullptr, nullptr);
      note((x[uz(k + 1)] - x[uz(k)] - p.dt * f).cwiseAbs().maxCoeff(), "dynamics", k, -1, -1);
    }
    for (int j = 0; j < 12; ++j) {
      const double q = x[uz(k)](kIdxJoints + j);
      if (k > 0) {
        note(model.q_min[uz(j)] + cfg.joint_limit_margin - q, "lower joint limit", k, j / 3, j);
        note(q - model.q_max[uz(j)] + cfg.joint_limit_margin, "upper joint limit", k, j / 3, j);
      }
      if (k < kKnots) {
        note(std::fabs(u[uz(k)](kIdxJointVel + j)) - cfg.joint_rate_fraction * model.dq_max[uz(j)], "joint rate", k,
             j / 3, j);
      }
    }
    for (int i = 0; i < kLegs; ++i) {
      const bool c = p.contact[uz(k)][uz(i)];
      if (k < kKnots) {
        const Vec3 F = u[uz(k)].segment<3>(kIdxForce + 3 * i);
        if (!c) {
          note(F.cwiseAbs().maxCoeff(), "force on a swing foot", k, i, -1);
        } else {
          // The pyramid, written out from the normal and its own tangent pair.
          const Vec3 n = (p.swing[uz(i)] && k >= p.touchdown_knot) ? p.normal_end[uz(i)] : p.normal[uz(i)];
          const Vec3 ref = std::fabs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
          const Vec3 t1 = (ref - ref.dot(n) * n).normalized();
          const Vec3 t2 = n.cross(t1);
          const double fn = n.dot(F);
          note(std::fabs(t1.dot(F)) - mu_p * fn, "friction pyramid", k, i, -1);
          note(std::fabs(t2.dot(F)) - mu_p * fn, "friction pyramid", k, i, -1);
        }
      }
      if (c) {
        // A foot in contact stays where it was at the previous knot in contact (no slip), and a
        // landed swing foot lies on its region's plane, inside its half-spaces.
        if (k > 0 && p.contact[uz(k - 1)][uz(i)]) {
          note((feet[uz(k)][uz(i)] - feet[uz(k - 1)][uz(i)]).cwiseAbs().maxCoeff(), "no slip", k, i, -1);
        }
        if (p.swing[uz(i)] && k >= p.touchdown_knot && p.has_region[uz(i)]) {
          const Eigen::Vector4d& pl = p.plane[uz(i)];
          note(std::fabs(pl.head<3>().dot(feet[uz(k)][uz(i)]) + pl(3)), "touchdown plane", k, i, -1);
          for (int h = 0; h < p.halfspaces[uz(i)]; ++h) {
            const Eigen::Vector4d& a = p.halfspace[uz(i)][uz(h)];
            note(-(a.head<3>().dot(feet[uz(k)][uz(i)]) + a(3)), "region boundary", k, i, -1);
          }
        }
      }
    }
  }
  return w;
}

double max_violation(const SrbdModel& model, const SwingToConfig& cfg, const TransitionProblem& p,
                     const std::array<StateVector, kKnots + 1>& x, const std::array<InputVector, kKnots>& u) {
  return worst_violation(model, cfg, p, x, u).value;
}

std::string to_string(const ConstraintViolation& v) {
  if (!(v.value > 0.0)) return "no constraint violated";
  std::string s = v.what;
  if (v.joint >= 0) {
    s += " of joint " + std::to_string(v.joint);
  } else if (v.leg >= 0) {
    s += " of leg " + std::to_string(v.leg);
  }
  return s + " at knot " + std::to_string(v.knot) + " by " + std::to_string(v.value);
}

// ================================================================== Ipopt

namespace {

class IpoptAdapter final : public Ipopt::TNLP {
 public:
  explicit IpoptAdapter(const TransitionNlp& nlp) : nlp_(nlp), z_(static_cast<std::size_t>(nlp.n()), 0.0) {}
  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = nlp_.n();
    m = nlp_.m();
    nnz_jac_g = nlp_.nnz_jacobian();
    nnz_h_lag = nlp_.nnz_hessian();
    index_style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index, Ipopt::Number* g_l,
                       Ipopt::Number* g_u) override {
    nlp_.bounds(x_l, x_u, g_l, g_u);
    return true;
  }
  bool get_starting_point(Ipopt::Index, bool init_x, Ipopt::Number* x, bool init_z, Ipopt::Number*, Ipopt::Number*,
                          Ipopt::Index, bool init_lambda, Ipopt::Number*) override {
    if (init_z || init_lambda) return false;
    if (init_x) nlp_.initial_point(x);
    return true;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& obj_value) override {
    obj_value = nlp_.objective(x);
    return std::isfinite(obj_value);
  }
  bool eval_grad_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number* grad_f) override {
    nlp_.gradient(x, grad_f);
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Number* g) override {
    nlp_.constraints(x, g);
    return true;
  }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Index, Ipopt::Index* iRow,
                  Ipopt::Index* jCol, Ipopt::Number* values) override {
    if (values == nullptr) {
      nlp_.jacobian_structure(iRow, jCol);
    } else {
      nlp_.jacobian_values(x, values);
    }
    return true;
  }
  bool eval_h(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number obj_factor, Ipopt::Index,
              const Ipopt::Number* lambda, bool, Ipopt::Index, Ipopt::Index* iRow, Ipopt::Index* jCol,
              Ipopt::Number* values) override {
    if (values == nullptr) {
      nlp_.hessian_structure(iRow, jCol);
    } else {
      nlp_.hessian_values(x, obj_factor, lambda, values);
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* x, const Ipopt::Number*,
                         const Ipopt::Number*, Ipopt::Index, const Ipopt::Number*, const Ipopt::Number*,
                         Ipopt::Number obj_value, const Ipopt::IpoptData* ip_data, Ipopt::IpoptCalculatedQuantities*) override {
    std::copy(x, x + n, z_.begin());
    cost_ = obj_value;
    iterations_ = ip_data != nullptr ? ip_data->iter_count() : 0;
  }
  const std::vector<double>& solution() const { return z_; }
  double cost() const { return cost_; }
  int iterations() const { return iterations_; }

 private:
  const TransitionNlp& nlp_;
  std::vector<double> z_;
  double cost_ = 0.0;
  int iterations_ = 0;
};

}  // namespace

struct SwingTrajectoryOptimizer::Solver {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> fast;           // small mu_init (SwingToConfig::mu_init), monotone mu
  Ipopt::SmartPtr<Ipopt::IpoptApplication> fast_adaptive;  // the same, adaptive mu (quality function)
  Ipopt::SmartPtr<Ipopt::IpoptApplication> conservative;   // Ipopt's default start, the retry
};

SwingTrajectoryOptimizer::SwingTrajectoryOptimizer(const SrbdModel& model, const SwingToConfig& cfg)
    : model_(model), cfg_(cfg), solver_(std::make_unique<Solver>()) {
  // Qf: the discrete-time LQR Riccati solution of the model linearised at the nominal stance.
  const double dt = cfg_.horizon / kKnots;
  StateVector x = StateVector::Zero();
  x(kIdxPos + 2) = model_.nominal_base_height;
  for (int j = 0; j < 12; ++j) x(kIdxJoints + j) = model_.nominal_joints[uz(j)];
  InputVector u = InputVector::Zero();
  for (int i = 0; i < kLegs; ++i) u(kIdxForce + 3 * i + 2) = model_.mass * std::fabs(model_.gravity.z()) / 4.0;
  StateVector f;
  StateMatrix A;
  StateInputMatrix B;
  model_.dynamics(x, u, f, &A, &B);
  const StateMatrix Ad = StateMatrix::Identity() + dt * A;
  const StateInputMatrix Bd = dt * B;
  StateMatrix Qd = StateMatrix::Zero();
  for (int j = 0; j < kNx; ++j) Qd(j, j) = dt * cfg_.Q[uz(j)];
  control::mpc::InputMatrix Rd = control::mpc::InputMatrix::Zero();
  const double f_nom = model_.mass * std::fabs(model_.gravity.z()) / 4.0;
  for (int j = 0; j < 12; ++j) Rd(kIdxForce + j, kIdxForce + j) = dt * cfg_.R_force / (f_nom * f_nom);
  for (int j = 0; j < 12; ++j) Rd(kIdxJointVel + j, kIdxJointVel + j) = dt * cfg_.R_joint_rate;
  StateMatrix P = Qd;
  for (int it = 0; it < 20000; ++it) {
    const control::mpc::InputMatrix S = Rd + Bd.transpose() * P * Bd;
    const control::mpc::InputStateMatrix K = S.ldlt().solve(Bd.transpose() * P * Ad);
    StateMatrix Pn = Qd + Ad.transpose() * P * (Ad - Bd * K);
    Pn = 0.5 * (Pn + Pn.transpose()).eval();
    const double change = (Pn - P).norm();
    P = Pn;
    if (change <= 1e-11 * P.norm()) break;
  }
  Qf_ = P;

  auto make = [&](bool fast, bool adaptive) {
    Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
    Ipopt::OptionsList& o = *app->Options();
    o.SetIntegerValue("print_level", cfg_.print_level);
    o.SetStringValue("sb", "yes");
    o.SetStringValue("linear_solver", "mumps");  // the only one in Debian's Ipopt (no HSL, Pardiso, WSMP)
    o.SetStringValue("hessian_approximation", "exact");
    o.SetStringValue("mu_strategy", adaptive ? "adaptive" : "monotone");
    o.SetNumericValue("tol", cfg_.tolerance);
    o.SetNumericValue("constr_viol_tol", cfg_.constraint_tolerance);
    o.SetIntegerValue("max_iter", cfg_.max_iterations);
    o.SetNumericValue("max_cpu_time", cfg_.max_wall_time);
    o.SetNumericValue("bound_relax_factor", 0.0);
    if (fast) {
      o.SetNumericValue("mu_init", cfg_.mu_init);
      o.SetStringValue("bound_mult_init_method", "mu-based");
      o.SetNumericValue("constr_mult_init_max", 0.0);  // y = 0: saves a factorisation of the LS system
      o.SetIntegerValue("mumps_pivot_order", 2);       // AMF: less fill than AMD or MUMPS's choice here
      o.SetIntegerValue("mumps_scaling", 0);
      o.SetIntegerValue("mumps_permuting_scaling", 0);
      // Iterative refinement only when the residual asks for it (Ipopt's residual_ratio_max).
      o.SetIntegerValue("min_refinement_steps", 0);
    }
    // From an empty stream: no ./ipopt.opt of the working directory overrides these options.
    std::istringstream no_options_file;
    app->Initialize(no_options_file);
    return app;
  };
  solver_->fast = make(true, false);
  solver_->fast_adaptive = make(true, true);
  if (cfg_.conservative_retry) solver_->conservative = make(false, false);
}

SwingToConfig load_swing_to_config(const std::string& planning_yaml, std::string_view robot) {
  SwingToConfig c;
  const config::Node root = config::Node::load_file(planning_yaml);
  const config::Node r = root.at("robots").at(robot);
  if (const auto t = r.find("swing_to")) {
    t->expect_only({"horizon", "liftoff", "touchdown", "apex", "support_line", "repeat_tolerance", "friction"});
    c.friction = t->get_double_or("friction", c.friction, 0.05, 2.0);
    c.support_line = t->get_double_or("support_line", c.support_line, 0.0, 1.0);
    c.repeat_tolerance = t->get_double_or("repeat_tolerance", c.repeat_tolerance, 0.0, 0.1);
    c.horizon = t->get_double_or("horizon", c.horizon, 0.1, 5.0);
    c.liftoff = t->get_double_or("liftoff", c.liftoff, 0.0, 5.0);
    c.touchdown = t->get_double_or("touchdown", c.touchdown, 0.0, 5.0);
    c.apex = t->get_double_or("apex", c.apex, 0.0, 1.0);
    if (!(0.0 < c.liftoff && c.liftoff < c.touchdown && c.touchdown <= c.horizon)) {
      t->fail("expected 0 < liftoff < touchdown <= horizon");
    }
  }
  return c;
}

SwingTrajectoryOptimizer::~SwingTrajectoryOptimizer() = default;

double StanceKinematics::inverse_kinematics(const Vec3& p, const Vec3& theta, const std::array<Vec3, kLegs>& feet,
                                           Eigen::Matrix<double, 12, 1>& q, double extra_margin) const noexcept {
  const Mat3 R = control::mpc::rotation_zyx(theta);
  double worst = 0.0;
  for (int i = 0; i < kLegs; ++i) {
    const Vec3 target = R.transpose() * (feet[uz(i)] - p);
    Vec3 ql = q.segment<3>(3 * i);
    Vec3 lo, hi;
    for (int j = 0; j < 3; ++j) {
      lo(j) = model_.q_min[uz(3 * i + j)] + cfg_.joint_limit_margin + extra_margin;
      hi(j) = model_.q_max[uz(3 * i + j)] - cfg_.joint_limit_margin - extra_margin;
    }
    LegKinematics lk;
    double err = 0.0, prev = std::numeric_limits<double>::infinity();
    for (int it = 0; it < 60; ++it) {
      control::mpc::leg_kinematics(model_.legs[uz(i)], ql, lk);
      const Vec3 e = target - lk.foot;
      err = e.norm();
      if (err < 1e-12) break;
      // Stalled against a joint limit (or out of reach): no sample of this pose will do better.
      if (err > 0.999 * prev && err > 1e-6) break;
      prev = err;
      // Pseudo-inverse step J' (J J' + eps I)^-1 e (eps only guards a singular knee).
      const Mat3 JJt = lk.jacobian * lk.jacobian.transpose() + 1e-10 * Mat3::Identity();
      Vec3 dq = lk.jacobian.transpose() * JJt.ldlt().solve(e);
      const double step = dq.norm();
      if (step > 0.3) dq *= 0.3 / step;
      ql = (ql + dq).cwiseMax(lo).cwiseMin(hi);
    }
    control::mpc::leg_kinematics(model_.legs[uz(i)], ql, lk);
    err = (target - lk.foot).norm();
    q.segment<3>(3 * i) = ql;
    worst = std::max(worst, err);
  }
  return worst;
}

bool StanceKinematics::pose(const Vec3& torso_position, const Mat3& R, double yaw_hint, const std::array<Vec3, kLegs>& feet,
                            Vec3& pos, Vec3& th, Eigen::Matrix<double, 12, 1>& q, double extra_margin) const noexcept {
  th = control::mpc::euler_zyx(R, yaw_hint);
  for (const double dz : cfg_.torso_height_samples) {
    pos = torso_position + dz * R.col(2);
    for (int j = 0; j < 12; ++j) q(j) = model_.nominal_joints[uz(j)];
    if (inverse_kinematics(pos, th, feet, q, extra_margin) < 1e-9) return true;
  }
  return false;
}

bool StanceKinematics::reachable(const msg::PoseData& torso, const std::array<msg::Vec3f, msg::kLegs>& contact,
                                 const std::array<msg::Vec3f, msg::kLegs>& normal) const noexcept {
  const auto& rq = torso.rotation;
  const Mat3 R = Eigen::Quaterniond(rq[0], rq[1], rq[2], rq[3]).normalized().toRotationMatrix();
  std::array<Vec3, kLegs> feet;
  for (int l = 0; l < kLegs; ++l) feet[uz(l)] = v3(contact[uz(l)]) + model_.foot_radius * v3(normal[uz(l)]).normalized();
  Vec3 pos, th;
  Eigen::Matrix<double, 12, 1> q;
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return pose(v3(torso.translation), R, yaw, feet, pos, th, q, cfg_.planner_joint_margin);
}

double SwingTrajectoryOptimizer::inverse_kinematics(const Vec3& p, const Vec3& theta, const std::array<Vec3, kLegs>& feet,
                                                   Eigen::Matrix<double, 12, 1>& q) const {
  return kin_.inverse_kinematics(p, theta, feet, q);
}

bool SwingTrajectoryOptimizer::setup(const msg::FootholdPlan& plan, std::size_t i, const msg::PlanarRegions& regions,
                                     TransitionProblem& p, SolveStatus& status, std::string& why,
                                     const StateVector* start) const {
  status = SolveStatus::kBadInput;
  p = TransitionProblem{};
  p.transition = static_cast<std::uint32_t>(i);
  if (i + 1 >= plan.count || plan.count > msg::kMaxStances) {
    why = "transition " + std::to_string(i) + " -> " + std::to_string(i + 1) + ": the plan has " + std::to_string(plan.count) +
          " stances";
    return false;
  }
  const msg::Stance& a = plan.stances[i];
  const msg::Stance& b = plan.stances[i + 1];
  const std::string tr = "transition " + std::to_string(i) + " -> " + std::to_string(i + 1);
  p.dt = cfg_.horizon / kKnots;
  p.liftoff_knot = static_cast<int>(std::lround(cfg_.liftoff / p.dt));
  p.touchdown_knot = static_cast<int>(std::lround(cfg_.touchdown / p.dt));
  if (!(0 < p.liftoff_knot && p.liftoff_knot < p.touchdown_knot && p.touchdown_knot <= kKnots)) {
    why = tr + ": lift-off " + std::to_string(cfg_.liftoff) + " s and touchdown " + std::to_string(cfg_.touchdown) +
          " s must satisfy 0 < lift-off < touchdown <= horizon";
    return false;
  }
  // Regions by id: normal, plane and boundary half-spaces.
  auto find = [&](std::uint32_t id) -> const msg::PlanarRegion* {
    for (std::uint32_t r = 0; r < regions.count && r < msg::kMaxRegions; ++r)
      if (regions.regions[r].id == id) return &regions.regions[r];
    return nullptr;
  };
  const double rf = model_.foot_radius;
  for (int l = 0; l < kLegs; ++l) {
    const std::size_t L = uz(l);
    if (!a.in_contact[L] || !b.in_contact[L]) {
      why = tr + ": leg " + std::to_string(l) + " is not in contact in both stances (full stances expected)";
      return false;
    }
    const Vec3 ga = v3(a.foot[L]), gb = v3(b.foot[L]);
    p.swing[L] = (gb - ga).norm() > 1e-3 || a.region[L] != b.region[L];
    const msg::PlanarRegion* ra = a.region[L] == msg::kNoRegion ? nullptr : find(a.region[L]);
    const msg::PlanarRegion* rb = b.region[L] == msg::kNoRegion ? nullptr : find(b.region[L]);
    if ((a.region[L] != msg::kNoRegion && ra == nullptr) || (b.region[L] != msg::kNoRegion && rb == nullptr)) {
      why = tr + ": leg " + std::to_string(l) + " stands on a region id missing from the regions given";
      return false;
    }
    p.normal[L] = ra != nullptr ? v3(ra->normal).normalized() : Vec3::UnitZ();
    p.normal_end[L] = rb != nullptr ? v3(rb->normal).normalized() : Vec3::UnitZ();
    p.foot_start[L] = ga + rf * p.normal[L];
    p.foot_end[L] = gb + rf * p.normal_end[L];
    p.region_end[L] = b.region[L];
    p.has_region[L] = rb != nullptr;
    if (rb != nullptr) {
      const Vec3 n = p.normal_end[L];
      const Vec3 t = v3(rb->world_T_region.translation);
      p.plane[L] = Eigen::Vector4d(n.x(), n.y(), n.z(), -n.dot(t) - rf);
      p.halfspaces[L] = static_cast<std::uint8_t>(control::mpc::region_halfspaces(*rb, cfg_.region_margin, p.halfspace[L]));
      for (int h = 0; h < p.halfspaces[L]; ++h) {
        const Eigen::Vector4d& hs = p.halfspace[L][uz(h)];
        if (p.swing[L] && hs.head<3>().dot(p.foot_end[L]) + hs(3) < 0.0) {
          why = tr + ": leg " + std::to_string(l) + "'s touchdown lies outside its region (id " + std::to_string(b.region[L]) +
                ") shrunk by the margin " + std::to_string(cfg_.region_margin) + " m";
          return false;
        }
      }
    }
  }
  if (start != nullptr) {
    // Chained: the feet are where the previous transition left them (a landed foot may sit off
    // its planned point, inside its region); the legs that stay keep that point.
    std::array<Vec3, kLegs> actual;
    model_.feet(*start, InputVector::Zero(), actual, nullptr);
    for (int l = 0; l < kLegs; ++l) {
      const std::size_t L = uz(l);
      if ((actual[L] - p.foot_start[L]).norm() > 0.1) {
        why = tr + ": leg " + std::to_string(l) + " of the start state is " + std::to_string((actual[L] - p.foot_start[L]).norm()) +
              " m from stance " + std::to_string(i) + "'s foothold";
        return false;
      }
      p.foot_start[L] = actual[L];
      if (!p.swing[L]) p.foot_end[L] = actual[L];
    }
  }
  for (int k = 0; k <= kKnots; ++k)
    for (int l = 0; l < kLegs; ++l)
      p.contact[uz(k)][uz(l)] = !p.swing[uz(l)] || k < p.liftoff_knot || k >= p.touchdown_knot;

  // Torso poses: sampled along each stance's torso z; the first whose IK reaches every foot
  // (StanceKinematics, the model the foothold planner checks its stances with).
  auto pose_of = [&](const msg::Stance& s, double yaw_hint, Vec3& pos, Vec3& th, Eigen::Matrix<double, 12, 1>& q) {
    const auto& rq = s.torso.rotation;
    const Mat3 R = Eigen::Quaterniond(rq[0], rq[1], rq[2], rq[3]).normalized().toRotationMatrix();
    std::array<Vec3, kLegs> feet;
    for (int l = 0; l < kLegs; ++l) {
      const std::size_t L = uz(l);
      feet[L] = &s == &a ? p.foot_start[L] : p.foot_end[L];
    }
    return kin_.pose(v3(s.torso.translation), R, yaw_hint, feet, pos, th, q);
  };
  Vec3 pa, tha, pb, thb;
  Eigen::Matrix<double, 12, 1> qa, qb;
  const auto& rq0 = a.torso.rotation;
  const double yaw_a = control::mpc::euler_zyx(Eigen::Quaterniond(rq0[0], rq0[1], rq0[2], rq0[3]).normalized().toRotationMatrix(), 0.0)(0);
  // From a given start state the first stance's pose is that state's (not sampled).
  const bool a_ok = start != nullptr || pose_of(a, yaw_a, pa, tha, qa);
  if (!a_ok || !pose_of(b, yaw_a, pb, thb, qb)) {
    status = SolveStatus::kInfeasibleStance;
    why = tr + ": no sampled torso pose reaches every foot of stance " + std::to_string(a_ok ? i + 1 : i) +
          " inside the joint limits (IK)";
    return false;
  }
  p.x_init.setZero();
  p.x_init.segment<3>(kIdxPos) = pa;
  p.x_init.segment<3>(kIdxEuler) = tha;
  p.x_init.segment<12>(kIdxJoints) = qa;
  if (start != nullptr) {
    p.x_init = *start;
    pa = start->segment<3>(kIdxPos);
    tha = start->segment<3>(kIdxEuler);
    qa = start->segment<12>(kIdxJoints);
  }

  // x_des and the guess: the base on a smoothstep, the joints by IK along the swing splines.
  const double T = cfg_.horizon;
  const double t_lo = p.liftoff_knot * p.dt, t_td = p.touchdown_knot * p.dt;
  Eigen::Matrix<double, 12, 1> q = qa;
  // The support-line pull (SwingToConfig::support_line) of the base xy at each knot, and its rate.
  std::array<Vec3, kKnots + 1> pull;
  for (int k = 0; k <= kKnots; ++k) {
    pull[uz(k)].setZero();
    const double t = k * p.dt;
    if (cfg_.support_line <= 0.0 || t <= t_lo || t >= t_td) continue;
    int stance[2] = {-1, -1}, n = 0;
    for (int l = 0; l < kLegs; ++l) {
      if (p.contact[uz(k)][uz(l)]) {
        if (n < 2) stance[n] = l;
        ++n;
      }
    }
    if (n != 2 || stance[0] + stance[1] != 3) continue;  // LF+RH (0, 3) or RF+LH (1, 2): a diagonal
    const Vec3 on_path = pa + smoothstep(t / T) * (pb - pa);
    const Eigen::Vector2d a2 = p.foot_start[uz(stance[0])].head<2>(), b2 = p.foot_start[uz(stance[1])].head<2>();
    if ((b2 - a2).squaredNorm() < 1e-6) continue;  // no line through one point
    const Eigen::Vector2d dir = (b2 - a2).normalized();
    const Eigen::Vector2d rel = on_path.head<2>() - a2;
    const Eigen::Vector2d off_line = rel - rel.dot(dir) * dir;  // from the line to the path point
    pull[uz(k)].head<2>() = -cfg_.support_line * std::sin(M_PI * (t - t_lo) / (t_td - t_lo)) * off_line;
  }
  for (int k = 0; k <= kKnots; ++k) {
    const double t = k * p.dt;
    const double s = smoothstep(t / T);
    const Vec3 pos = pa + s * (pb - pa) + pull[uz(k)];
    const Vec3 th = tha + s * (thb - tha);
    std::array<Vec3, kLegs> feet;
    for (int l = 0; l < kLegs; ++l) {
      const std::size_t L = uz(l);
      feet[L] = p.swing[L] ? swing_spline(p.foot_start[L], p.foot_end[L], cfg_.apex, (t - t_lo) / (t_td - t_lo)) : p.foot_start[L];
    }
    if (k == 0) {
      q = qa;
    } else if (k == kKnots) {
      q = qb;
    } else {
      inverse_kinematics(pos, th, feet, q);
    }
    StateVector& xd = p.x_des[uz(k)];
    xd.setZero();
    xd.segment<3>(kIdxVcom) = smoothstep_rate(t / T) / T * (pb - pa);
    if (k > 0 && k < kKnots) xd.segment<3>(kIdxVcom) += (pull[uz(k + 1)] - pull[uz(k - 1)]) / (2.0 * p.dt);
    xd.segment<3>(kIdxPos) = pos;
    xd.segment<3>(kIdxEuler) = th;
    xd.segment<12>(kIdxJoints) = q;
  }
  p.x_des[uz(kKnots)].segment<3>(kIdxPos) = pb;
  p.x_des[uz(kKnots)].segment<3>(kIdxEuler) = thb;
  p.x_des[0] = p.x_init;
  const double weight = model_.mass * std::fabs(model_.gravity.z());
  for (int k = 0; k <= kKnots; ++k) p.x_guess[uz(k)] = p.x_des[uz(k)];
  for (int k = 0; k < kKnots; ++k) {
    InputVector& u = p.u_guess[uz(k)];
    u.setZero();
    int n_stance = 0;
    for (int l = 0; l < kLegs; ++l) n_stance += p.contact[uz(k)][uz(l)] ? 1 : 0;
    for (int l = 0; l < kLegs; ++l)
      if (p.contact[uz(k)][uz(l)]) u(kIdxForce + 3 * l + 2) = weight / std::max(1, n_stance);
    u.segment<12>(kIdxJointVel) = (p.x_des[uz(k + 1)].segment<12>(kIdxJoints) - p.x_des[uz(k)].segment<12>(kIdxJoints)) / p.dt;
  }
  status = SolveStatus::kNone;
  why.clear();
  return true;
}

std::size_t SwingTrajectoryOptimizer::solve_plan(const msg::FootholdPlan& plan, std::size_t first,
                                                 const msg::PlanarRegions& regions, std::span<TransitionResult> out, bool chain,
                                                 const StateVector* start) {
  for (std::size_t j = 0; j < out.size(); ++j) {
    const StateVector* from = j == 0 ? start : (chain ? &out[j - 1].x[uz(kKnots)] : nullptr);
    if (!solve(plan, first + j, regions, out[j], from)) return j;
  }
  return out.size();
}

bool SwingTrajectoryOptimizer::solve(const msg::FootholdPlan& plan, std::size_t i, const msg::PlanarRegions& regions,
                                     TransitionResult& r, const StateVector* start) {
  auto p = std::make_unique<TransitionProblem>();
  SolveStatus st = SolveStatus::kNone;
  std::string why;
  if (!setup(plan, i, regions, *p, st, why, start)) {
    r = TransitionResult{};
    r.status = st;
    r.transition = static_cast<std::uint32_t>(i);
    r.message = why;
    return false;
  }
  return solve(*p, r);
}

int SwingTrajectoryOptimizer::repeat_of_failed(const TransitionProblem& p) const {
  if (!(cfg_.repeat_tolerance > 0.0)) return -1;
  const double tol = cfg_.repeat_tolerance;
  auto near = [tol](const auto& a, const auto& b) { return (a - b).cwiseAbs().maxCoeff() <= tol; };
  for (std::size_t k = 0; k < failed_count_; ++k) {
    const TransitionProblem& f = failed_problems_[k];
    // Region ids are left out (perception renumbers the same floor), and so is the momentum (a
    // robot standing still sways; its pose and joints do not move).
    if (p.swing != f.swing || p.has_region != f.has_region || !near(p.x_init.tail<18>(), f.x_init.tail<18>())) continue;
    bool same = true;
    for (std::size_t i = 0; i < kLegs && same; ++i) {
      same = near(p.foot_start[i], f.foot_start[i]) && near(p.foot_end[i], f.foot_end[i]) && near(p.plane[i], f.plane[i]);
    }
    if (same) return static_cast<int>(k);
  }
  return -1;
}

bool SwingTrajectoryOptimizer::solve(const TransitionProblem& p, TransitionResult& r) {
  if (const int k = repeat_of_failed(p); k >= 0) {
    ++repeated_failures_;
    r = failed_results_[static_cast<std::size_t>(k)];
    r.transition = p.transition;
    r.solve_ms = 0.0;
    return false;
  }
  const bool ok = solve_now(p, r);
  if (ok) {
    failed_count_ = 0;
  } else if (cfg_.repeat_tolerance > 0.0) {
    failed_problems_[failed_next_] = p;
    failed_results_[failed_next_] = r;
    failed_results_[failed_next_].message += " (repeats within " + std::to_string(cfg_.repeat_tolerance) + " fail at once)";
    failed_next_ = (failed_next_ + 1) % kRememberedFailures;
    failed_count_ = std::min(failed_count_ + 1, kRememberedFailures);
  }
  return ok;
}

bool SwingTrajectoryOptimizer::solve_now(const TransitionProblem& p, TransitionResult& r) {
  r.transition = p.transition;
  r.dt = p.dt;
  r.contact = p.contact;
  r.retried = false;
  const TransitionNlp nlp(model_, cfg_, Qf_, p);
  const auto t0 = std::chrono::steady_clock::now();
  int iterations = 0;
  auto attempt = [&](Ipopt::IpoptApplication& app) {
    Ipopt::SmartPtr<IpoptAdapter> tnlp = new IpoptAdapter(nlp);
    const Ipopt::ApplicationReturnStatus st = app.OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(tnlp)));
    iterations += tnlp->iterations();
    r.cost = tnlp->cost();
    nlp.unpack(tnlp->solution().data(), r.x, r.u);
    r.max_violation = max_violation(model_, cfg_, p, r.x, r.u);
    return st;
  };
  // A guess that nearly satisfies the constraints (at rest, chained): monotone mu, the cheapest
  // per iteration; further off (a moving start state): adaptive mu, far fewer iterations there.
  const bool near = max_violation(model_, cfg_, p, p.x_guess, p.u_guess) <= cfg_.monotone_guess_violation;
  Ipopt::ApplicationReturnStatus s = attempt(near ? *solver_->fast : *solver_->fast_adaptive);
  if ((s != Ipopt::Solve_Succeeded || !(r.max_violation <= cfg_.accept_violation)) && Ipopt::IsValid(solver_->conservative)) {
    r.retried = true;
    s = attempt(*solver_->conservative);
  }
  r.solve_ms = 1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.ipopt_status = static_cast<int>(s);
  r.ipopt_status_name = ipopt_status_name(s);
  r.iterations = iterations;
  const std::string tr = "transition " + std::to_string(p.transition) + " -> " + std::to_string(p.transition + 1);
  if (s != Ipopt::Solve_Succeeded) {
    r.status = SolveStatus::kNotConverged;
    r.message = tr + ": Ipopt returned " + r.ipopt_status_name + " after " + std::to_string(r.iterations) + " iterations (" +
                std::to_string(r.solve_ms) + " ms" + (r.retried ? ", fast start and conservative retry" : "") +
                "); its last iterate's worst: " + to_string(worst_violation(model_, cfg_, p, r.x, r.u)) +
                "; the guess's: " + to_string(worst_violation(model_, cfg_, p, p.x_guess, p.u_guess));
    return false;
  }
  if (!(r.max_violation <= cfg_.accept_violation)) {
    r.status = SolveStatus::kViolated;
    r.message = tr + ": Ipopt reported success but a constraint is violated: " +
                to_string(worst_violation(model_, cfg_, p, r.x, r.u)) + (r.retried ? " (fast start and conservative retry)" : "");
    return false;
  }
  r.status = SolveStatus::kSuccess;
  r.message.clear();
  return true;
}

}  // namespace quadpips::planning::swing_to
