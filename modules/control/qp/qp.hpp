#pragma once
// Dense QP solver for the small problems of the whole-body controller (paper Sec. VII-C: the
// WBC is a hierarchical QP, docs/architecture.md section 6).
//
//     minimise    1/2 x' H x + g' x
//     subject to  A_eq x  = b_eq
//                 l <= C x <= u        (either side may be infinite)
//
// H must be symmetric positive definite (strictly convex; only its lower triangle is read). A
// hierarchical QP level whose Hessian is only semi-definite needs a small regularisation.
// Bounds with l > u, l = +inf or u = -inf are reported as infeasible.
//
// The method is the dual active-set method of Goldfarb and Idnani (Math. Programming 27, 1983): start from the unconstrained
// minimum, add the most violated constraint, keep the dual feasible, drop constraints whose
// multipliers would turn negative. It keeps the factorisation  L^-1 N = Q [R; 0]  (H = L L',
// N the active normals) as J = L^-T Q and the upper triangle R, updated by Givens rotations.
//
// Real-time use: every buffer has a compile-time maximum size (Eigen's MaxRows/MaxCols), so
// solve() never allocates, throws or locks, and it stops after a bounded number of active-set
// changes. Warm start: solve(p, true) begins from the active set of the previous solve (or the
// one given to set_active_set()); where that guess is right a solve is one factorisation and a
// few O(n^2) updates.
//
// Infeasible problems are reported (QpStatus::kInfeasible), never returned as a solution: the
// dual method detects infeasibility as an unbounded dual step (a violated constraint that no
// primal step can reach and no dual step can trade for an active one).

#include <Eigen/Core>
#include <Eigen/Cholesky>

#include <array>
#include <cstdint>
#include <limits>
#include <span>

namespace quadpips::control::qp {

enum class QpStatus : std::uint8_t {
  kOptimal = 0,
  kInfeasible,      // no x satisfies the constraints (x() is then NaN)
  kMaxIterations,   // step budget spent (degenerate or badly scaled problem); x() is the last
                    // iterate: optimal for the active constraints, possibly violating others
  kNotConvex,       // H is not positive definite (Cholesky failed); x() is NaN
  kInvalidProblem,  // sizes inconsistent or beyond the maxima, or NaN in the data; x() is NaN
};

const char* to_string(QpStatus status);

struct QpSettings {
  // A constraint counts as violated when n'x - b < -tol * (1 + |b| + |n|_1 |x|_inf): relative
  // to the round-off of evaluating it.
  double feasibility_tolerance = 1e-10;
  // A new normal counts as linearly dependent on the active ones when the part of it outside
  // their span (in the H^-1 metric) is below this fraction of its norm.
  double dependency_tolerance = 1e-10;
  // Steps of the dual method allowed per solve; 0 means 5 * (n + m_eq + 2 m_ineq) + 10.
  int max_iterations = 0;
};

// Inequality sides, as active_set() lists them: row j of C has its lower side (C_j x >= l_j)
// numbered 2j and its upper side (C_j x <= u_j) numbered 2j + 1. Equalities are always active.
constexpr int lower_side(int row) { return 2 * row; }
constexpr int upper_side(int row) { return 2 * row + 1; }
constexpr int side_row(int side) { return side / 2; }
constexpr bool is_upper_side(int side) { return side % 2 == 1; }

template <int MaxVars = 48, int MaxEq = 24, int MaxIneq = 64>
class DenseQp {
  static_assert(MaxVars > 0 && MaxEq >= 0 && MaxIneq >= 0);

 public:
  static constexpr int kMaxVars = MaxVars;
  static constexpr int kMaxEq = MaxEq;
  static constexpr int kMaxIneq = MaxIneq;
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  // Eigen requires row-major storage where at most one row fits.
  template <int Rows, int Cols>
  using MaxMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic,
                                  (Rows == 1 && Cols != 1) ? Eigen::RowMajor : Eigen::ColMajor, Rows, Cols>;
  template <int Rows>
  using MaxVector = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, Rows, 1>;

  using HessianMatrix = MaxMatrix<MaxVars, MaxVars>;
  using VarVector = MaxVector<MaxVars>;
  using EqMatrix = MaxMatrix<MaxEq, MaxVars>;
  using EqVector = MaxVector<MaxEq>;
  using IneqMatrix = MaxMatrix<MaxIneq, MaxVars>;
  using IneqVector = MaxVector<MaxIneq>;

