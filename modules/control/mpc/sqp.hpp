#pragma once
// Multiple-shooting SQP for the centroidal OCP (ocp.hpp), as in OCS2's SqpSolver: each iteration
// linearises the dynamics and equality constraints at every knot and takes the quadratic model
// of the cost (Gauss-Newton Hessian of the barriers), eliminates the state-input equalities by
// projection onto their null space (u = u0 + Pu dx + Pz z), solves the resulting LQ problem
// with a Riccati recursion over the horizon, and steps along the solution with a filter line
// search on (cost, constraint violation). Warm start: the caller leaves the previous solution
// (shifted) in x() and u(). Every buffer is sized at construction: iterate() does not allocate.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/QR>
#include <vector>

#include "control/mpc/ocp.hpp"

namespace quadpips::control::mpc {

struct SqpSettings {
  double regularisation = 1e-8;  // added to the reduced input Hessian
  // Filter line search (OCS2's multiple-shooting SQP): a step is taken if it lowers the cost or
  // the constraint violation; near feasibility it must satisfy Armijo on the cost.
  double alpha_min = 1e-3;
  double alpha_decay = 0.5;
  double armijo = 1e-4;
  double gamma_c = 1e-6;
  double violation_max = 1e6;
  double violation_min = 1e-6;
  // Convergence (solve to convergence, e.g. for the oracle check).
  double step_tolerance = 1e-9;  // max |dx|, |du| of an accepted step
  double cost_tolerance = 1e-12; // relative cost change of an accepted step
};

struct SqpReport {
  int iterations = 0;
  double cost = 0.0;
  double violation = 0.0;  // L2 norm of dynamics defects, initial-state error and equalities
  double step = 0.0;       // last accepted step length alpha (0: rejected)
  double step_norm = 0.0;  // max |dx|, |du| of the last LQ solution
  bool converged = false;
};

class SqpSolver {
 public:
  SqpSolver(const CentroidalOcp& ocp, const SqpSettings& settings);

  // Trajectory, warm start in and solution out: x (N + 1), u (N).
  std::vector<StateVector>& x() { return x_; }
  std::vector<InputVector>& u() { return u_; }
  const std::vector<StateVector>& x() const { return x_; }
  const std::vector<InputVector>& u() const { return u_; }

  // Up to `iterations` SQP iterations from the current trajectory with x_0 = x0 (stops early
  // when converged).
  const SqpReport& solve(const StateVector& x0, int iterations) noexcept;
  const SqpReport& report() const { return report_; }
  const SqpSettings& settings() const { return s_; }

 private:
  using ZMat = Eigen::Matrix<double, kNx, Eigen::Dynamic, Eigen::ColMajor, kNx, kNu>;
  using HMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kNu, kNu>;
  using KMat = Eigen::Matrix<double, Eigen::Dynamic, kNx, Eigen::ColMajor, kNu, kNx>;
  using ZVec = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kNu, 1>;
  using DtMat = Eigen::Matrix<double, kNu, Eigen::Dynamic, Eigen::ColMajor, kNu, kMaxEq>;

  struct Knot {
    KnotLinearisation lin;
    InputVector u0;
    InputStateMatrix Pu;
    ZMat Pz;         // input null space of the equalities (kNu x nz)
    int nz = 0;
    StateMatrix At;  // A + B Pu
    ZMat Bt;         // B Pz
    StateVector bt;  // defect + B u0
    KMat K;
    ZVec kff;
    StateVector dx;
    InputVector du;
  };

  bool iterate(const StateVector& x0) noexcept;
  void project(Knot& kn) noexcept;
  // Cost and violation (L2) of x + alpha dx, u + alpha du, into the trial buffers.
  void trial(const StateVector& x0, double alpha, double& cost, double& violation) noexcept;

  const CentroidalOcp& ocp_;
  SqpSettings s_;
  int n_;
  std::vector<StateVector> x_, xt_;
  std::vector<InputVector> u_, ut_;
  std::vector<Knot> knots_;
  StateVector qN_, dxN_;
  StateMatrix QN_;
  // Riccati workspace.
  StateMatrix V_, VA_;
  StateVector v_, Vb_;
  ZMat VB_;
  HMat H_;
  KMat G_;
  ZVec g_;
  Eigen::LLT<HMat> llt_;
  Eigen::HouseholderQR<DtMat> qr_;
  DtMat Dt_;
  InputMatrix Qfull_;
  SqpReport report_;
};

}  // namespace quadpips::control::mpc
