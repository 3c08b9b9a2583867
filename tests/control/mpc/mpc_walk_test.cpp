// The centroidal NMPC walking both robots in the MuJoCo simulation (MPC at 100 Hz, one SQP
// iteration per update; hierarchical WBC at 1 kHz tracking x*, u*): trot in place, the 3 m walk
// with its velocity error, a 90 degree turn in place, up and down the 10 degree ramp, up the
// stairs with blind footholds snapped to the stairs' planar regions, and the 3 m walk on the
// state estimator instead of ground truth. Walks are asserted by the trial judge.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>

#include "common/math/se3.hpp"
#include "control/estimator/estimator.hpp"
#include "control/mpc/mpc.hpp"
#include "control/wbc/wbc.hpp"
#include "sim_stub/simulator.hpp"
#include "sim_stub/world.hpp"
#include "tests/control/mpc/mpc_fixture.hpp"

namespace quadpips::control::mpc {
namespace {

using testing::source_path;

constexpr std::size_t uz(int i) { return static_cast<std::size_t>(i); }

// ------------------------------------------------------------------ planar regions of a world

void add_rect(msg::PlanarRegions& r, const Eigen::Vector3d& centre, const Eigen::Quaterniond& rot, double sx, double sy) {
  msg::PlanarRegion& reg = r.regions[r.count];
  reg.id = 1000 + r.count;
  reg.world_T_region.rotation = {rot.w(), rot.x(), rot.y(), rot.z()};
  reg.world_T_region.translation = {centre.x(), centre.y(), centre.z()};
  const Eigen::Vector3d n = rot * Eigen::Vector3d::UnitZ();
  reg.normal = {n.x(), n.y(), n.z()};
  reg.n_vertices = 4;
  reg.boundary[0] = {-sx / 2, -sy / 2};
  reg.boundary[1] = {sx / 2, -sy / 2};
  reg.boundary[2] = {sx / 2, sy / 2};
  reg.boundary[3] = {-sx / 2, sy / 2};
  reg.area = sx * sy;
  reg.label = msg::Steppability::kSteppable;
  ++r.count;
}

// The top faces of the world's boxes and wedges, and the ground up to the first of them (the
// benchmark worlds used here span the width of the course, so the ground is cut in x).
std::unique_ptr<msg::PlanarRegions> world_regions(const sim::World& w) {
  auto r = std::make_unique<msg::PlanarRegions>();
  double x_first = 1e9;
  for (const auto& g : w.geoms) x_first = std::min(x_first, g.pos.x() - 0.5 * g.size.x());
  const double x0 = std::min(w.start.x, w.goal.x) - 2.0;
  const double x1 = std::min(x_first, std::max(w.start.x, w.goal.x) + 2.0);
  add_rect(*r, Eigen::Vector3d(0.5 * (x0 + x1), 0.0, w.ground.z), Eigen::Quaterniond::Identity(), x1 - x0, 4.0);
  for (const auto& g : w.geoms) {
    const Eigen::Quaterniond yaw(Eigen::AngleAxisd(g.rpy.z(), Eigen::Vector3d::UnitZ()));
    if (g.shape == sim::Shape::kBox) {
      add_rect(*r, g.pos + Eigen::Vector3d(0, 0, 0.5 * g.size.z()), yaw, g.size.x(), g.size.y());
    } else if (g.shape == sim::Shape::kWedge) {
      const double slope = std::atan2(g.size.z(), g.size.x());
      const Eigen::Quaterniond rot = yaw * Eigen::Quaterniond(Eigen::AngleAxisd(-slope, Eigen::Vector3d::UnitY()));
      add_rect(*r, g.pos, rot, std::hypot(g.size.x(), g.size.z()), g.size.y());
    }
  }
  return r;
}

// ------------------------------------------------------------------ the closed loop

// Orientation of a leg's last link (the shank) in the base frame.
Eigen::Matrix3d shank_rotation(const LegChain3& chain, const Eigen::Vector3d& q) {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  for (int k = 0; k < 3; ++k) R = R * chain.rotation[uz(k)] * Eigen::AngleAxisd(q(k), chain.axis[uz(k)]).toRotationMatrix();
  return R;
}

struct TrialSetup {
  std::string robot = "go2";
  sim::World world;
  bool estimator = false;
  bool regions = false;
  double mpc_period = 0.01;  // s
  double duration = 10.0;    // s; the judge may end the trial earlier
  double impratio = 0.0;     // > 0: MuJoCo's impratio for the trial (see run_trial)
  // Reference mode: the MPC tracks this x_ref, u_ref instead of the operator's twist.
  const msg::ReferenceTrajectory* reference = nullptr;
};

struct TrialResult {
  sim::Verdict verdict;
  double t_end = 0;
  double velocity_rms = 0;     // |v_xy - v_cmd_xy| RMS over the measured window
  double yaw = 0;              // true yaw at the end
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // true base position at the end
  double distance = 0;         // true xy distance from the start
  double estimator_drift = 0;  // |p_est - p_true| at the end
  int wbc_failures = 0;
  double mpc_ms = 0;           // mean wall time of one MPC update (informative only)
  int touchdowns = 0;
  double edge_distance = 1e9;  // least distance (x) of a touchdown's foot centre from a box edge
};

// Height of the world's boxes and ground at x (the stairs span the course's width).
double top_at(const sim::World& w, double x) {
  double z = w.ground.z;
  for (const auto& g : w.geoms) {
    if (g.shape == sim::Shape::kBox && std::fabs(x - g.pos.x()) <= 0.5 * g.size.x()) z = std::max(z, g.pos.z() + 0.5 * g.size.z());
  }
  return z;
}

// Distance along x from p to the nearest step edge of the world's boxes: a front or back face
// with a height change across it (two boxes of one height side by side make no edge).
double box_edge_distance(const sim::World& w, const Eigen::Vector3d& p) {
  double d = 1e9;
  for (const auto& g : w.geoms) {
    if (g.shape != sim::Shape::kBox) continue;
    for (const double xe : {g.pos.x() - 0.5 * g.size.x(), g.pos.x() + 0.5 * g.size.x()}) {
      if (std::fabs(top_at(w, xe - 0.005) - top_at(w, xe + 0.005)) > 0.005) d = std::min(d, std::fabs(p.x() - xe));
    }
  }
  return d;
}

// The operator: a commanded twist from the true (or estimated) state at time t.
using Operator = std::function<msg::TwistCommand(double t, const msg::BaseState& s)>;

TrialResult run_trial(const TrialSetup& setup, const Operator& op, double velocity_window_start = 1.5) {
  testing::RobotSetup rs(setup.robot);
  sim::SimOptions opt;
  opt.noise = setup.estimator;  // the estimator runs on noisy sensors; ground truth needs none
  sim::Simulator sim(rs.robot, setup.world, opt);
  if (setup.impratio > 0.0) {
    // Workaround (the simulator has no option for it): MuJoCo's frictional-to-normal impedance
    // ratio. At the default 1 the soft pyramidal contacts let the ANYmal's loaded feet creep
    // 3-4 mm per stance, which no leg odometry can see; 5 makes them hold.
    const_cast<mjModel*>(sim.model())->opt.impratio = setup.impratio;
  }
  WbcConfig wcfg;
  for (std::size_t j = 0; j < msg::kJoints; ++j) wcfg.torque_limit[j] = rs.robot.limits[j].tau_max;
  WholeBodyController wbc(*rs.model, wcfg);
  CentroidalMpc mpc(*rs.model, rs.robot, MpcConfig{});
  std::unique_ptr<msg::PlanarRegions> regions;
  if (setup.regions) {
    regions = world_regions(setup.world);
    mpc.set_regions(regions.get());
  }
  GaitSchedule gait(testing::trot_gait(), 0.0);
  EstimatorConfig ecfg;
  ecfg.ground_height = setup.world.ground.z;
  StateEstimator est(ecfg);
  const SrbdModel& srbd = mpc.srbd();

  msg::SensorSnapshot snap;
  msg::GroundTruth gt;
  msg::BaseState state, truth;
  WbcReference ref;
  EstimatorInput in;
  model::ConfigVector q;
  model::VelocityVector v;
  msg::JointCommand cmd;
  TrialResult res;
  double e2 = 0, e_along = 0, e_across = 0;
  int ne = 0, mpc_calls = 0;
  double mpc_wall = 0;
  const auto ticks = static_cast<int>(std::lround(setup.duration / 1e-3));
  const int mpc_every = static_cast<int>(std::lround(setup.mpc_period / 1e-3));
  msg::TwistCommand twist;
  Eigen::Vector2d start_xy = Eigen::Vector2d::Zero();
  std::array<Eigen::Vector3d, kLegs> sole{};  // the foot sphere's point that touched down (shank frame)
  std::array<bool, kLegs> was_contact{};
  std::array<int, kLegs> since_touchdown{};
  if (setup.reference != nullptr) mpc.set_reference(*setup.reference);
  for (int k = 0; k < ticks && !sim.judge().done(); ++k) {
    const double t = to_seconds(sim.time());
    sim.read_sensors(snap);
    sim.ground_truth(gt);
    in.t_sample = snap.t_sample;
    in.dt = 1e-3;
    in.imu = snap.imu;
    in.q = snap.q;
    in.dq = snap.dq;
    in.contact = ref.contact;  // the plan's (the last WBC reference)
    // Leg odometry on a point of the shank's foot sphere: the one at the bottom at touchdown, held
    // through the stance. The sphere rolls, so its centre (and its lowest point) move along the
    // ground by r_foot x the shank's rotation (about 1.3 cm per Go2 stance at 0.55 m/s: a 7% drift
    // if taken as still); the material point that touched down stays within a millimetre.
    const Eigen::Matrix3d R_imu = Eigen::Quaterniond(snap.imu.orientation[0], snap.imu.orientation[1], snap.imu.orientation[2],
                                                     snap.imu.orientation[3]).normalized().toRotationMatrix();
    for (int i = 0; i < kLegs; ++i) {
      LegKinematics lk;
      const Eigen::Vector3d ql(snap.q[uz(3 * i)], snap.q[uz(3 * i + 1)], snap.q[uz(3 * i + 2)]);
      const Eigen::Vector3d dql(snap.dq[uz(3 * i)], snap.dq[uz(3 * i + 1)], snap.dq[uz(3 * i + 2)]);
      leg_kinematics(srbd.legs[uz(i)], ql, lk);
      const Eigen::Matrix3d Rs = shank_rotation(srbd.legs[uz(i)], ql);  // base_R_shank
      if (!in.contact[uz(i)] || !was_contact[uz(i)]) {
        sole[uz(i)] = Rs.transpose() * (R_imu.transpose() * Eigen::Vector3d(0.0, 0.0, -rs.robot.foot_radius));
      }
      was_contact[uz(i)] = in.contact[uz(i)];
      const Eigen::Vector3d point = lk.foot + Rs * sole[uz(i)];
      Eigen::Matrix3d Jc;
      for (int c = 0; c < 3; ++c) Jc.col(c) = lk.axis[uz(c)].cross(point - lk.origin[uz(c)]);
      in.foot_in_base[uz(i)] = point;
      in.foot_vel_in_base[uz(i)] = Jc * dql;
    }
    StateEstimator::from_ground_truth(gt, in, truth);
    if (k == 0) start_xy = Eigen::Vector2d(gt.world_T_base.translation[0], gt.world_T_base.translation[1]);
    if (setup.estimator) {
      if (k == 0) {
        const auto& p = gt.world_T_base.translation;
        est.reset(Eigen::Vector3d(p[0], p[1], p[2]), in);
      }
      est.step(in, state);
    } else {
      state = truth;
    }
    if (k % mpc_every == 0) {
      twist = op(t, state);
      if (setup.reference == nullptr) mpc.set_command(twist);
      const auto w0 = std::chrono::steady_clock::now();
      mpc.step(state, gait);
      mpc_wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
      ++mpc_calls;
    }
    mpc.wbc_reference(t, ref);
    control::state_to_model(state, q, v);
    if (wbc.step(q, v, ref).status == WbcStatus::kFailed) ++res.wbc_failures;
    wbc.command(ref, cmd);
    // The drives' viscous damping and Coulomb friction (the robot YAML's sim values), which the
    // rigid-body model behind the WBC leaves out, compensated along the planned joint rates.
    // Without it the swing feet lag their targets by centimetres and the trot sways itself over.
    for (std::size_t j = 0; j < msg::kJoints; ++j) {
      const double dq = ref.joint_velocity[j];
      cmd.tau_ff[j] += rs.robot.joint_damping * dq + rs.robot.joint_friction * std::tanh(dq / 0.05);
    }
    sim.set_command(cmd);
    sim.step();
    // Where each foot landed: 20 ms after the planned touchdown.
    for (std::size_t i = 0; i < msg::kLegs; ++i) {
      since_touchdown[i] = ref.contact[i] ? since_touchdown[i] + 1 : 0;
      if (since_touchdown[i] == 20 && t > 0.1) {
        const Eigen::Vector3d pf(gt.foot_position[i][0], gt.foot_position[i][1], gt.foot_position[i][2]);
        res.edge_distance = std::min(res.edge_distance, box_edge_distance(setup.world, pf));
        ++res.touchdowns;
      }
    }
    if (t >= velocity_window_start) {
      const auto& r = gt.world_T_base.rotation;
      const double yaw = math::yaw_of(Eigen::Quaterniond(r[0], r[1], r[2], r[3]));
      const Eigen::Vector2d vc = Eigen::Rotation2Dd(yaw) * Eigen::Vector2d(twist.vx, twist.vy);
      const Eigen::Vector2d ev = Eigen::Vector2d(gt.linear_velocity[0], gt.linear_velocity[1]) - vc;
      const Eigen::Vector2d eb = Eigen::Rotation2Dd(-yaw) * ev;  // along and across the heading
      e2 += ev.squaredNorm();
      e_along += eb.x() * eb.x();
      e_across += eb.y() * eb.y();
      ++ne;
    }
  }
  sim.ground_truth(gt);
  res.verdict = sim.judge().verdict();
  res.t_end = to_seconds(sim.time());
  res.velocity_rms = ne > 0 ? std::sqrt(e2 / ne) : 0.0;
  const auto& r = gt.world_T_base.rotation;
  res.yaw = math::yaw_of(Eigen::Quaterniond(r[0], r[1], r[2], r[3]));
  res.position = Eigen::Vector3d(gt.world_T_base.translation[0], gt.world_T_base.translation[1], gt.world_T_base.translation[2]);
  res.distance = (res.position.head<2>() - start_xy).norm();
  const auto& pe = state.world_T_base.translation;
  res.estimator_drift = (Eigen::Vector3d(pe[0], pe[1], pe[2]) - res.position).norm();
  res.mpc_ms = mpc_calls > 0 ? 1e3 * mpc_wall / mpc_calls : 0.0;
  std::printf("%s on %s: %s at %.2f s (%s); v error RMS %.3f m/s (along %.3f, across %.3f); yaw %.3f; end (%.2f, %.2f, %.2f); "
              "estimator drift %.3f m over %.2f m; WBC failures %d; MPC %.2f ms/update\n",
              setup.robot.c_str(), setup.world.name.c_str(), sim::outcome_name(res.verdict.outcome), res.t_end,
              res.verdict.reason.c_str(), res.velocity_rms, ne > 0 ? std::sqrt(e_along / ne) : 0.0,
              ne > 0 ? std::sqrt(e_across / ne) : 0.0, res.yaw, res.position.x(), res.position.y(), res.position.z(),
              res.estimator_drift, res.distance, res.wbc_failures, res.mpc_ms);
  return res;
}

sim::World load(const std::string& robot, const std::string& world) {
  return sim::load_world(source_path("config/worlds/" + robot + "/" + world + ".yaml"));
}

double yaw_of_state(const msg::BaseState& s) {
  const auto& r = s.world_T_base.rotation;
  return math::yaw_of(Eigen::Quaterniond(r[0], r[1], r[2], r[3]));
}

// Walk towards (gx, gy) at speed `speed` (ramped in over 1 s), holding the heading of the line
// from the start and correcting the lateral offset from it.
Operator walk_to(double sx, double sy, double gx, double gy, double speed, double ramp_time = 1.0) {
  const double heading = std::atan2(gy - sy, gx - sx);
  return [=](double t, const msg::BaseState& s) {
    msg::TwistCommand c;
    const double ramp = std::min(1.0, t / ramp_time);
    const double yaw = yaw_of_state(s);
    const Eigen::Vector2d p(s.world_T_base.translation[0] - sx, s.world_T_base.translation[1] - sy);
    const Eigen::Vector2d dir(std::cos(heading), std::sin(heading));
    const double lateral = dir.x() * p.y() - dir.y() * p.x();  // left of the line: positive
    c.vx = ramp * speed;
    c.vy = std::clamp(-1.0 * lateral, -0.15, 0.15) * std::cos(yaw - heading);
    c.yaw_rate = std::clamp(-1.5 * math::wrap_angle(yaw - heading), -0.5, 0.5);
    return c;
  };
}

double walk_speed(const std::string& robot) { return robot == "go2" ? 0.5 : 0.6; }

class Walking : public ::testing::TestWithParam<const char*> {};

TEST_P(Walking, TrotsInPlaceForTenSeconds) {
  TrialSetup s;
  s.robot = GetParam();
  s.world = load(s.robot, "flat");
  s.duration = 10.0;
  const TrialResult r = run_trial(s, [](double, const msg::BaseState&) { return msg::TwistCommand{}; });
  EXPECT_EQ(r.verdict.outcome, sim::Outcome::kRunning) << r.verdict.reason;  // no fall, nothing touched
  EXPECT_NEAR(r.t_end, 10.0, 1e-6);
  EXPECT_LT(r.distance, 0.15) << "stays in place";
  EXPECT_LT(std::fabs(r.yaw), 0.15);
  EXPECT_EQ(r.wbc_failures, 0);
}

// The flat world with its goal 3 m ahead of the start (ANYmal C's flat world puts it further).
sim::World three_metres(const std::string& robot) {
  sim::World w = load(robot, "flat");
  w.goal.x = w.start.x + 3.0;
  w.goal.y = w.start.y;
  return w;
}

TEST_P(Walking, WalksThreeMetresForward) {
  TrialSetup s;
  s.robot = GetParam();
  s.world = three_metres(s.robot);
  s.duration = 12.0;
  const TrialResult r = run_trial(s, walk_to(s.world.start.x, s.world.start.y, s.world.goal.x, s.world.goal.y, walk_speed(s.robot)));
  EXPECT_EQ(r.verdict.outcome, sim::Outcome::kSuccess) << r.verdict.reason;
  EXPECT_LT(r.velocity_rms, 0.1);
  EXPECT_EQ(r.wbc_failures, 0);
}

TEST_P(Walking, TurnsNinetyDegreesInPlace) {
  TrialSetup s;
  s.robot = GetParam();
  s.world = load(s.robot, "flat");
  s.duration = 5.0;
  const double target = M_PI / 2;
  const TrialResult r = run_trial(s, [&](double, const msg::BaseState& st) {
    msg::TwistCommand c;
    c.yaw_rate = std::clamp(1.5 * math::wrap_angle(target - yaw_of_state(st)), -0.6, 0.6);
    return c;
  });
  EXPECT_EQ(r.verdict.outcome, sim::Outcome::kRunning) << r.verdict.reason;
  EXPECT_NEAR(r.yaw, target, 0.1);
  EXPECT_LT(r.distance, 0.2) << "turns in place";
  EXPECT_EQ(r.wbc_failures, 0);
}

TEST_P(Walking, WalksUpTheRamp) {
  TrialSetup s;
  s.robot = GetParam();
  s.world = load(s.robot, "ramp");
  s.regions = true;
  s.duration = 16.0;
  const TrialResult r = run_trial(s, walk_to(s.world.start.x, s.world.start.y, s.world.goal.x, s.world.goal.y, walk_speed(s.robot)));
  EXPECT_EQ(r.verdict.outcome, sim::Outcome::kSuccess) << r.verdict.reason;
  EXPECT_EQ(r.wbc_failures, 0);
}

TEST_P(Walking, WalksDownTheRamp) {
  TrialSetup s;
  s.robot = GetParam();
  s.world = load(s.robot, "ramp");
  // Start on the top platform facing down; the goal is the original start.
  const sim::World up = s.world;
  s.world.start.x = up.goal.x;
  s.world.start.yaw = M_PI;
  s.world.goal.x = up.start.x;
  s.world.name = "ramp (down)";
  s.regions = true;
  s.duration = 16.0;
  const TrialResult r = run_trial(s, walk_to(s.world.start.x, s.world.start.y, s.world.goal.x, s.world.goal.y, walk_speed(s.robot)));
  EXPECT_EQ(r.verdict.outcome, sim::Outcome::kSuccess) << r.verdict.reason;
  EXPECT_EQ(r.wbc_failures, 0);
}

TEST_P(Walking, ClimbsTheStairsWithBlindFootholds) {
  TrialSetup s;
  s.robot = GetParam();
  s.world = load(s.robot, "stairs");
  s.regions = true;
  s.duration = 16.0;
  const TrialResult r = run_trial(s, walk_to(s.world.start.x, s.world.start.y, s.world.goal.x, s.world.goal.y,
                                             0.8 * walk_speed(s.robot)));
  EXPECT_EQ(r.verdict.outcome, sim::Outcome::kSuccess) << r.verdict.reason;
  EXPECT_EQ(r.wbc_failures, 0);
  // Every foot landed on a tread, clear of its edges (footholds snapped to the treads' regions,
  // the touchdown half-spaces in the OCP).
  std::printf("%d touchdowns, nearest to a step edge: %.3f m\n", r.touchdowns, r.edge_distance);
  EXPECT_GT(r.touchdowns, 20);
  EXPECT_GT(r.edge_distance, 0.01);
}

TEST_P(Walking, WalksThreeMetresWithTheMpcAtFiftyHertz) {
  TrialSetup s;
  s.robot = GetParam();
  s.world = three_metres(s.robot);
  s.mpc_period = 0.02;  // the paper's rate
  s.duration = 12.0;
  const TrialResult r = run_trial(s, walk_to(s.world.start.x, s.world.start.y, s.world.goal.x, s.world.goal.y, walk_speed(s.robot)));
  EXPECT_EQ(r.verdict.outcome, sim::Outcome::kSuccess) << r.verdict.reason;
  EXPECT_LT(r.velocity_rms, 0.1);
  EXPECT_EQ(r.wbc_failures, 0);
}

// Reference mode (the swing TO's x_ref, u_ref): a hand-made reference walking 1 m forward at
// 0.4 m/s in 2.5 s (base at the nominal height, nominal joints, the weight on the stance feet).
TEST_P(Walking, TracksAReferenceTrajectory) {
  TrialSetup s;
  s.robot = GetParam();
  s.world = load(s.robot, "flat");
  s.duration = 3.5;
  testing::RobotSetup rs(s.robot);
  auto ref = std::make_unique<msg::ReferenceTrajectory>();
  const GaitSchedule gait(testing::trot_gait(), 0.0);
  const double dt = 0.015, v = 0.4, t_walk = 2.5;
  ref->count = 0;
  double x = s.world.start.x;
  for (double t = 0; t <= s.duration + 1.5 && ref->count < msg::kMaxReferenceKnots; t += dt) {
    const double vx = v * std::clamp(std::min(t / 0.5, (t_walk - t) / 0.5), 0.0, 1.0);  // trapezoid
    ref->knots[ref->count++] = testing::nominal_knot(rs, t, Eigen::Vector3d(x, s.world.start.y, rs.robot.nominal_base_height),
                                                     Eigen::Vector3d(vx, 0.0, 0.0), gait.contact(t));
    x += vx * dt;
  }
  ref->valid = true;
  s.reference = ref.get();
  const TrialResult r = run_trial(s, [](double, const msg::BaseState&) { return msg::TwistCommand{}; });
  EXPECT_EQ(r.verdict.outcome, sim::Outcome::kRunning) << r.verdict.reason;
  EXPECT_NEAR(r.position.x(), x, 0.1) << "ends where the reference ends";
  EXPECT_NEAR(r.position.y(), s.world.start.y, 0.1);
  EXPECT_EQ(r.wbc_failures, 0);
}

TEST_P(Walking, WalksThreeMetresOnTheEstimator) {
  TrialSetup s;
  s.robot = GetParam();
  s.world = three_metres(s.robot);
  s.estimator = true;
  s.impratio = 5.0;
  s.duration = 12.0;
  const TrialResult r = run_trial(s, walk_to(s.world.start.x, s.world.start.y, s.world.goal.x, s.world.goal.y, walk_speed(s.robot)));
  EXPECT_EQ(r.verdict.outcome, sim::Outcome::kSuccess) << r.verdict.reason;
  EXPECT_LT(r.estimator_drift, 0.02 * r.distance) << "drift " << r.estimator_drift << " m over " << r.distance << " m";
  EXPECT_EQ(r.wbc_failures, 0);
}

INSTANTIATE_TEST_SUITE_P(Robots, Walking, ::testing::Values("go2", "anymal_c"));

}  // namespace
}  // namespace quadpips::control::mpc
