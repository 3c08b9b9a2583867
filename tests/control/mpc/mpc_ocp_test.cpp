// The centroidal OCP's pieces against finite differences (leg kinematics, SRBD dynamics, the
// constraint and cost derivatives), the blind footholds, the SQP against Ipopt on a trot instance
// of each robot, and allocation-free MPC steps.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdio>
#include <random>

#include "common/testing/alloc_counter.hpp"
#include "control/mpc/blind_footholds.hpp"
#include "control/mpc/mpc.hpp"
#include "tests/control/mpc/mpc_fixture.hpp"
#include "tests/control/mpc/mpc_ipopt.hpp"

namespace quadpips::control::mpc {
namespace {

using testing::RobotSetup;
using testing::TrotInstance;

constexpr std::size_t uz(int i) { return static_cast<std::size_t>(i); }

// A state and input near the nominal stance, perturbed.
void random_point(const SrbdModel& m, std::mt19937& rng, StateVector& x, InputVector& u) {
  std::normal_distribution<double> n(0.0, 1.0);
  x.setZero();
  for (int i = 0; i < 3; ++i) {
    x(kIdxVcom + i) = 0.5 * n(rng);
    x(kIdxMom + i) = 0.2 * n(rng);
    x(kIdxPos + i) = 0.3 * n(rng);
    x(kIdxEuler + i) = 0.3 * n(rng);
  }
  x(kIdxEuler) += 2.0;  // any yaw
  for (int j = 0; j < 12; ++j) x(kIdxJoints + j) = m.nominal_joints[uz(j)] + 0.2 * n(rng);
  for (int j = 0; j < 24; ++j) u(j) = n(rng);
  for (int i = 0; i < kLegs; ++i) u(kIdxForce + 3 * i + 2) = m.mass * 9.81 / 4.0 * (1.0 + 0.2 * n(rng));
}

class OcpOnRobot : public ::testing::TestWithParam<const char*> {};

TEST_P(OcpOnRobot, LegKinematicsMatchTheDescriptionAndTheirDerivatives) {
  RobotSetup s(GetParam());
  const SrbdModel m = SrbdModel::build(*s.model, s.robot);
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 0.3);
  for (int trial = 0; trial < 20; ++trial) {
    std::array<double, msg::kJoints> q = s.robot.nominal_joints;
    for (auto& v : q) v += n(rng);
    const auto feet = s.robot.foot_positions(q);
    for (int i = 0; i < kLegs; ++i) {
      const Eigen::Vector3d ql(q[uz(3 * i)], q[uz(3 * i + 1)], q[uz(3 * i + 2)]);
      LegKinematics k;
      leg_kinematics(m.legs[uz(i)], ql, k);
      EXPECT_LT((k.foot - feet[uz(i)]).norm(), 1e-12);
      const Eigen::Vector3d qd(n(rng), n(rng), n(rng));
      Eigen::Matrix3d Jfd, Hfd;
      const double h = 1e-6;
      for (int c = 0; c < 3; ++c) {
        LegKinematics kp, km;
        Eigen::Vector3d qp = ql, qm = ql;
        qp(c) += h;
        qm(c) -= h;
        leg_kinematics(m.legs[uz(i)], qp, kp);
        leg_kinematics(m.legs[uz(i)], qm, km);
        Jfd.col(c) = (kp.foot - km.foot) / (2 * h);
        Hfd.col(c) = (kp.jacobian * qd - km.jacobian * qd) / (2 * h);
      }
      EXPECT_LT((k.jacobian - Jfd).norm(), 1e-8);
      EXPECT_LT((leg_jacobian_derivative(k, qd) - Hfd).norm(), 1e-7);
      // Inverse kinematics recovers the angles from the foot.
      Eigen::Vector3d guess(m.nominal_joints[uz(3 * i)], m.nominal_joints[uz(3 * i + 1)], m.nominal_joints[uz(3 * i + 2)]);
      Eigen::Vector3d lo = Eigen::Vector3d::Constant(-10), hi = Eigen::Vector3d::Constant(10);
      EXPECT_LT(leg_inverse_kinematics(m.legs[uz(i)], k.foot, lo, hi, guess), 1e-6);
    }
  }
}

TEST_P(OcpOnRobot, SingleRigidBodyMatchesTheRigidBodyModel) {
  RobotSetup s(GetParam());
  const SrbdModel m = SrbdModel::build(*s.model, s.robot);
  // At the nominal posture the SRBD momentum equals the full model's centroidal momentum.
  msg::BaseState st = s.standing();
  const Eigen::Quaterniond qb(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()) *
                              Eigen::AngleAxisd(-0.1, Eigen::Vector3d::UnitX()));
  st.world_T_base.rotation = {qb.w(), qb.x(), qb.y(), qb.z()};
  st.linear_velocity = {0.3, -0.2, 0.1};
  st.angular_velocity = {0.4, -0.5, 0.6};
  const StateVector x = m.state_from(st, 0.0);
  model::ConfigVector q;
  model::VelocityVector v;
  control::state_to_model(st, q, v);
  auto d = std::make_unique<model::ModelData>();
  s.model->update_kinematics(q, v, *d);
  s.model->compute_mass_matrix(*d);
  const model::Vector6 h = d->centroidal_matrix * v;
  EXPECT_LT((x.segment<3>(kIdxVcom) * m.mass - h.head<3>()).norm(), 1e-9);
  EXPECT_LT((x.segment<3>(kIdxMom) * m.mass - h.tail<3>()).norm(), 1e-9);
  EXPECT_NEAR(x(kIdxEuler), 0.7, 1e-12);
  EXPECT_NEAR(x(kIdxEuler + 1), 0.2, 1e-12);
  EXPECT_NEAR(x(kIdxEuler + 2), -0.1, 1e-12);
  Eigen::Vector3d vb, wb;
  m.base_twist(x, vb, wb);
  EXPECT_LT((vb - Eigen::Vector3d(0.3, -0.2, 0.1)).norm(), 1e-12);
  EXPECT_LT((wb - qb * Eigen::Vector3d(0.4, -0.5, 0.6)).norm(), 1e-12);
  // Euler rates: integrating f for a short time moves the orientation by the angular velocity.
  InputVector u = InputVector::Zero();
  StateVector f;
  m.dynamics(x, u, f, nullptr, nullptr);
  const double h_t = 1e-6;
  const Eigen::Matrix3d R0 = rotation_zyx(x.segment<3>(kIdxEuler));
  const Eigen::Matrix3d R1 = rotation_zyx(x.segment<3>(kIdxEuler) + h_t * f.segment<3>(kIdxEuler));
  const Eigen::AngleAxisd dR(R1 * R0.transpose());
  EXPECT_LT((dR.angle() * dR.axis() / h_t - wb).norm(), 1e-5);
  EXPECT_LT((f.segment<3>(kIdxPos) - vb).norm(), 1e-12);
}

