// The swing trajectory optimisation: for each robot, a static-walk plan over flat ground and one
// over stepping stones solved transition by transition; every knot re-checked against the MPC's
// model (SrbdModel::dynamics, ::feet) and the regions themselves by the code below, which shares
// nothing with the NLP callbacks; derivatives of the NLP against central differences; failures
// reported with Ipopt's status and the transition.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <cstdio>
#include <fstream>
#include <memory>
#include <random>
#include <vector>

#include "common/config/config.hpp"
#include "planning/foothold_search/foothold_search.hpp"
#include "planning/swing_to/swing_to.hpp"
#include "tests/control/mpc/mpc_fixture.hpp"
#include "tests/planning/swing_to/plans.hpp"

namespace quadpips::planning::swing_to {
namespace {

using control::mpc::kIdxForce;
using control::mpc::kIdxJoints;
using control::mpc::kIdxJointVel;
using control::mpc::SrbdModel;
constexpr std::size_t uz(int i) { return static_cast<std::size_t>(i); }

struct Robot {
  control::mpc::testing::RobotSetup setup;
  SrbdModel srbd;
  explicit Robot(const std::string& name) : setup(name), srbd(SrbdModel::build(*setup.model, setup.robot)) {}
};

double step_length(const std::string& robot) { return robot == "go2" ? 0.08 : 0.12; }

const msg::PlanarRegion* region_by_id(const msg::PlanarRegions& r, std::uint32_t id) {
  for (std::uint32_t i = 0; i < r.count; ++i)
    if (r.regions[i].id == id) return &r.regions[i];
  return nullptr;
}

// Signed distance of the ground point g (world) inside the region's polygon (>= 0: inside), and
// its height above the region's plane.
void region_distance(const msg::PlanarRegion& reg, const Eigen::Vector3d& g, double& inside, double& height) {
  const auto& q = reg.world_T_region.rotation;
  const auto& t = reg.world_T_region.translation;
  const Eigen::Matrix3d R = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
  const Eigen::Vector3d l = R.transpose() * (g - Eigen::Vector3d(t[0], t[1], t[2]));
  height = l.z();
  inside = 1e9;
  for (std::size_t i = 0; i < reg.n_vertices; ++i) {
    const auto& a = reg.boundary[i];
    const auto& b = reg.boundary[(i + 1) % reg.n_vertices];
    const Eigen::Vector2d e(b[0] - a[0], b[1] - a[1]);
    const Eigen::Vector2d inward(-e.y(), e.x());  // CCW polygon: left of each edge
    inside = std::min(inside, inward.normalized().dot(Eigen::Vector2d(l.x() - a[0], l.y() - a[1])));
  }
}

struct CheckReport {
  double dynamics = 0, slip = 0, plane = 0, outside = 0, friction = 0, swing_force = 0, joint_limit = 0, joint_rate = 0;
  double worst() const {
    return std::max({dynamics, slip, plane, outside, friction, swing_force, joint_limit, joint_rate});
  }
};

// Every knot of a transition against the model and the plan (independent of the NLP code).
CheckReport check(const SrbdModel& m, const SwingToConfig& cfg, const msg::FootholdPlan& plan, const msg::PlanarRegions& regions,
                  const TransitionResult& r) {
  CheckReport c;
  const msg::Stance& a = plan.stances[r.transition];
  const msg::Stance& b = plan.stances[r.transition + 1];
  const double mu_cone = cfg.friction / std::sqrt(2.0);  // the pyramid lies inside this cone
  for (int k = 0; k <= kKnots; ++k) {
    const StateVector& x = r.x[uz(k)];
    std::array<Eigen::Vector3d, 4> feet;
    m.feet(x, InputVector::Zero(), feet, nullptr);
    if (k < kKnots) {
      StateVector f;
      m.dynamics(x, r.u[uz(k)], f, nullptr, nullptr);
      c.dynamics = std::max(c.dynamics, (r.x[uz(k + 1)] - x - r.dt * f).cwiseAbs().maxCoeff());
    }
    for (int j = 0; j < 12; ++j) {
      c.joint_limit = std::max({c.joint_limit, m.q_min[uz(j)] - x(kIdxJoints + j), x(kIdxJoints + j) - m.q_max[uz(j)]});
      if (k < kKnots) c.joint_rate = std::max(c.joint_rate, std::fabs(r.u[uz(k)](kIdxJointVel + j)) - m.dq_max[uz(j)]);
    }
    for (int i = 0; i < 4; ++i) {
      const bool contact = r.contact[uz(k)][uz(i)];
      const bool moved = (Eigen::Vector3d(a.foot[uz(i)][0], a.foot[uz(i)][1], a.foot[uz(i)][2]) -
                          Eigen::Vector3d(b.foot[uz(i)][0], b.foot[uz(i)][1], b.foot[uz(i)][2])).norm() > 1e-3;
      const bool landed = moved && k > kKnots / 2;
      const msg::PlanarRegion* reg = region_by_id(regions, landed || !moved ? b.region[uz(i)] : a.region[uz(i)]);
      if (k < kKnots) {
        const Eigen::Vector3d F = r.u[uz(k)].segment<3>(kIdxForce + 3 * i);
        if (!contact) {
          c.swing_force = std::max(c.swing_force, F.norm());
        } else {
          const Eigen::Vector3d n = reg != nullptr ? Eigen::Vector3d(reg->normal[0], reg->normal[1], reg->normal[2]) : Eigen::Vector3d::UnitZ();
          const double fn = n.dot(F);
          c.friction = std::max(c.friction, (F - fn * n).norm() - mu_cone * std::sqrt(2.0) * fn);
        }
      }
      if (contact && reg != nullptr) {
        // The foot sphere touches the region's plane inside its polygon.
        const Eigen::Vector3d n(reg->normal[0], reg->normal[1], reg->normal[2]);
        double inside = 0, height = 0;
        region_distance(*reg, feet[uz(i)] - m.foot_radius * n, inside, height);
        c.plane = std::max(c.plane, std::fabs(height));
        c.outside = std::max(c.outside, -inside);
        if (k > 0 && r.contact[uz(k - 1)][uz(i)]) {
          std::array<Eigen::Vector3d, 4> prev;
          m.feet(r.x[uz(k - 1)], InputVector::Zero(), prev, nullptr);
          c.slip = std::max(c.slip, (feet[uz(i)] - prev[uz(i)]).norm());
        }
      }
    }
  }
  return c;
}

struct Case {
  const char* robot;
  bool stones;
};
void PrintTo(const Case& c, std::ostream* os) { *os << c.robot << (c.stones ? " stones" : " flat"); }

class SwingToPlans : public ::testing::TestWithParam<Case> {};

TEST_P(SwingToPlans, EveryKnotSatisfiesTheModelAndTheRegions) {
  const Case cs = GetParam();
  Robot rb(cs.robot);
  const SwingToConfig cfg;
  SwingTrajectoryOptimizer to(rb.srbd, cfg);
  const testing::PlanScene sc = testing::static_walk(rb.srbd, cs.stones, step_length(cs.robot), 5);
  // Chained: each transition starts from the previous one's last state.
  std::vector<TransitionResult> results(sc.plan.count - 1);
  const std::size_t solved = to.solve_plan(sc.plan, 0, *sc.regions, results);
  for (std::size_t i = 0; i + 1 < sc.plan.count; ++i) {
    const TransitionResult* r = &results[i];
    const bool ok = i < solved;
    if (i > solved) break;
    if (i > 0) {
      EXPECT_EQ((r->x[0] - results[i - 1].x[uz(kKnots)]).cwiseAbs().maxCoeff(), 0.0) << "chained";
    }
    std::printf("%s %s transition %zu: %s (%s%s), %d iterations, %.1f ms, cost %.4g, re-check %.2e\n", cs.robot,
                cs.stones ? "stones" : "flat", i, to_string(r->status), r->ipopt_status_name.c_str(),
                r->retried ? ", conservative retry" : "", r->iterations, r->solve_ms, r->cost, r->max_violation);
    ASSERT_TRUE(ok) << r->message;
    // The fast start (small mu_init) solves these plans by itself: a retry means it regressed.
    EXPECT_FALSE(r->retried) << "transition " << i << " needed the conservative retry";
    const CheckReport c = check(rb.srbd, cfg, sc.plan, *sc.regions, *r);
    EXPECT_LT(c.dynamics, 1e-6);
    EXPECT_LT(c.slip, 1e-6);
    EXPECT_LT(c.plane, 1e-6) << "stance feet on their regions' planes";
    EXPECT_LT(c.outside, 1e-6) << "stance feet inside their regions";
    EXPECT_LT(c.friction, 1e-6);
    EXPECT_LT(c.swing_force, 1e-9);
    EXPECT_LT(c.joint_limit, 1e-6);
    EXPECT_LT(c.joint_rate, 1e-6);
    // The swing foot lands where the plan put it (within the region) and clears the ground.
    std::array<Eigen::Vector3d, 4> end;
    rb.srbd.feet(r->x[uz(kKnots)], InputVector::Zero(), end, nullptr);
    const auto& target = sc.plan.stances[i + 1].foot;
    for (int l = 0; l < 4; ++l) {
      const Eigen::Vector3d g = end[uz(l)] - rb.srbd.foot_radius * Eigen::Vector3d::UnitZ();
      EXPECT_LT((g - Eigen::Vector3d(target[uz(l)][0], target[uz(l)][1], target[uz(l)][2])).head<2>().norm(), 0.06) << "leg " << l;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Robots, SwingToPlans,
                         ::testing::Values(Case{"go2", false}, Case{"go2", true}, Case{"anymal_c", false}, Case{"anymal_c", true}),
                         [](const ::testing::TestParamInfo<Case>& i) {
                           return std::string(i.param.robot) + (i.param.stones ? "_stones" : "_flat");
                         });

// ------------------------------------------------------------------ derivatives

class SwingToDerivatives : public ::testing::TestWithParam<const char*> {};

TEST_P(SwingToDerivatives, MatchCentralDifferences) {
  Robot rb(GetParam());
  const SwingToConfig cfg;
  SwingTrajectoryOptimizer to(rb.srbd, cfg);
  const testing::PlanScene sc = testing::static_walk(rb.srbd, true, step_length(GetParam()), 3);
  auto p = std::make_unique<TransitionProblem>();
  SolveStatus st;
  std::string why;
  ASSERT_TRUE(to.setup(sc.plan, 0, *sc.regions, *p, st, why)) << why;
  const TransitionNlp nlp(rb.srbd, cfg, to.terminal_weight(), *p);
  const auto n = uz(nlp.n()), m = uz(nlp.m());
  // A generic point: the guess, perturbed (nonzero momenta, tilted base, forces off the normal).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::vector<double> z(n), lambda(m), g(m), gp(m), gm(m);
  nlp.initial_point(z.data());
  for (std::size_t j = 0; j < n; ++j) z[j] += 0.02 * U(rng) * (1.0 + 0.5 * std::fabs(z[j]));
  for (auto& l : lambda) l = U(rng);
  const double sigma = 0.7;
  // Sparse -> dense.
  std::vector<int> jr(uz(nlp.nnz_jacobian())), jc(jr.size()), hr(uz(nlp.nnz_hessian())), hc(hr.size());
  std::vector<double> jv(jr.size()), hv(hr.size());
  nlp.jacobian_structure(jr.data(), jc.data());
  nlp.jacobian_values(z.data(), jv.data());
  nlp.hessian_structure(hr.data(), hc.data());
  nlp.hessian_values(z.data(), sigma, lambda.data(), hv.data());
  std::vector<double> J(m * n, 0.0), H(n * n, 0.0);
  for (std::size_t e = 0; e < jr.size(); ++e) J[uz(jr[e]) * n + uz(jc[e])] += jv[e];
  for (std::size_t e = 0; e < hr.size(); ++e) {
    ASSERT_GE(hr[e], hc[e]) << "lower triangle";
    H[uz(hr[e]) * n + uz(hc[e])] += hv[e];
    if (hr[e] != hc[e]) H[uz(hc[e]) * n + uz(hr[e])] += hv[e];
  }
  std::vector<double> grad(n), gradp(n), gradm(n);
  nlp.gradient(z.data(), grad.data());
  // Gradient of the Lagrangian sigma f + lambda' g, from the analytic gradient and Jacobian.
  auto lagrangian_gradient = [&](const std::vector<double>& zz, std::vector<double>& out) {
    std::vector<double> gr(n), vals(jr.size());
    nlp.gradient(zz.data(), gr.data());
    nlp.jacobian_values(zz.data(), vals.data());
    for (std::size_t j = 0; j < n; ++j) out[j] = sigma * gr[j];
    for (std::size_t e = 0; e < jr.size(); ++e) out[uz(jc[e])] += lambda[uz(jr[e])] * vals[e];
  };
  double worst_g = 0, worst_j = 0, worst_h = 0;
  const double h = 1e-6;
  std::vector<double> lp(n), lm(n);
  for (std::size_t j = 0; j < n; ++j) {
    std::vector<double> zp = z, zm = z;
    zp[j] += h;
    zm[j] -= h;
    const double fd = (nlp.objective(zp.data()) - nlp.objective(zm.data())) / (2 * h);
    worst_g = std::max(worst_g, std::fabs(fd - grad[j]) / std::max(1.0, std::fabs(fd)));
    nlp.constraints(zp.data(), gp.data());
    nlp.constraints(zm.data(), gm.data());
    for (std::size_t r = 0; r < m; ++r) {
      const double d = (gp[r] - gm[r]) / (2 * h);
      worst_j = std::max(worst_j, std::fabs(d - J[r * n + j]) / std::max(1.0, std::fabs(d)));
    }
    lagrangian_gradient(zp, lp);
    lagrangian_gradient(zm, lm);
    for (std::size_t r = 0; r < n; ++r) {
      const double d = (lp[r] - lm[r]) / (2 * h);
      worst_h = std::max(worst_h, std::fabs(d - H[r * n + j]) / std::max(1.0, std::fabs(d)));
    }
  }
  std::printf("%s: n %zu, m %zu, nnz J %zu, nnz H %zu; worst relative error: gradient %.2e, Jacobian %.2e, Hessian %.2e\n",
              GetParam(), n, m, jr.size(), hr.size(), worst_g, worst_j, worst_h);
  EXPECT_LT(worst_g, 1e-5);
  EXPECT_LT(worst_j, 1e-5);
  EXPECT_LT(worst_h, 1e-5);
}

INSTANTIATE_TEST_SUITE_P(Robots, SwingToDerivatives, ::testing::Values("go2", "anymal_c"));

// ------------------------------------------------------------------ failures are reported

TEST(SwingToFailures, NonConvergedSolveCarriesIpoptStatusAndTransition) {
  Robot rb("go2");
  SwingToConfig cfg;
  cfg.max_iterations = 2;
  SwingTrajectoryOptimizer to(rb.srbd, cfg);
  const testing::PlanScene sc = testing::static_walk(rb.srbd, true, 0.08, 3);
  auto r = std::make_unique<TransitionResult>();
  EXPECT_FALSE(to.solve(sc.plan, 1, *sc.regions, *r));
  EXPECT_EQ(r->status, SolveStatus::kNotConverged);
  EXPECT_EQ(r->ipopt_status_name, "Maximum_Iterations_Exceeded");
  EXPECT_EQ(r->transition, 1u);
  EXPECT_NE(r->message.find("transition 1 -> 2"), std::string::npos) << r->message;
  EXPECT_FALSE(r->ok());
  // The fast start failed, so the conservative start was tried too (and failed as well).
  EXPECT_TRUE(r->retried);
  EXPECT_EQ(r->iterations, 4) << "two attempts of max_iterations = 2";
  EXPECT_NE(r->message.find("conservative retry"), std::string::npos) << r->message;
  // Without the retry: one attempt.
  cfg.conservative_retry = false;
  SwingTrajectoryOptimizer once(rb.srbd, cfg);
  EXPECT_FALSE(once.solve(sc.plan, 1, *sc.regions, *r));
  EXPECT_EQ(r->ipopt_status_name, "Maximum_Iterations_Exceeded");
  EXPECT_FALSE(r->retried);
  EXPECT_EQ(r->iterations, 2);
}

// The same infeasible transition asked again (a standing robot re-planned the same few first
// steps every 100 ms, 4 s of Ipopt each): within repeat_tolerance it fails at once with the first
// result; a start moved beyond it is solved again.
TEST(SwingToFailures, RepeatOfTheLastFailedTransitionFailsAtOnce) {
  Robot rb("go2");
  SwingToConfig cfg;
  cfg.max_iterations = 2;  // every transition fails, quickly
  cfg.repeat_tolerance = 0.01;
  SwingTrajectoryOptimizer to(rb.srbd, cfg);
  const testing::PlanScene sc = testing::static_walk(rb.srbd, true, 0.08, 3);
  auto first = std::make_unique<TransitionResult>();
  auto again = std::make_unique<TransitionResult>();
  ASSERT_FALSE(to.solve(sc.plan, 1, *sc.regions, *first));
  EXPECT_EQ(to.repeated_failures(), 0u);
  EXPECT_GT(first->iterations, 0);
  EXPECT_FALSE(to.solve(sc.plan, 1, *sc.regions, *again));
  EXPECT_EQ(to.repeated_failures(), 1u);
  EXPECT_EQ(again->ipopt_status_name, "Maximum_Iterations_Exceeded");
  EXPECT_EQ(again->iterations, first->iterations);
  EXPECT_EQ(again->solve_ms, 0.0);
  EXPECT_NE(again->message.find("fail at once"), std::string::npos) << again->message;
  // Another transition of the plan is another problem; the first is still remembered (plans
  // that alternate between a few first steps).
  EXPECT_FALSE(to.solve(sc.plan, 0, *sc.regions, *again));
  EXPECT_EQ(to.repeated_failures(), 1u);
  EXPECT_FALSE(to.solve(sc.plan, 1, *sc.regions, *again));
  EXPECT_EQ(to.repeated_failures(), 2u);
  // From a start 2 cm away: solved again; 5 mm away: a repeat.
  TransitionProblem p;
  SolveStatus st = SolveStatus::kNone;
  std::string why;
  ASSERT_TRUE(to.setup(sc.plan, 0, *sc.regions, p, st, why)) << why;
  p.x_init(6) += 0.02;
  EXPECT_FALSE(to.solve(p, *again));
  EXPECT_EQ(to.repeated_failures(), 2u);
  p.x_init(6) += 0.005;
  EXPECT_FALSE(to.solve(p, *again));
  EXPECT_EQ(to.repeated_failures(), 3u);
  // repeat_tolerance 0: every ask is solved.
  cfg.repeat_tolerance = 0.0;
  SwingTrajectoryOptimizer always(rb.srbd, cfg);
  EXPECT_FALSE(always.solve(sc.plan, 1, *sc.regions, *first));
  EXPECT_FALSE(always.solve(sc.plan, 1, *sc.regions, *again));
  EXPECT_EQ(always.repeated_failures(), 0u);
  EXPECT_GT(again->iterations, 0);
}

// A failed solve says which constraint its last iterate breaks most (what made it infeasible):
// worst_violation names the kind, knot, leg and joint, and agrees with max_violation.
TEST(SwingToFailures, WorstViolationNamesTheConstraint) {
  Robot rb("go2");
  SwingToConfig cfg;
  SwingTrajectoryOptimizer to(rb.srbd, cfg);
  const testing::PlanScene sc = testing::static_walk(rb.srbd, true, 0.08, 3);
  auto p = std::make_unique<TransitionProblem>();
  SolveStatus st = SolveStatus::kNone;
  std::string why;
  ASSERT_TRUE(to.setup(sc.plan, 0, *sc.regions, *p, st, why)) << why;
  auto solved = std::make_unique<TransitionResult>();
  ASSERT_TRUE(to.solve(*p, *solved)) << solved->message;
  auto x = solved->x;
  auto u = solved->u;
  ASSERT_LE(worst_violation(rb.srbd, cfg, *p, x, u).value, cfg.accept_violation);
  // A joint-limit margin 0.1 rad wider than the solution's least slack to a limit (knots after
  // the first): the joint and knot of that least slack break it by 0.1 rad.
  double slack = INFINITY;
  int slack_knot = -1, slack_joint = -1;
  bool upper = false;
  for (int k = 1; k <= kKnots; ++k) {
    for (int j = 0; j < 12; ++j) {
      const double q = x[uz(k)](kIdxJoints + j);
      for (const bool up : {false, true}) {
        const double d = up ? rb.srbd.q_max[uz(j)] - q : q - rb.srbd.q_min[uz(j)];
        if (d < slack) {
          slack = d;
          slack_knot = k;
          slack_joint = j;
          upper = up;
        }
      }
    }
  }
  SwingToConfig wide = cfg;
  wide.joint_limit_margin = slack + 0.1;
  ConstraintViolation w = worst_violation(rb.srbd, wide, *p, x, u);
  EXPECT_STREQ(w.what, upper ? "upper joint limit" : "lower joint limit");
  EXPECT_EQ(w.knot, slack_knot);
  EXPECT_EQ(w.joint, slack_joint);
  EXPECT_EQ(w.leg, slack_joint / 3);
  EXPECT_NEAR(w.value, 0.1, 1e-9);
  EXPECT_NEAR(w.value, max_violation(rb.srbd, wide, *p, x, u), 0.0);
  // A joint rate far beyond its bound at knot 3, the state left alone: that rate is the worst.
  x = solved->x;
  u = solved->u;
  u[3](kIdxJointVel + 2) = 10.0 * rb.srbd.dq_max[2];
  w = worst_violation(rb.srbd, cfg, *p, x, u);
  EXPECT_STREQ(w.what, "joint rate");
  EXPECT_EQ(w.knot, 3);
  EXPECT_EQ(w.joint, 2);
  EXPECT_EQ(w.leg, 0);
  EXPECT_NEAR(w.value, (10.0 - cfg.joint_rate_fraction) * rb.srbd.dq_max[2], 1e-9);
  EXPECT_NE(to_string(w).find("joint rate of joint 2 at knot 3"), std::string::npos) << to_string(w);
  // Forces on a swinging foot.
  x = solved->x;
  u = solved->u;
  std::size_t swing_leg = 0;
  while (swing_leg < 4 && !p->swing[swing_leg]) ++swing_leg;
  ASSERT_LT(swing_leg, 4u);
  const int mid = (p->liftoff_knot + p->touchdown_knot) / 2;
  u[static_cast<std::size_t>(mid)](kIdxForce + 3 * static_cast<int>(swing_leg) + 2) = 1e4;
  w = worst_violation(rb.srbd, cfg, *p, x, u);
  EXPECT_STREQ(w.what, "force on a swing foot");
  EXPECT_EQ(w.knot, mid);
  EXPECT_EQ(w.leg, static_cast<int>(swing_leg));
  EXPECT_EQ(w.joint, -1);
  // A NaN anywhere (here a force of a stance foot) is an infinite violation, never a pass.
  x = solved->x;
  u = solved->u;
  u[5](kIdxForce + 3 * static_cast<int>((swing_leg + 1) % 4)) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(std::isinf(max_violation(rb.srbd, cfg, *p, x, u)));
  // Nothing violated: said so.
  EXPECT_EQ(to_string(ConstraintViolation{}), "no constraint violated");
}

TEST(SwingToFailures, UnreachableStanceAndBadInputAreRefusedBeforeSolving) {
  Robot rb("go2");
  SwingTrajectoryOptimizer to(rb.srbd, SwingToConfig{});
  testing::PlanScene sc = testing::static_walk(rb.srbd, false, 0.08, 3);
  auto r = std::make_unique<TransitionResult>();
  // A touchdown 0.6 m ahead of the torso: no torso sample reaches it.
  msg::FootholdPlan far = sc.plan;
  far.stances[1].foot[2][0] += 0.6;
  EXPECT_FALSE(to.solve(far, 0, *sc.regions, *r));
  EXPECT_EQ(r->status, SolveStatus::kInfeasibleStance) << r->message;
  EXPECT_NE(r->message.find("transition 0 -> 1"), std::string::npos) << r->message;
  // The last stance starts no transition.
  EXPECT_FALSE(to.solve(sc.plan, 2, *sc.regions, *r));
  EXPECT_EQ(r->status, SolveStatus::kBadInput);
  // A region id the regions do not hold.
  msg::FootholdPlan bad = sc.plan;
  bad.stances[1].region[2] = 4242;
  EXPECT_FALSE(to.solve(bad, 0, *sc.regions, *r));
  EXPECT_EQ(r->status, SolveStatus::kBadInput);
  EXPECT_NE(r->message.find("region id"), std::string::npos) << r->message;
}

// A moving start state (the measured one, as the stack passes it) puts the spline guess off by
// about its velocity: the fast start then uses the adaptive barrier and still converges by itself.
TEST(SwingToStart, MovingStartConvergesWithoutTheRetry) {
  Robot rb("go2");
  SwingTrajectoryOptimizer to(rb.srbd, SwingToConfig{});
  const testing::PlanScene sc = testing::static_walk(rb.srbd, true, 0.08, 3);
  auto p = std::make_unique<TransitionProblem>();
  SolveStatus st;
  std::string why;
  ASSERT_TRUE(to.setup(sc.plan, 0, *sc.regions, *p, st, why)) << why;
  StateVector x0 = p->x_init;
  x0(0) = 0.3;    // v_G (m/s)
  x0(1) = -0.15;
  x0(3) = 0.06;   // k / m
  x0(5) = -0.09;
  auto r = std::make_unique<TransitionResult>();
  ASSERT_TRUE(to.solve(sc.plan, 0, *sc.regions, *r, &x0)) << r->message;
  std::printf("moving start: %d iterations, %.1f ms, re-check %.2e\n", r->iterations, r->solve_ms, r->max_violation);
  EXPECT_FALSE(r->retried);
  EXPECT_LT(r->iterations, 30);
  EXPECT_LE(r->max_violation, 1e-7);
  EXPECT_EQ((r->x[0] - x0).cwiseAbs().maxCoeff(), 0.0);
}

// support_line: on two diagonal feet the base's target is pulled onto the line through them,
// fully mid-swing, not at all at lift-off and touchdown; 0 leaves the smoothstep path (ANYmal C
// on a 0.35 m trot step: that path passes about 5 cm beside the line mid-swing).
TEST(SwingToSupportLine, MidSwingTargetLiesOnTheStanceDiagonal) {
  Robot rb("anymal_c");
  const testing::PlanScene sc = testing::trot_step(rb.srbd, 0.35);
  const msg::Stance& a = sc.plan.stances[0];
  const Eigen::Vector2d rf(a.foot[1][0], a.foot[1][1]), lh(a.foot[2][0], a.foot[2][1]);
  const Eigen::Vector2d dir = (lh - rf).normalized();
  auto off_line = [&](const StateVector& x) {
    const Eigen::Vector2d rel = Eigen::Vector2d(x(control::mpc::kIdxPos), x(control::mpc::kIdxPos + 1)) - rf;
    return (rel - rel.dot(dir) * dir).norm();
  };
  std::array<std::unique_ptr<TransitionProblem>, 2> p;
  for (int i = 0; i < 2; ++i) {
    SwingToConfig cfg = load_swing_to_config(control::mpc::testing::source_path("config/planning.yaml"), "anymal_c");
    cfg.support_line = i == 0 ? 0.0 : 1.0;
    SwingTrajectoryOptimizer to(rb.srbd, cfg);
    p[uz(i)] = std::make_unique<TransitionProblem>();
    SolveStatus st;
    std::string why;
    ASSERT_TRUE(to.setup(sc.plan, 0, *sc.regions, *p[uz(i)], st, why)) << why;
  }
  const int mid = (p[0]->liftoff_knot + p[0]->touchdown_knot) / 2;
  EXPECT_GT(off_line(p[0]->x_des[uz(mid)]), 0.03);
  EXPECT_LT(off_line(p[1]->x_des[uz(mid)]), 1e-3);  // the knot nearest mid-swing: sin ~ 1
  for (const int k : {0, p[0]->liftoff_knot, p[0]->touchdown_knot, kKnots}) {  // the base pose
    EXPECT_NEAR((p[1]->x_des[uz(k)] - p[0]->x_des[uz(k)]).segment<6>(control::mpc::kIdxPos).norm(), 0.0, 1e-12) << "knot " << k;
  }
}

TEST(SwingToSplines, SwingSplineIsAtRestAtItsEndsAndApex) {
  const Eigen::Vector3d a(0, 0, 0.02), b(0.1, 0.02, 0.05);
  EXPECT_LT((swing_spline(a, b, 0.08, 0.0) - a).norm(), 1e-12);
  EXPECT_LT((swing_spline(a, b, 0.08, 1.0) - b).norm(), 1e-12);
  EXPECT_NEAR(swing_spline(a, b, 0.08, 0.5).z(), 0.13, 1e-12);
  const double e = 1e-6;
  EXPECT_LT((swing_spline(a, b, 0.08, e) - a).norm() / e, 1e-4);
  EXPECT_LT((swing_spline(a, b, 0.08, 1.0) - swing_spline(a, b, 0.08, 1.0 - e)).norm() / e, 1e-4);
}

TEST(SwingToTerminal, TerminalWeightIsTheRiccatiFixedPoint) {
  Robot rb("go2");
  SwingToConfig cfg;
  SwingTrajectoryOptimizer to(rb.srbd, cfg);
  const StateMatrix& P = to.terminal_weight();
  // Symmetric positive definite and at least the stage weight.
  EXPECT_LT((P - P.transpose()).norm(), 1e-9 * P.norm());
  Eigen::SelfAdjointEigenSolver<StateMatrix> es(P);
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
  for (int j = 0; j < kNx; ++j) EXPECT_GE(P(j, j), cfg.horizon / kKnots * cfg.Q[uz(j)] * (1 - 1e-9));
}

// One feasibility model: the foothold planner with the TO's StanceKinematics proposes only
// stances the TO's own setup accepts. A checkerboard of tiles 0.18 m up and down (inside ANYmal
// C's superquadric, whose c is 0.2 m) offers stances the superquadric admits and the IK does not.
TEST(StanceKinematics, PlannerWithTheTosKinematicsPlansOnlyReachableStances) {
  Robot r("anymal_c");
  SwingToConfig cfg;
  SwingTrajectoryOptimizer to(r.srbd, cfg);
  auto regions = std::make_unique<msg::PlanarRegions>();
  msg::Stance start;
  const double half_l = 0.396, half_w = 0.301;
  for (int i = 0; i < 18; ++i) {
    for (int j = 0; j < 8; ++j) {
      const double x = -0.6 + 0.15 * i, y = -0.525 + 0.15 * j;
      // The start stance's tiles at height 0.
      bool under_foot = false;
      for (int leg = 0; leg < 4; ++leg) {
        const double fx = (leg < 2 ? 1 : -1) * half_l, fy = (leg % 2 == 0 ? 1 : -1) * half_w;
        under_foot = under_foot || (std::abs(fx - x) < 0.075 && std::abs(fy - y) < 0.075);
      }
      msg::PlanarRegion& g = regions->regions[regions->count];
      g = msg::PlanarRegion{};
      g.id = 100 + regions->count;
      g.world_T_region.rotation = {1, 0, 0, 0};
      g.world_T_region.translation = {x, y, under_foot ? 0.0 : ((i + j) % 2 == 0 ? 0.18 : -0.18)};
      g.normal = {0, 0, 1};
      g.n_vertices = 4;
      g.boundary[0] = {-0.075, -0.075};
      g.boundary[1] = {0.075, -0.075};
      g.boundary[2] = {0.075, 0.075};
      g.boundary[3] = {-0.075, 0.075};
      g.area = 0.0225;
      g.label = msg::Steppability::kSteppable;
      ++regions->count;
    }
  }
  for (int leg = 0; leg < 4; ++leg) {
    const double fx = (leg < 2 ? 1 : -1) * half_l, fy = (leg % 2 == 0 ? 1 : -1) * half_w;
    double best = 1e9;
    for (std::uint32_t k = 0; k < regions->count; ++k) {
      const auto& t = regions->regions[k].world_T_region.translation;
      const double d = std::hypot(t[0] - fx, t[1] - fy);
      if (d < best) {
        best = d;
        start.foot[uz(leg)] = t;
        start.region[uz(leg)] = regions->regions[k].id;
      }
    }
    start.in_contact[uz(leg)] = true;
  }
  FootholdSearchParams p = FootholdSearchParams::load(control::mpc::testing::source_path("config/planning.yaml"), "anymal_c");
  p.max_time_ms = 0;
  p.stance_cost = p.yaw_cost = p.sync_cost = 0.0;  // the paper's weight: feasibility alone decides
  FootholdRequest req;
  req.start = start;
  req.local_goal.translation = {1.2, 0.0, 0.578};
  req.local_goal.rotation = {1, 0, 0, 0};
  for (const bool shared : {false, true}) {
    FootholdSearch search(p);
    if (shared) search.set_feasibility(&to.kinematics());
    msg::FootholdPlan plan;
    search.plan(*regions, req, plan);
    ASSERT_GE(plan.count, 3u) << shared;
    int refused = 0;
    for (std::uint32_t i = 0; i + 1 < plan.count; ++i) {
      TransitionProblem tp;
      SolveStatus status;
      std::string why;
      if (!to.setup(plan, i, *regions, tp, status, why)) {
        EXPECT_EQ(status, SolveStatus::kInfeasibleStance) << why;
        ++refused;
      }
    }
    std::printf("%s: %u stances, %d refused by the TO's setup, %llu rejected by the shared check\n",
                shared ? "shared model" : "superquadrics alone", plan.count, refused,
                static_cast<unsigned long long>(search.stats().rejected_kinematics));
    if (shared) {
      EXPECT_EQ(refused, 0);
      EXPECT_GT(search.stats().rejected_kinematics, 0u);
    } else {
      EXPECT_GT(refused, 0) << "the scene must hold stances the superquadric admits and the IK does not";
    }
  }
}

}  // namespace
}  // namespace quadpips::planning::swing_to

namespace quadpips::planning::swing_to {
namespace {

// planning.yaml's robots.<robot>.swing_to: the friction coefficient the TO plans with, and a bad
// value named by its key.
TEST(SwingToConfigFile, FrictionIsReadAndCheckedForRange) {
  const std::string path = ::testing::TempDir() + "swing_to_config_test.yaml";
  const auto load = [&](const std::string& value) {
    std::ofstream(path) << "robots:\n  go2:\n    swing_to:\n      friction: " << value << "\n";
    return load_swing_to_config(path, "go2");
  };
  EXPECT_DOUBLE_EQ(load("0.3").friction, 0.3);
  EXPECT_DOUBLE_EQ(load_swing_to_config(control::mpc::testing::source_path("config/planning.yaml"), "anymal_c").friction,
                   SwingToConfig{}.friction)
      << "the shipped file keeps the default";
  try {
    (void)load("5");
    FAIL() << "friction 5 accepted";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("robots.go2.swing_to.friction"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace quadpips::planning::swing_to
