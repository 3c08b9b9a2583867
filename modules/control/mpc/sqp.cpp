#include "control/mpc/sqp.hpp"

#include <algorithm>
#include <cmath>

namespace quadpips::control::mpc {

namespace {
constexpr std::size_t uz(int i) { return static_cast<std::size_t>(i); }
}  // namespace

SqpSolver::SqpSolver(const CentroidalOcp& ocp, const SqpSettings& settings)
    : ocp_(ocp),
      s_(settings),
      n_(ocp.knots()),
      x_(uz(n_ + 1), StateVector::Zero()),
      xt_(uz(n_ + 1), StateVector::Zero()),
      u_(uz(n_), InputVector::Zero()),
      ut_(uz(n_), InputVector::Zero()),
      knots_(uz(n_)),
      qr_(kNu, kMaxEq) {}

// u = u0 + Pu dx + Pz z satisfies g + C dx + D du = 0 for every dx, z (D of full row rank):
// with D' = Q [R1; 0], du = Q1 y + Q2 z and R1' y = -(g + C dx).
void SqpSolver::project(Knot& kn) noexcept {
  const KnotLinearisation& l = kn.lin;
  const int ne = static_cast<int>(l.g.size());
  Dt_ = l.D.transpose();
  qr_.compute(Dt_);
  Qfull_ = qr_.householderQ();
  const auto R1t = qr_.matrixQR().topRows(ne).transpose().template triangularView<Eigen::Lower>();
  Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxEq, 1> y = R1t.solve(l.g);
  EqStateMatrix Y = R1t.solve(l.C);
  kn.u0.noalias() = -Qfull_.leftCols(ne) * y;
  kn.Pu.noalias() = -Qfull_.leftCols(ne) * Y;
  kn.nz = kNu - ne;
  kn.Pz = Qfull_.rightCols(kn.nz);
}

bool SqpSolver::iterate(const StateVector& x0) noexcept {
  const CentroidalOcp& ocp = ocp_;
  // 1. Linearise and project, knot by knot.
  StateVector next;
  EqVector g;
  for (int k = 0; k < n_; ++k) {
    Knot& kn = knots_[uz(k)];
    ocp.stage(k, x_[uz(k)], u_[uz(k)], next, g, &kn.lin);
    project(kn);
  }
  ocp.terminal(x_[uz(n_)], &qN_, &QN_);

  // 2. Riccati recursion on the projected LQ problem.
  V_ = QN_;
  v_ = qN_;
  for (int k = n_ - 1; k >= 0; --k) {
    Knot& kn = knots_[uz(k)];
    const KnotLinearisation& l = kn.lin;
    const int nz = kn.nz;
    kn.At = l.A;
    kn.At.noalias() += l.B * kn.Pu;
    kn.Bt.resize(kNx, nz);
    kn.Bt.noalias() = l.B * kn.Pz;
    kn.bt = l.next - x_[uz(k + 1)];
    kn.bt.noalias() += l.B * kn.u0;
    // Cost in (dx, z).
    InputStateMatrix RPu = l.Pux;
    RPu.noalias() += l.Ruu * kn.Pu;
    InputVector ru0 = l.ru;
    ru0.noalias() += l.Ruu * kn.u0;
    StateMatrix Qt = l.Qxx;
    Qt.noalias() += kn.Pu.transpose() * RPu;
    Qt.noalias() += l.Pux.transpose() * kn.Pu;
    StateVector qt = l.qx;
    qt.noalias() += kn.Pu.transpose() * ru0;
    qt.noalias() += l.Pux.transpose() * kn.u0;
    // Riccati step.
    VA_.noalias() = V_ * kn.At;
    VB_.resize(kNx, nz);
    VB_.noalias() = V_ * kn.Bt;
    Vb_ = v_;
    Vb_.noalias() += V_ * kn.bt;
    ZMat RPz(kNu, nz);
    RPz.noalias() = l.Ruu * kn.Pz;
    H_.resize(nz, nz);
    H_.noalias() = kn.Pz.transpose() * RPz;
    H_.noalias() += kn.Bt.transpose() * VB_;
    H_.diagonal().array() += s_.regularisation;
    G_.resize(nz, kNx);
    G_.noalias() = kn.Pz.transpose() * RPu;
    G_.noalias() += kn.Bt.transpose() * VA_;
    g_.resize(nz);
    g_.noalias() = kn.Pz.transpose() * ru0;
    g_.noalias() += kn.Bt.transpose() * Vb_;
    llt_.compute(H_);
    if (llt_.info() != Eigen::Success) return false;
    kn.K.resize(nz, kNx);
    kn.K = -llt_.solve(G_);
    kn.kff.resize(nz);
    kn.kff = -llt_.solve(g_);
    V_ = Qt;
    V_.noalias() += kn.At.transpose() * VA_;
    V_.noalias() += G_.transpose() * kn.K;
    V_ = 0.5 * (V_ + V_.transpose()).eval();
    v_ = qt;
    v_.noalias() += kn.At.transpose() * Vb_;
    v_.noalias() += G_.transpose() * kn.kff;
  }

  // 3. Forward pass: the LQ solution and the model's cost derivative along it.
  StateVector dx = x0 - x_[0];
  double step_norm = 0.0, dcost = 0.0;
  for (int k = 0; k < n_; ++k) {
    Knot& kn = knots_[uz(k)];
    ZVec z = kn.kff;
    z.noalias() += kn.K * dx;
    kn.dx = dx;
    kn.du = kn.u0;
    kn.du.noalias() += kn.Pu * dx;
    kn.du.noalias() += kn.Pz * z;
    dcost += kn.lin.qx.dot(dx) + kn.lin.ru.dot(kn.du);
    step_norm = std::max({step_norm, dx.lpNorm<Eigen::Infinity>(), kn.du.lpNorm<Eigen::Infinity>()});
    StateVector nx = kn.bt;
    nx.noalias() += kn.At * dx;
    nx.noalias() += kn.Bt * z;
    dx = nx;
  }
  dxN_ = dx;
  dcost += qN_.dot(dx);
  step_norm = std::max(step_norm, dx.lpNorm<Eigen::Infinity>());
  report_.step_norm = step_norm;

  // 4. Filter line search.
  double cost0 = 0, viol0 = 0;
  trial(x0, 0.0, cost0, viol0);
  double alpha = 1.0;
  bool accepted = false;
  double cost = cost0, viol = viol0;
  while (alpha >= s_.alpha_min) {
    trial(x0, alpha, cost, viol);
    if (std::isfinite(cost) && viol <= s_.violation_max) {
      if (viol < s_.violation_min && viol0 < s_.violation_min && dcost < 0.0) {
        accepted = cost < cost0 + s_.armijo * alpha * dcost;
      } else {
        accepted = cost < cost0 - s_.gamma_c * viol0 || viol < (1.0 - s_.gamma_c) * viol0;
      }
    }
    if (accepted) break;
    alpha *= s_.alpha_decay;
  }
  ++report_.iterations;
  if (!accepted) {
    report_.step = 0.0;
    report_.cost = cost0;
    report_.violation = viol0;
    report_.converged = step_norm < s_.step_tolerance;
    return false;
  }
  for (int k = 0; k <= n_; ++k) x_[uz(k)] = xt_[uz(k)];
  for (int k = 0; k < n_; ++k) u_[uz(k)] = ut_[uz(k)];
  report_.step = alpha;
  report_.cost = cost;
  report_.violation = viol;
  report_.converged = alpha * step_norm < s_.step_tolerance ||
                      (std::fabs(cost - cost0) <= s_.cost_tolerance * std::max(1.0, std::fabs(cost0)) &&
                       viol < s_.violation_min && alpha == 1.0);
  return true;
}

void SqpSolver::trial(const StateVector& x0, double alpha, double& cost, double& violation) noexcept {
  StateVector next;
  EqVector g;
  double v2 = 0.0;
  cost = 0.0;
  for (int k = 0; k < n_; ++k) {
    const Knot& kn = knots_[uz(k)];
    xt_[uz(k)] = x_[uz(k)] + alpha * kn.dx;
    ut_[uz(k)] = u_[uz(k)] + alpha * kn.du;
  }
  xt_[uz(n_)] = x_[uz(n_)] + alpha * dxN_;
  v2 += (xt_[0] - x0).squaredNorm();
  for (int k = 0; k < n_; ++k) {
    cost += ocp_.stage(k, xt_[uz(k)], ut_[uz(k)], next, g, nullptr);
    v2 += (next - xt_[uz(k + 1)]).squaredNorm() + g.squaredNorm();
  }
  cost += ocp_.terminal(xt_[uz(n_)], nullptr, nullptr);
  violation = std::sqrt(v2);
}

const SqpReport& SqpSolver::solve(const StateVector& x0, int iterations) noexcept {
  report_ = SqpReport{};
  for (int it = 0; it < iterations; ++it) {
    iterate(x0);
    if (report_.converged) break;
  }
  return report_;
}

}  // namespace quadpips::control::mpc