TEST_P(OcpOnRobot, DynamicsJacobiansMatchFiniteDifferences) {
  RobotSetup s(GetParam());
  const SrbdModel m = SrbdModel::build(*s.model, s.robot);
  std::mt19937 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    StateVector x;
    InputVector u;
    random_point(m, rng, x, u);
    StateVector f;
    StateMatrix A;
    StateInputMatrix B;
    m.dynamics(x, u, f, &A, &B);
    const double h = 1e-6;
    for (int c = 0; c < kNx; ++c) {
      StateVector xp = x, xm = x, fp, fm;
      xp(c) += h;
      xm(c) -= h;
      m.dynamics(xp, u, fp, nullptr, nullptr);
      m.dynamics(xm, u, fm, nullptr, nullptr);
      EXPECT_LT((A.col(c) - (fp - fm) / (2 * h)).norm(), 1e-6 * (1.0 + A.col(c).norm())) << "state column " << c;
    }
    for (int c = 0; c < kNu; ++c) {
      InputVector up = u, um = u;
      StateVector fp, fm;
      up(c) += h;
      um(c) -= h;
      m.dynamics(x, up, fp, nullptr, nullptr);
      m.dynamics(x, um, fm, nullptr, nullptr);
      EXPECT_LT((B.col(c) - (fp - fm) / (2 * h)).norm(), 1e-6 * (1.0 + B.col(c).norm())) << "input column " << c;
    }
  }
}

