#include "tests/control/mpc/mpc_ipopt.hpp"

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

#include <algorithm>
#include <cmath>

namespace quadpips::control::mpc::oracle {
namespace {

using Ipopt::Index;
using Ipopt::Number;

constexpr std::size_t uz(int i) { return static_cast<std::size_t>(i); }
constexpr int kBlock = kNx + kNu;  // x_k, u_k

class OcpNlp final : public Ipopt::TNLP {
 public:
  OcpNlp(const CentroidalOcp& ocp, const StateVector& x0, const std::vector<StateVector>& xi,
         const std::vector<InputVector>& ui, bool gauss_newton)
      : ocp_(ocp), x0_(x0), xi_(xi), ui_(ui), gn_(gauss_newton), n_(ocp.knots()), lin_(uz(n_)), x_(uz(n_ + 1)), u_(uz(n_)) {
    row_.resize(uz(n_ + 1));
    int r = kNx;  // x_0 = x0 first
    for (int k = 0; k < n_; ++k) {
      row_[uz(k)] = r;
      r += kNx + ocp.equalities(k);
    }
    m_ = r;
  }

  IpoptOcpResult result;

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& index_style) override {
    n = kBlock * n_ + kNx;
    m = m_;
    Index nnz = kNx;
    for (int k = 0; k < n_; ++k) nnz += kNx * kNx + kNx * kNu + kNx + ocp_.equalities(k) * kBlock;
    nnz_jac_g = nnz;
    nnz_h_lag = gn_ ? n_ * (kBlock * (kBlock + 1) / 2) + kNx * (kNx + 1) / 2 : 0;
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    for (Index i = 0; i < n; ++i) {
      x_l[i] = -1e20;
      x_u[i] = 1e20;
    }
    for (Index i = 0; i < m; ++i) g_l[i] = g_u[i] = 0.0;
    return true;
  }

  bool get_starting_point(Index, bool, Number* z, bool, Number*, Number*, Index, bool, Number*) override {
    for (int k = 0; k <= n_; ++k) {
      for (int j = 0; j < kNx; ++j) z[k * kBlock + j] = xi_[uz(k)](j);
      if (k < n_) {
        for (int j = 0; j < kNu; ++j) z[k * kBlock + kNx + j] = ui_[uz(k)](j);
      }
    }
    return true;
  }

  bool eval_f(Index, const Number* z, bool new_x, Number& f) override {
    update(z, new_x);
    f = cost_;
    return std::isfinite(cost_);
  }

  bool eval_grad_f(Index n, const Number* z, bool new_x, Number* grad) override {
    update(z, new_x);
    std::fill(grad, grad + n, 0.0);
    for (int k = 0; k < n_; ++k) {
      for (int j = 0; j < kNx; ++j) grad[k * kBlock + j] = lin_[uz(k)].qx(j);
      for (int j = 0; j < kNu; ++j) grad[k * kBlock + kNx + j] = lin_[uz(k)].ru(j);
    }
    for (int j = 0; j < kNx; ++j) grad[n_ * kBlock + j] = qN_(j);
    return true;
  }

  bool eval_g(Index, const Number* z, bool new_x, Index, Number* g) override {
    update(z, new_x);
    for (int j = 0; j < kNx; ++j) g[j] = x_[0](j) - x0_(j);
    for (int k = 0; k < n_; ++k) {
      const KnotLinearisation& l = lin_[uz(k)];
      const int r = row_[uz(k)];
      for (int j = 0; j < kNx; ++j) g[r + j] = l.next(j) - x_[uz(k + 1)](j);
      for (Eigen::Index j = 0; j < l.g.size(); ++j) g[r + kNx + j] = l.g(j);
    }
    return true;
  }

  bool eval_jac_g(Index, const Number* z, bool new_x, Index, Index, Index* rows, Index* cols, Number* v) override {
    if (v != nullptr) update(z, new_x);
    Index e = 0;
    auto put = [&](Index r, Index c, double value) {
      if (v == nullptr) {
        rows[e] = r;
        cols[e] = c;
      } else {
        v[e] = value;
      }
      ++e;
    };
    for (int j = 0; j < kNx; ++j) put(j, j, 1.0);
    for (int k = 0; k < n_; ++k) {
      const KnotLinearisation* l = v != nullptr ? &lin_[uz(k)] : nullptr;
      const int r = row_[uz(k)], cx = k * kBlock, cu = cx + kNx, cn = (k + 1) * kBlock;
      for (int i = 0; i < kNx; ++i) {
        for (int j = 0; j < kNx; ++j) put(r + i, cx + j, l ? l->A(i, j) : 0.0);
        for (int j = 0; j < kNu; ++j) put(r + i, cu + j, l ? l->B(i, j) : 0.0);
        put(r + i, cn + i, -1.0);
      }
      const int ne = ocp_.equalities(k);
      for (int i = 0; i < ne; ++i) {
        for (int j = 0; j < kNx; ++j) put(r + kNx + i, cx + j, l ? l->C(i, j) : 0.0);
        for (int j = 0; j < kNu; ++j) put(r + kNx + i, cu + j, l ? l->D(i, j) : 0.0);
      }
    }
    return true;
  }

