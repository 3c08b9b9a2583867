#pragma once
// Ipopt as the oracle of the centroidal OCP (test and benchmark only): the same discretised
// problem as the SQP - variables x_0..x_N, u_0..u_{N-1}; the same objective (tracking, input
// weight, relaxed barriers: CentroidalOcp::stage / terminal); equality constraints x_0 = x0, the
// Euler-discretised dynamics and the per-knot state-input equalities - solved by Ipopt's
// interior point method (its own filter line search and sparse KKT factorisation). The Hessian
// is the cost's Gauss-Newton model by default (Ipopt's limited-memory quasi-Newton converges too
// slowly on this problem: hundreds of iterations); at the solution the KKT conditions hold with
// the exact gradients and Jacobians either way.
#include <vector>

#include "control/mpc/ocp.hpp"

namespace quadpips::control::mpc::oracle {

struct IpoptOcpOptions {
  double tol = 1e-10;
  int max_iter = 3000;
  bool quasi_newton = false;  // true: L-BFGS; false: the Gauss-Newton cost Hessian (constraint curvature dropped)
  int print_level = 0;
};

struct IpoptOcpResult {
  bool solved = false;
  int status = 0;
  int iterations = 0;
  double cost = 0.0;
  double violation = 0.0;  // max |constraint|
  std::vector<StateVector> x;
  std::vector<InputVector> u;
};

IpoptOcpResult solve_ocp_with_ipopt(const CentroidalOcp& ocp, const StateVector& x0, const std::vector<StateVector>& x_init,
                                    const std::vector<InputVector>& u_init, const IpoptOcpOptions& opt = IpoptOcpOptions{});

}  // namespace quadpips::control::mpc::oracle