// Stage k of a trot instance: dynamics, equality and cost derivatives against differences.
TEST_P(OcpOnRobot, StageDerivativesMatchFiniteDifferences) {
  MpcConfig cfg;
  cfg.weights.foothold = 80.0;
  TrotInstance inst(GetParam(), 0.4, cfg);
  CentroidalOcp& ocp = inst.mpc->ocp();
  const SrbdModel& m = ocp.model();
  std::mt19937 rng(7);
  // Give some knots touchdown half-spaces and footholds so that the region barrier and the
  // foothold term are exercised.
  for (int k : {5, 20, 40, ocp.knots()}) {
    auto& kd = ocp.data()[uz(k)];
    for (int i = 0; i < kLegs; ++i) {
      kd.halfspaces[uz(i)] = 2;
      kd.halfspace[uz(i)][0] = Eigen::Vector4d(0.6, 0.8, 0.0, 0.3);
      kd.halfspace[uz(i)][1] = Eigen::Vector4d(-1.0, 0.0, 0.0, 0.5);
      kd.has_foothold[uz(i)] = true;
      kd.foothold[uz(i)] = Eigen::Vector3d(0.3 - 0.2 * i, 0.1 * i - 0.15, 0.02);
    }
  }
  for (int k : {0, 5, 12, 20, 33, 40, ocp.knots() - 1}) {
    StateVector x;
    InputVector u;
    random_point(m, rng, x, u);
    x(kIdxEuler) -= 2.0;
    KnotLinearisation lin;
    StateVector next;
    EqVector g;
    const double cost = ocp.stage(k, x, u, next, g, &lin);
    EXPECT_EQ(g.size(), ocp.equalities(k));
    const double h = 1e-6;
    for (int c = 0; c < kNx + kNu; ++c) {
      StateVector xp = x, xm = x;
      InputVector up = u, um = u;
      if (c < kNx) {
        xp(c) += h;
        xm(c) -= h;
      } else {
        up(c - kNx) += h;
        um(c - kNx) -= h;
      }
      StateVector np, nm;
      EqVector gp, gm;
      const double cp = ocp.stage(k, xp, up, np, gp, nullptr);
      const double cm = ocp.stage(k, xm, um, nm, gm, nullptr);
      const StateVector dn = (np - nm) / (2 * h);
      const EqVector dg = (gp - gm) / (2 * h);
      const double dc = (cp - cm) / (2 * h);
      if (c < kNx) {
        EXPECT_LT((lin.A.col(c) - dn).norm(), 1e-6 * (1 + dn.norm())) << "k " << k << " A col " << c;
        EXPECT_LT((lin.C.col(c) - dg).norm(), 1e-6 * (1 + dg.norm())) << "k " << k << " C col " << c;
        EXPECT_NEAR(lin.qx(c), dc, 1e-5 * (1 + std::fabs(dc))) << "k " << k << " qx " << c;
      } else {
        EXPECT_LT((lin.B.col(c - kNx) - dn).norm(), 1e-6 * (1 + dn.norm())) << "k " << k << " B col " << c - kNx;
        EXPECT_LT((lin.D.col(c - kNx) - dg).norm(), 1e-6 * (1 + dg.norm())) << "k " << k << " D col " << c - kNx;
        EXPECT_NEAR(lin.ru(c - kNx), dc, 1e-5 * (1 + std::fabs(dc))) << "k " << k << " ru " << c - kNx;
      }
    }
    EXPECT_NEAR(lin.cost, cost, 1e-12);
    // Gauss-Newton Hessians are symmetric positive semidefinite.
    Eigen::Matrix<double, 48, 48> H;
    H << lin.Qxx, lin.Pux.transpose(), lin.Pux, lin.Ruu;
    EXPECT_LT((H - H.transpose()).norm(), 1e-9);
    using Mat48 = Eigen::Matrix<double, 48, 48>;
    const double min_eig = Eigen::SelfAdjointEigenSolver<Mat48>(H).eigenvalues().minCoeff();
    EXPECT_GT(min_eig, -1e-9);
  }
  // The terminal cost's gradient.
  StateVector x;
  InputVector u;
  random_point(m, rng, x, u);
  StateVector grad;
  StateMatrix hess;
  ocp.terminal(x, &grad, &hess);
  for (int c = 0; c < kNx; ++c) {
    StateVector xp = x, xm = x;
    xp(c) += 1e-6;
    xm(c) -= 1e-6;
    const double d = (ocp.terminal(xp, nullptr, nullptr) - ocp.terminal(xm, nullptr, nullptr)) / 2e-6;
    EXPECT_NEAR(grad(c), d, 1e-5 * (1 + std::fabs(d)));
  }
}