  // The problem data. resize() sets the sizes (no allocation: storage is inline), zeroes the
  // matrices and opens every bound (l = -inf, u = +inf). Sizes beyond the maxima make resize()
  // return false and leave the problem empty.
  struct Problem {
    HessianMatrix H;
    VarVector g;
    EqMatrix A_eq;
    EqVector b_eq;
    IneqMatrix C;
    IneqVector l;
    IneqVector u;

    bool resize(int n, int m_eq, int m_ineq);
    int num_vars() const { return static_cast<int>(g.size()); }
    int num_eq() const { return static_cast<int>(b_eq.size()); }
    int num_ineq() const { return static_cast<int>(l.size()); }
  };

  DenseQp() = default;
  explicit DenseQp(const QpSettings& settings) : settings_(settings) {}

  // Solves p. With warm_start, starts from the previous solve's active set (or the one set by
  // set_active_set()); constraints of that set that no longer fit are skipped.
  QpStatus solve(const Problem& p, bool warm_start = false);

  QpStatus status() const { return status_; }
  const VarVector& x() const { return x_; }
  double objective() const { return objective_; }
  // Multipliers with  H x + g = A_eq' y + C' z;  z_j > 0 only where C_j x = l_j, z_j < 0 only
  // where C_j x = u_j.
  const EqVector& multipliers_eq() const { return y_; }
  const IneqVector& multipliers_ineq() const { return z_; }
  // Steps of the dual method in the last solve (each adds or drops one constraint after a scan
  // of all constraints); warm-start insertions are not counted here but in warm_start_kept().
  int iterations() const { return iterations_; }
  // Constraints of the warm-start guess still active when the dual method began.
  int warm_start_kept() const { return warm_kept_; }
  // Active inequality sides at the last optimal solution (see lower_side()/upper_side()).
  std::span<const int> active_set() const { return {warm_.data(), static_cast<std::size_t>(num_warm_)}; }
  // Seeds the next warm start; sides that do not exist in that problem are skipped.
  void set_active_set(std::span<const int> sides);

  const QpSettings& settings() const { return settings_; }
  void set_settings(const QpSettings& settings) { settings_ = settings; }

 private:
  // Constraint ids inside a solve: equality i is i, inequality side k is m_eq + k.
  // Normal n and bound b of constraint id, written as n'x >= b (or = b for equalities).
  double normal(const Problem& p, int id, VarVector& n) const;
  double bound(const Problem& p, int id) const;
  bool is_equality(int id) const { return id < m_eq_; }
  // d = J' n; z = J2 d2; r = R^-1 d1 for the q active constraints. Returns |d2| / |d|.
  double step_directions(const VarVector& n);
  void add_constraint(int id, double multiplier);  // uses d_ from step_directions()
  void rotate_columns(int k, double c, double s);   // Givens rotation of columns k, k+1 of J
  void drop_constraint(int position);
  // Closed-form x and multipliers for the current active set (used after warm-start drops).
  void solve_on_active_set(const Problem& p);
  // Round-off scale of evaluating constraint n'x >= b at the current x.
  double tolerance(double b, double n_l1, double x_inf) const;
  QpStatus finish(const Problem& p, QpStatus status);

  QpSettings settings_{};
  int n_ = 0, m_eq_ = 0, m_ineq_ = 0;

  Eigen::LLT<HessianMatrix> llt_;
  HessianMatrix J_;  // L^-T Q
  HessianMatrix R_;  // upper triangular, q x q in use
  VarVector x_, d_, z_dir_, r_, u_, n_work_, np_, tmp_;
  IneqVector row_l1_, row_l2_;  // norms of the rows of C
  IneqVector cx_;               // C x
  std::array<int, static_cast<std::size_t>(MaxVars)> active_{};  // constraint ids, q in use
  std::array<bool, static_cast<std::size_t>(MaxEq + 2 * MaxIneq + 1)> is_active_{};
  int q_ = 0;

  std::array<int, static_cast<std::size_t>(MaxVars)> warm_{};  // inequality ids kept for the next warm start
  int num_warm_ = 0;

  EqVector y_;
  IneqVector z_;
  double objective_ = 0.0;
  int iterations_ = 0;
  int warm_kept_ = 0;
  QpStatus status_ = QpStatus::kInvalidProblem;
};

// The size the WBC uses (18 accelerations + 12 forces, plus slack variables of a priority level).
using WbcQp = DenseQp<48, 24, 64>;

}  // namespace quadpips::control::qp

#include "control/qp/qp_impl.hpp"

namespace quadpips::control::qp {
extern template class DenseQp<48, 24, 64>;  // compiled once, in qp.cpp
}  // namespace quadpips::control::qp