  bool eval_h(Index, const Number* z, bool new_x, Number obj_factor, Index, const Number*, bool, Index, Index* rows,
              Index* cols, Number* v) override {
    if (!gn_) return false;
    if (v != nullptr) update(z, new_x);
    Index e = 0;
    for (int k = 0; k <= n_; ++k) {
      const int size = k < n_ ? kBlock : kNx;
      for (int i = 0; i < size; ++i) {
        for (int j = 0; j <= i; ++j) {
          if (v == nullptr) {
            rows[e] = k * kBlock + i;
            cols[e] = k * kBlock + j;
          } else {
            double h = 0;
            if (k == n_) {
              h = QN_(i, j);
            } else {
              const KnotLinearisation& l = lin_[uz(k)];
              if (i < kNx) {
                h = l.Qxx(i, j);
              } else if (j < kNx) {
                h = l.Pux(i - kNx, j);
              } else {
                h = l.Ruu(i - kNx, j - kNx);
              }
            }
            v[e] = obj_factor * h;
          }
          ++e;
        }
      }
    }
    return true;
  }

  bool intermediate_callback(Ipopt::AlgorithmMode, Index iter, Number, Number, Number, Number, Number, Number, Number,
                             Number, Index, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    result.iterations = iter;
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Index, const Number* z, const Number*, const Number*, Index, const Number* g,
                         const Number*, Number obj_value, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    load(z);
    result.x = x_;
    result.u = u_;
    result.cost = obj_value;
    double viol = 0;
    for (Index i = 0; i < m_; ++i) viol = std::max(viol, std::fabs(g[i]));
    result.violation = viol;
  }

 private:
  void load(const Number* z) {
    for (int k = 0; k <= n_; ++k) {
      for (int j = 0; j < kNx; ++j) x_[uz(k)](j) = z[k * kBlock + j];
      if (k < n_) {
        for (int j = 0; j < kNu; ++j) u_[uz(k)](j) = z[k * kBlock + kNx + j];
      }
    }
  }
  void update(const Number* z, bool new_x) {
    if (!new_x && have_) return;
    load(z);
    cost_ = 0;
    StateVector next;
    EqVector g;
    for (int k = 0; k < n_; ++k) cost_ += ocp_.stage(k, x_[uz(k)], u_[uz(k)], next, g, &lin_[uz(k)]);
    cost_ += ocp_.terminal(x_[uz(n_)], &qN_, &QN_);
    have_ = true;
  }

  const CentroidalOcp& ocp_;
  StateVector x0_;
  const std::vector<StateVector>& xi_;
  const std::vector<InputVector>& ui_;
  bool gn_;
  int n_;
  int m_ = 0;
  std::vector<int> row_;
  std::vector<KnotLinearisation> lin_;
  std::vector<StateVector> x_;
  std::vector<InputVector> u_;
  StateVector qN_;
  StateMatrix QN_;
  double cost_ = 0;
  bool have_ = false;
};

}  // namespace

IpoptOcpResult solve_ocp_with_ipopt(const CentroidalOcp& ocp, const StateVector& x0, const std::vector<StateVector>& x_init,
                                    const std::vector<InputVector>& u_init, const IpoptOcpOptions& opt) {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", opt.print_level);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetNumericValue("tol", opt.tol);
  app->Options()->SetNumericValue("constr_viol_tol", 1e-10);
  app->Options()->SetIntegerValue("max_iter", opt.max_iter);
  app->Options()->SetStringValue("hessian_approximation", opt.quasi_newton ? "limited-memory" : "exact");
  if (opt.quasi_newton) app->Options()->SetIntegerValue("limited_memory_max_history", 50);
  if (app->Initialize() != Ipopt::Solve_Succeeded) return IpoptOcpResult{};
  Ipopt::SmartPtr<OcpNlp> nlp = new OcpNlp(ocp, x0, x_init, u_init, !opt.quasi_newton);
  const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
  IpoptOcpResult r = nlp->result;
  r.status = static_cast<int>(status);
  r.solved = status == Ipopt::Solve_Succeeded || status == Ipopt::Solved_To_Acceptable_Level;
  return r;
}

}  // namespace quadpips::control::mpc::oracle