// The foothold term (OcpWeights::foothold) brings the planned touchdowns onto their footholds:
// the feet of x*, u* at the first stance knot after each swing of the horizon lie nearer the
// planned footholds with it than without it.
TEST_P(OcpOnRobot, FootholdTermLandsTheSolutionsSwingsOnTheirFootholds) {
  const auto touchdown_error = [&](double weight) {
    MpcConfig cfg;
    cfg.weights.foothold = weight;
    TrotInstance inst(GetParam(), 0.6, cfg);
    inst.mpc->step(inst.state, inst.gait);
    const CentroidalOcp& ocp = inst.mpc->ocp();
    const auto& x = inst.mpc->solver().x();
    const auto& u = inst.mpc->solver().u();
    double sum = 0.0;
    int n = 0;
    for (int k = 1; k < ocp.knots(); ++k) {
      const KnotData& kd = ocp.data()[uz(k)];
      const KnotData& before = ocp.data()[uz(k - 1)];
      std::array<Eigen::Vector3d, kLegs> feet;
      ocp.model().feet(x[uz(k)], u[uz(k)], feet, nullptr);
      for (int i = 0; i < kLegs; ++i) {
        if (!kd.contact[uz(i)] || before.contact[uz(i)] || !kd.has_foothold[uz(i)]) continue;  // touchdown knots
        sum += (feet[uz(i)] - kd.foothold[uz(i)]).head<2>().norm();
        ++n;
      }
    }
    EXPECT_GE(n, 4) << "the horizon holds a touchdown of every leg";
    return sum / std::max(n, 1);
  };
  const double off = touchdown_error(0.0), on = touchdown_error(5000.0);
  EXPECT_LT(on, 0.25 * off) << "mean touchdown distance from the footholds, on " << on << " m, off " << off << " m";
}

// The SQP run to convergence and Ipopt on the same discretised problem reach the same optimum.
TEST_P(OcpOnRobot, SqpMatchesIpoptOnATrotInstance) {
  TrotInstance inst(GetParam(), std::string(GetParam()) == "go2" ? 0.5 : 0.6);
  const CentroidalOcp& ocp = inst.mpc->ocp();
  SqpSettings settings;
  SqpSolver sqp(ocp, settings);
  // Both start from the reference (x_0 measured).
  for (int k = 0; k <= ocp.knots(); ++k) sqp.x()[uz(k)] = ocp.data()[uz(k)].x_ref;
  for (int k = 0; k < ocp.knots(); ++k) sqp.u()[uz(k)] = ocp.data()[uz(k)].u_ref;
  sqp.x()[0] = inst.mpc->measured_state();
  const std::vector<StateVector> x_init = sqp.x();
  const std::vector<InputVector> u_init = sqp.u();
  const SqpReport& rep = sqp.solve(inst.mpc->measured_state(), 200);
  std::printf("%s SQP: %d iterations, cost %.10g, violation %.3g, converged %d\n", GetParam(), rep.iterations, rep.cost,
              rep.violation, rep.converged ? 1 : 0);
  EXPECT_TRUE(rep.converged);
  EXPECT_LT(rep.violation, 1e-8);

  oracle::IpoptOcpOptions opt;
  const oracle::IpoptOcpResult ip = oracle::solve_ocp_with_ipopt(ocp, inst.mpc->measured_state(), x_init, u_init, opt);
  std::printf("%s Ipopt: status %d, %d iterations, cost %.10g, violation %.3g\n", GetParam(), ip.status, ip.iterations,
              ip.cost, ip.violation);
  ASSERT_TRUE(ip.solved);
  const CentroidalOcp::Evaluation e = ocp.evaluate(inst.mpc->measured_state(), sqp.x(), sqp.u());
  EXPECT_NEAR(e.cost, rep.cost, 1e-9 * std::fabs(rep.cost));
  EXPECT_LT(std::fabs(rep.cost - ip.cost) / std::fabs(ip.cost), 1e-4) << "SQP " << rep.cost << " Ipopt " << ip.cost;
  // The two solutions are close as well (the problem is locally strictly convex).
  double dx = 0;
  for (int k = 0; k <= ocp.knots(); ++k) dx = std::max(dx, (sqp.x()[uz(k)] - ip.x[uz(k)]).lpNorm<Eigen::Infinity>());
  std::printf("%s max |x_sqp - x_ipopt| %.3g\n", GetParam(), dx);
  EXPECT_LT(dx, 1e-2);
}

TEST_P(OcpOnRobot, MpcStepsDoNotAllocate) {
  TrotInstance inst(GetParam(), 0.5);
  CentroidalMpc& mpc = *inst.mpc;
  msg::BaseState st = inst.state;
  WbcReference ref;
  for (int i = 0; i < 3; ++i) {
    st.t_sample = from_seconds(0.01 * i);
    mpc.step(st, inst.gait);
  }
  quadpips::testing::AllocationCounter c;
  for (int i = 3; i < 23; ++i) {
    st.t_sample = from_seconds(0.01 * i);
    mpc.step(st, inst.gait);
    for (int j = 0; j < 10; ++j) mpc.wbc_reference(0.01 * i + 0.001 * j, ref);
  }
  EXPECT_EQ(c.count(), 0u) << "heap allocations in 20 MPC iterations";
  EXPECT_GT(mpc.report().iterations, 0);
}

TEST_P(OcpOnRobot, OneIterationPerTickTracksTheConvergedSolution) {
  // Warm-started single iterations on a fixed instance approach the converged cost.
  TrotInstance inst(GetParam(), 0.5);
  CentroidalMpc& mpc = *inst.mpc;
  const msg::BaseState st = inst.state;
  mpc.step(st, inst.gait);
  double last = 0;
  for (int i = 0; i < 30; ++i) last = mpc.step(st, inst.gait).valid ? mpc.report().cost : 0.0;
  SqpSolver ref(mpc.ocp(), SqpSettings{});
  ref.x() = mpc.solver().x();
  ref.u() = mpc.solver().u();
  const double best = ref.solve(mpc.measured_state(), 200).cost;
  EXPECT_LT(std::fabs(last - best) / std::fabs(best), 1e-3) << last << " vs " << best;
  // The published solution starts at the measured state and has the contact schedule.
  const msg::MpcSolution& s = mpc.solution();
  EXPECT_TRUE(s.valid);
  EXPECT_EQ(s.count, static_cast<std::uint32_t>(mpc.ocp().knots() + 1));
  for (int j = 0; j < kNx; ++j) EXPECT_NEAR(s.x[0][uz(j)], mpc.measured_state()(j), 1e-6);
}

INSTANTIATE_TEST_SUITE_P(Robots, OcpOnRobot, ::testing::Values("go2", "anymal_c"));

// ------------------------------------------------------------------ blind footholds

msg::PlanarRegion rect_region(double cx, double cy, double cz, double sx, double sy, double pitch = 0.0) {
  msg::PlanarRegion r;
  const Eigen::Quaterniond q(Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()));
  r.world_T_region.rotation = {q.w(), q.x(), q.y(), q.z()};
  r.world_T_region.translation = {cx, cy, cz};
  const Eigen::Vector3d n = q * Eigen::Vector3d::UnitZ();
  r.normal = {n.x(), n.y(), n.z()};
  r.n_vertices = 4;
  r.boundary[0] = {-sx / 2, -sy / 2};
  r.boundary[1] = {sx / 2, -sy / 2};
  r.boundary[2] = {sx / 2, sy / 2};
  r.boundary[3] = {-sx / 2, sy / 2};
  r.label = msg::Steppability::kSteppable;
  return r;
}

TEST(BlindFootholds, RaibertLandsUnderTheHipAtMidStancePlusTheCaptureTerm) {
  BlindFootholdConfig cfg;
  const Eigen::Vector2d p = raibert_foothold(Eigen::Vector2d(1.0, 2.0), M_PI / 2, Eigen::Vector2d(0.2, 0.1),
                                             Eigen::Vector2d::Zero(), 0.3, 9.81, cfg);
  EXPECT_NEAR(p.x(), 1.0 - 0.1, 1e-12);
  EXPECT_NEAR(p.y(), 2.0 + 0.2, 1e-12);
  const Eigen::Vector2d q = raibert_foothold(Eigen::Vector2d::Zero(), 0.0, Eigen::Vector2d::Zero(), Eigen::Vector2d(0.1, -1.0),
                                             0.3, 9.81, cfg);
  EXPECT_NEAR(q.x(), 0.1 * std::sqrt(0.3 / 9.81), 1e-12);
  EXPECT_NEAR(q.y(), -cfg.max_feedback, 1e-12) << "clamped";
}

TEST(BlindFootholds, ClosestPointInAShrunkPolygon) {
  const msg::PlanarRegion r = rect_region(0, 0, 0, 1.0, 0.5);
  const double m = 0.05;
  EXPECT_LT((closest_in_polygon(r.boundary, 4, m, Eigen::Vector2d(0.1, 0.1)) - Eigen::Vector2d(0.1, 0.1)).norm(), 1e-12);
  EXPECT_LT((closest_in_polygon(r.boundary, 4, m, Eigen::Vector2d(0.1, 1.0)) - Eigen::Vector2d(0.1, 0.2)).norm(), 1e-9);
  EXPECT_LT((closest_in_polygon(r.boundary, 4, m, Eigen::Vector2d(2.0, 2.0)) - Eigen::Vector2d(0.45, 0.2)).norm(), 1e-9);
  // Too small for the margin: the centre.
  EXPECT_LT(closest_in_polygon(r.boundary, 4, 0.3, Eigen::Vector2d(2.0, 2.0)).norm(), 1e-12);
}

// A local adjustment only: a foot whose nearest region lies farther than max_snap_distance keeps
// its heuristic touchdown (an elevation map that has not yet seen the ground under the robot had
// EM-MPC's feet swing to wherever the camera had looked, and tip the robot at once).
TEST(BlindFootholds, FarRegionsAreNoFoothold) {
  auto regions = std::make_unique<msg::PlanarRegions>();
  regions->regions[0] = rect_region(1.2, 0.0, 0.0, 0.4, 0.4);
  regions->count = 1;
  BlindFootholdConfig cfg;
  cfg.region_margin = 0.03;
  EXPECT_DOUBLE_EQ(cfg.max_snap_distance, 0.25);
  RegionSnap s = snap_to_regions(*regions, Eigen::Vector3d(0.9, 0.0, 0.0), cfg);  // 0.13 m from its edge
  EXPECT_EQ(s.region, 0);
  s = snap_to_regions(*regions, Eigen::Vector3d(0.3, 0.0, 0.0), cfg);  // 0.73 m away
  EXPECT_EQ(s.region, -1);
  EXPECT_EQ(s.point, Eigen::Vector3d(0.3, 0.0, 0.0));
  cfg.max_snap_distance = 1.0;
  EXPECT_EQ(snap_to_regions(*regions, Eigen::Vector3d(0.3, 0.0, 0.0), cfg).region, 0);
}

TEST(BlindFootholds, SnapsToTheNearestRegionAndGivesItsHalfSpaces) {
  auto regions = std::make_unique<msg::PlanarRegions>();
  regions->regions[0] = rect_region(0.0, 0.0, 0.0, 1.0, 1.0);
  regions->regions[1] = rect_region(0.70, 0.0, 0.1, 0.12, 1.0);                 // a stair tread
  regions->regions[2] = rect_region(2.0, 0.0, 0.2, 1.0, 1.0, -0.2);             // a ramp, rising along x
  regions->regions[3] = rect_region(0.70, 0.0, 0.5, 5.0, 5.0);
  regions->regions[3].label = msg::Steppability::kNonPassable;                  // never snapped to
  regions->count = 4;
  BlindFootholdConfig cfg;
  cfg.region_margin = 0.03;
  // A point over the tread's edge moves onto the tread, inside the margin.
  RegionSnap s = snap_to_regions(*regions, Eigen::Vector3d(0.75, 0.1, 0.1), cfg);
  EXPECT_EQ(s.region, 1);
  EXPECT_NEAR(s.point.x(), 0.73, 1e-9);
  EXPECT_NEAR(s.point.z(), 0.1, 1e-12);
  // On the ramp: the point lands on the plane.
  s = snap_to_regions(*regions, Eigen::Vector3d(2.1, 0.0, 0.2), cfg);
  EXPECT_EQ(s.region, 2);
  EXPECT_NEAR(s.point.z(), 0.2 + 0.1 * std::tan(0.2), 1e-9);
  EXPECT_NEAR(s.normal.dot(Eigen::Vector3d::UnitZ()), std::cos(0.2), 1e-12);
  // Half-spaces of the tread: the snapped point satisfies them, a point off the tread does not.
  std::array<Eigen::Vector4d, msg::kMaxRegionVertices> hs;
  ASSERT_EQ(region_halfspaces(regions->regions[1], 0.03, hs), 4u);
  auto ok = [&](const Eigen::Vector3d& p) {
    for (std::size_t h = 0; h < 4; ++h) {
      if (hs[h].head<3>().dot(p) + hs[h](3) < -1e-9) return false;
    }
    return true;
  };
  EXPECT_TRUE(ok(Eigen::Vector3d(0.73, 0.2, 0.1)));
  EXPECT_TRUE(ok(Eigen::Vector3d(0.67, -0.4, 0.1)));
  EXPECT_FALSE(ok(Eigen::Vector3d(0.75, 0.0, 0.1)));
  EXPECT_FALSE(ok(Eigen::Vector3d(0.70, 0.48, 0.1)));
}

}  // namespace
}  // namespace quadpips::control::mpc
