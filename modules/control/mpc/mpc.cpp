#include "control/mpc/mpc.hpp"

#include "control/mpc/wbc_reference.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace quadpips::control::mpc {

namespace {
constexpr std::size_t uz(int i) { return static_cast<std::size_t>(i); }
constexpr double kTimeEps = 1e-7;
}  // namespace

CentroidalMpc::CentroidalMpc(const model::RigidBodyModel& model, const robot::RobotDescription& robot,
                             const MpcConfig& cfg)
    : cfg_(cfg) {
  held_liftoff_.fill(-std::numeric_limits<double>::infinity());
  if (!(cfg.dt > 0.0) || !(cfg.horizon >= cfg.dt)) throw std::invalid_argument("mpc: dt and horizon must be positive, horizon >= dt");
  n_ = static_cast<int>(std::lround(cfg.horizon / cfg.dt));
  if (static_cast<std::size_t>(n_) + 1 > msg::kMaxMpcKnots) {
    throw std::invalid_argument("mpc: horizon / dt = " + std::to_string(n_) + " knots; msg::MpcSolution holds at most " +
                                std::to_string(msg::kMaxMpcKnots - 1));
  }
  ocp_ = std::make_unique<CentroidalOcp>(SrbdModel::build(model, robot), cfg.weights, cfg.dt, n_);
  solver_ = std::make_unique<SqpSolver>(*ocp_, cfg.sqp);
  reference_ = std::make_unique<msg::ReferenceTrajectory>();
  const SrbdModel& m = ocp_->model();
  for (int i = 0; i < kLegs; ++i) {
    LegKinematics lk;
    leg_kinematics(m.legs[uz(i)],
                   Eigen::Vector3d(m.nominal_joints[uz(3 * i)], m.nominal_joints[uz(3 * i + 1)], m.nominal_joints[uz(3 * i + 2)]),
                   lk);
    nominal_xy_[uz(i)] = lk.foot.head<2>();
  }
  // Centre the nominal stance on the centre of mass, so that each trot diagonal passes under it.
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& f : nominal_xy_) mean += 0.25 * f;
  for (auto& f : nominal_xy_) f += m.com.head<2>() - mean;
  prev_x_.assign(uz(n_ + 1), StateVector::Zero());
  prev_u_.assign(uz(n_), InputVector::Zero());
  prev_contact_.assign(uz(n_ + 1), ContactFlags{true, true, true, true});
}

CentroidalMpc::~CentroidalMpc() = default;

void CentroidalMpc::set_command(const msg::TwistCommand& cmd) noexcept {
  cmd_ = cmd;
  reference_mode_ = false;
}

void CentroidalMpc::set_reference(const msg::ReferenceTrajectory& ref) noexcept {
  *reference_ = ref;
  reference_mode_ = ref.valid && ref.count >= 2;
}

void CentroidalMpc::reference_at(double t, StateVector& x, InputVector& u) const noexcept {
  const msg::ReferenceTrajectory& r = *reference_;
  const double tl = t - to_seconds(r.t_sample);
  const std::size_t n = std::min<std::size_t>(r.count, msg::kMaxReferenceKnots);
  std::size_t i = 0;
  while (i + 2 < n && r.knots[i + 1].t <= tl) ++i;
  const auto& a = r.knots[i];
  const auto& b = r.knots[i + 1];
  const double span = b.t - a.t;
  const double s = span > 0 ? std::clamp((tl - a.t) / span, 0.0, 1.0) : 0.0;
  for (int j = 0; j < kNx; ++j) x(j) = (1.0 - s) * a.x[uz(j)] + s * b.x[uz(j)];
  for (int j = 0; j < kNu; ++j) u(j) = (1.0 - s) * a.u[uz(j)] + s * b.u[uz(j)];
}

bool CentroidalMpc::reference_feet(double t, std::array<Eigen::Vector3d, kLegs>& p,
                                   std::array<Eigen::Vector3d, kLegs>& v) const noexcept {
  const msg::ReferenceTrajectory& r = *reference_;
  const std::size_t n = std::min<std::size_t>(r.count, msg::kMaxReferenceKnots);
  const double tl = t - to_seconds(r.t_sample);
  if (!reference_mode_ || n < 2 || tl < r.knots[0].t || tl > r.knots[n - 1].t) return false;
  StateVector x;
  InputVector u;
  reference_at(t, x, u);
  ocp_->model().feet(x, u, p, &v);
  return true;
}

void CentroidalMpc::base_reference(double t, Eigen::Vector2d& xy, double& yaw) const noexcept {
  // Constant twist in the base frame, integrated exactly from the measured pose at t0.
  const double tau = std::max(0.0, t - t0_);
  const double w = cmd_.yaw_rate;
  const Eigen::Vector2d v(cmd_.vx, cmd_.vy);
  const double yaw0 = cmd_yaw_;
  yaw = yaw0 + w * tau;
  Eigen::Vector2d d;
  if (std::fabs(w) < 1e-6) {
    d = Eigen::Rotation2Dd(yaw0 + 0.5 * w * tau) * v * tau;
  } else {
    // int_0^tau R(yaw0 + w s) ds = (1/w) [[dS, dC], [-dC, dS]], dS = sin yaw - sin yaw0, dC = cos yaw - cos yaw0.
    const double s0 = std::sin(yaw0), c0 = std::cos(yaw0), s1 = std::sin(yaw), c1 = std::cos(yaw);
    Eigen::Matrix2d I;
    I << (s1 - s0), (c1 - c0), -(c1 - c0), (s1 - s0);
    d = I * v / w;
  }
  xy = cmd_xy_ + d;
}

Eigen::Vector3d CentroidalMpc::planned_foot(std::size_t leg, double t, bool& in_swing, int& phase) const noexcept {
  const SwingPlan& p = plan_[leg];
  in_swing = false;
  phase = -1;
  Eigen::Vector3d pos = p.stance;
  for (std::size_t j = 0; j < p.count; ++j) {
    const SwingPlan::Phase& ph = p.phase[j];
    if (t >= ph.liftoff && t < ph.touchdown) {
      in_swing = true;
      phase = static_cast<int>(j);
      return ph.trajectory.at(t - ph.liftoff).position;
    }
    if (t >= ph.touchdown) {
      pos = ph.target;
      phase = static_cast<int>(j);
    }
  }
  return pos;
}

void CentroidalMpc::plan_footholds(double t0, const GaitSchedule& gait) noexcept {
  const SrbdModel& m = ocp_->model();
  const double g = std::fabs(m.gravity.z());
  std::array<Eigen::Vector3d, kLegs> feet;
  m.feet(x0_, InputVector::Zero(), feet, nullptr);
  const double t_end = t0 + static_cast<double>(n_) * cfg_.dt;
  for (std::size_t i = 0; i < msg::kLegs; ++i) {
    SwingPlan& plan = plan_[i];
    plan.count = 0;
    const LegPhase now = gait.leg_phase(i, t0);
    if (now.contact || !have_liftoff_[i]) {
      liftoff_[i] = feet[i];
      have_liftoff_[i] = true;
    }
    plan.stance = now.contact ? feet[i] : liftoff_[i];
    plan.stance_normal = Eigen::Vector3d::UnitZ();
    if (regions_ != nullptr) {
      const RegionSnap s = snap_to_regions(*regions_, plan.stance - m.foot_radius * Eigen::Vector3d::UnitZ(), cfg_.footholds);
      if (s.region >= 0 && (s.point - (plan.stance - m.foot_radius * s.normal)).norm() < 0.05) plan.stance_normal = s.normal;
    }
    Eigen::Vector3d prev = plan.stance;
    Eigen::Vector3d prev_normal = plan.stance_normal;
    double t = t0;
    bool first = true;
    for (int guard = 0; guard < 64 && t < t_end && plan.count < SwingPlan::kMax; ++guard) {
      const LegPhase lp = gait.leg_phase(i, t);
      if (lp.time_left > 1e3) break;  // holds for good
      if (lp.contact) {
        t += lp.time_left + kTimeEps;
        continue;
      }
      SwingPlan::Phase& ph = plan.phase[plan.count];
      ph.liftoff = t - lp.phase * lp.duration;
      ph.touchdown = t + lp.time_left;
      const Eigen::Vector3d lift = ph.liftoff <= t0 + kTimeEps ? liftoff_[i] : prev;
      const double lift_ground = lift.z() - m.foot_radius * prev_normal.z();
      Eigen::Vector3d ground;
      if (reference_mode_) {
        StateVector xr;
        InputVector ur;
        reference_at(ph.touchdown, xr, ur);
        std::array<Eigen::Vector3d, kLegs> fr;
        m.feet(xr, ur, fr, nullptr);
        ground = fr[i] - m.foot_radius * Eigen::Vector3d::UnitZ();
      } else {
        const LegPhase after = gait.leg_phase(i, ph.touchdown + kTimeEps);
        const double t_stance = after.contact ? std::min(after.duration, 2.0) : 0.0;
        Eigen::Vector2d xy;
        double yaw = 0;
        base_reference(ph.touchdown + 0.5 * t_stance, xy, yaw);
        const Eigen::Vector2d ve = first ? velocity_error_ : Eigen::Vector2d::Zero();
        const Eigen::Vector2d td = raibert_foothold(xy, yaw, nominal_xy_[i], ve, m.nominal_base_height, g, cfg_.footholds);
        ground = Eigen::Vector3d(td.x(), td.y(), lift_ground);
      }
      ph.normal = Eigen::Vector3d::UnitZ();
      ph.region = -1;
      ph.foothold = ground + m.foot_radius * ph.normal;
      td_halfspaces_[i][plan.count] = 0;
      if (regions_ != nullptr) {
        const RegionSnap s = snap_to_regions(*regions_, ground, cfg_.footholds);
        if (s.region >= 0) {
          ground = s.point;
          ph.normal = s.normal;
          ph.region = s.region;
          if (cfg_.region_constraints) {
            td_halfspaces_[i][plan.count] = static_cast<std::uint8_t>(
                region_halfspaces(regions_->regions[uz(s.region)], cfg_.touchdown_margin, td_halfspace_[i][plan.count]));
          }
        }
      }
      ph.target = ground + m.foot_radius * ph.normal;
      if (!reference_mode_) ph.foothold = ph.target;
      double terrain = -std::numeric_limits<double>::infinity();  // as a foot-centre height
      if (terrain_ != nullptr) {
        terrain = terrain_->highest_between(lift, ph.target) + m.foot_radius;
        if (ph.liftoff <= t0 + kTimeEps) {  // in progress: its apex never drops
          if (std::fabs(held_liftoff_[i] - ph.liftoff) < kTimeEps) terrain = std::max(terrain, held_terrain_[i]);
          held_liftoff_[i] = ph.liftoff;
          held_terrain_[i] = terrain;
        }
      }
      ph.trajectory = SwingTrajectory(lift, ph.target, ph.touchdown - ph.liftoff, terrain, cfg_.swing);
      ph.height_from_reference = reference_mode_ && cfg_.max_swing_speed > 0.0 &&
                                 ph.trajectory.peak_vertical_speed() > cfg_.max_swing_speed;
      prev = ph.target;
      prev_normal = ph.normal;
      first = false;
      ++plan.count;
      t = ph.touchdown + kTimeEps;
    }
  }
}

void CentroidalMpc::build_references(double t0, const GaitSchedule& gait) noexcept {
  const SrbdModel& m = ocp_->model();
  auto& data = ocp_->data();
  const double weight = m.mass * std::fabs(m.gravity.z());
  // Front-hind and left-right spans of the nominal stance (for the terrain pitch and roll).
  const double span_x = 0.5 * (nominal_xy_[0].x() + nominal_xy_[1].x() - nominal_xy_[2].x() - nominal_xy_[3].x());
  const double span_y = 0.5 * (nominal_xy_[0].y() + nominal_xy_[2].y() - nominal_xy_[1].y() - nominal_xy_[3].y());
  std::array<Eigen::Vector3d, kLegs> q_guess;
  for (int i = 0; i < kLegs; ++i) {
    q_guess[uz(i)] = x0_.segment<3>(kIdxJoints + 3 * i);
  }
  for (int k = 0; k <= n_; ++k) {
    KnotData& kd = data[uz(k)];
    const double t = t0 + static_cast<double>(k) * cfg_.dt;
    kd.contact = gait.contact(t);
    std::array<Eigen::Vector3d, kLegs> foot;
    std::array<double, kLegs> ground{};
    std::array<Eigen::Vector3d, kLegs> ref_foot, ref_velocity;  // the reference's, at most once a knot
    int ref_feet = 0;                                            // 0 not yet, 1 valid, -1 outside it
    for (std::size_t i = 0; i < msg::kLegs; ++i) {
      bool swing = false;
      int ph = -1;
      foot[i] = planned_foot(i, t, swing, ph);
      kd.halfspaces[i] = 0;
      kd.has_foothold[i] = false;
      kd.normal[i] = Eigen::Vector3d::UnitZ();
      if (swing) {
        const SwingPlan::Phase& p = plan_[i].phase[uz(ph)];
        const SwingSample s = p.trajectory.at(t - p.liftoff);
        kd.swing_z[i] = s.position.z();
        kd.swing_vz[i] = s.velocity.z();
        if (p.height_from_reference) {
          if (ref_feet == 0) ref_feet = reference_feet(t, ref_foot, ref_velocity) ? 1 : -1;
          if (ref_feet > 0) {
            kd.swing_z[i] = ref_foot[i].z();
            kd.swing_vz[i] = ref_velocity[i].z();
          }
        }
        const double u = std::clamp((t - p.liftoff) / std::max(p.touchdown - p.liftoff, 1e-6), 0.0, 1.0);
        const double z_lift = ph > 0 ? plan_[i].phase[uz(ph - 1)].target.z() : (p.liftoff <= t0 + kTimeEps ? liftoff_[i].z() : plan_[i].stance.z());
        ground[i] = (1.0 - u) * z_lift + u * p.target.z() - m.foot_radius;
      } else {
        kd.swing_z[i] = foot[i].z();
        kd.swing_vz[i] = 0.0;
        ground[i] = foot[i].z() - m.foot_radius;
        if (ph >= 0) {
          kd.normal[i] = plan_[i].phase[uz(ph)].normal;
          kd.has_foothold[i] = kd.contact[i];
          kd.foothold[i] = plan_[i].phase[uz(ph)].foothold;
          const std::uint8_t nh = td_halfspaces_[i][uz(ph)];
          if (kd.contact[i] && nh > 0) {
            kd.halfspaces[i] = nh;
            std::copy_n(td_halfspace_[i][uz(ph)].begin(), nh, kd.halfspace[i].begin());
          }
        } else {
          kd.normal[i] = plan_[i].stance_normal;
        }
      }
    }
    if (reference_mode_) {
      reference_at(t, kd.x_ref, kd.u_ref);
      continue;
    }
    // Base pose reference.
    Eigen::Vector2d xy;
    double yaw = 0;
    base_reference(t, xy, yaw);
    const double z = 0.25 * (ground[0] + ground[1] + ground[2] + ground[3]) + m.nominal_base_height;
    double pitch = 0.0, roll = 0.0;
    if (cfg_.pitch_with_terrain) {
      // Heights of the front/hind and left/right pairs along the heading.
      pitch = -std::atan2(0.5 * (ground[0] + ground[1] - ground[2] - ground[3]), 2.0 * span_x);
      roll = std::atan2(0.5 * (ground[0] + ground[2] - ground[1] - ground[3]), 2.0 * span_y);
      pitch = std::clamp(pitch, -0.4, 0.4);
      roll = std::clamp(roll, -0.2, 0.2);
    }
    kd.x_ref.setZero();
    kd.x_ref.segment<3>(kIdxPos) = Eigen::Vector3d(xy.x(), xy.y(), z);
    kd.x_ref.segment<3>(kIdxEuler) = Eigen::Vector3d(yaw, pitch, roll);
    const Eigen::Matrix3d R = rotation_zyx(kd.x_ref.segment<3>(kIdxEuler));
    // Joints: inverse kinematics of the planned feet under the reference base pose.
    for (int i = 0; i < kLegs; ++i) {
      const Eigen::Vector3d target = R.transpose() * (foot[uz(i)] - kd.x_ref.segment<3>(kIdxPos));
      Eigen::Vector3d lo, hi;
      for (int j = 0; j < 3; ++j) {
        lo(j) = m.q_min[uz(3 * i + j)] + cfg_.weights.joint_limit_margin;
        hi(j) = m.q_max[uz(3 * i + j)] - cfg_.weights.joint_limit_margin;
      }
      leg_inverse_kinematics(m.legs[uz(i)], target, lo, hi, q_guess[uz(i)]);
      kd.x_ref.segment<3>(kIdxJoints + 3 * i) = q_guess[uz(i)];
    }
    // Angular momentum of the commanded yaw rate.
    kd.x_ref.segment<3>(kIdxMom) = R * (m.inertia * (R.transpose() * Eigen::Vector3d(0.0, 0.0, cmd_.yaw_rate)));
    // Forces: the weight shared by the stance feet.
    kd.u_ref.setZero();
    int stance = 0;
    for (std::size_t i = 0; i < msg::kLegs; ++i) stance += kd.contact[i] ? 1 : 0;
    for (int i = 0; i < kLegs; ++i) {
      if (kd.contact[uz(i)] && stance > 0) kd.u_ref(kIdxForce + 3 * i + 2) = weight / stance;
    }
  }
  if (!reference_mode_) {
    // Velocities by differences of the reference poses.
    for (int k = 0; k <= n_; ++k) {
      KnotData& kd = data[uz(k)];
      const int a = std::min(k, n_ - 1);
      const KnotData& k0 = data[uz(a)];
      const KnotData& k1 = data[uz(a + 1)];
      kd.x_ref.segment<3>(kIdxVcom) = (k1.x_ref.segment<3>(kIdxPos) - k0.x_ref.segment<3>(kIdxPos)) / cfg_.dt;
      kd.u_ref.segment<12>(kIdxJointVel) = (k1.x_ref.segment<12>(kIdxJoints) - k0.x_ref.segment<12>(kIdxJoints)) / cfg_.dt;
    }
  }
}

void CentroidalMpc::warm_start(double t0) noexcept {
  auto& x = solver_->x();
  auto& u = solver_->u();
  const auto& data = ocp_->data();
  if (!warm_) {
    for (int k = 0; k <= n_; ++k) x[uz(k)] = data[uz(k)].x_ref;
    for (int k = 0; k < n_; ++k) u[uz(k)] = data[uz(k)].u_ref;
    x[0] = x0_;
    return;
  }
  // Shift the previous solution (linear in x, held in u) onto the new knots.
  for (int k = 0; k <= n_; ++k) {
    const double s = (t0 + static_cast<double>(k) * cfg_.dt - t_solution_) / cfg_.dt;
    const double sc = std::clamp(s, 0.0, static_cast<double>(n_));
    const int j = std::min(static_cast<int>(std::floor(sc)), n_ - 1);
    const double a = sc - j;
    x[uz(k)] = (1.0 - a) * prev_x_[uz(j)] + a * prev_x_[uz(j + 1)];
    if (k < n_) {
      const int ju = std::min(static_cast<int>(std::lround(std::min(sc, static_cast<double>(n_ - 1)))), n_ - 1);
      u[uz(k)] = prev_u_[uz(ju)];
      for (int i = 0; i < kLegs; ++i) {
        if (data[uz(k)].contact[uz(i)] != prev_contact_[uz(ju)][uz(i)]) {
          u[uz(k)].segment<3>(kIdxForce + 3 * i) = data[uz(k)].u_ref.segment<3>(kIdxForce + 3 * i);
        }
      }
    }
  }
}

void CentroidalMpc::prepare(const msg::BaseState& state, const GaitSchedule& gait) noexcept {
  const double t0 = to_seconds(state.t_sample);
  const auto& r = state.world_T_base.rotation;
  const Eigen::Matrix3d R = Eigen::Quaterniond(r[0], r[1], r[2], r[3]).normalized().toRotationMatrix();
  double hint = std::atan2(R(1, 0), R(0, 0));
  if (warm_) {
    const double s = std::clamp((t0 - t_solution_) / cfg_.dt, 0.0, static_cast<double>(n_));
    const int j = std::min(static_cast<int>(std::floor(s)), n_ - 1);
    const double a = s - j;
    hint = (1.0 - a) * prev_x_[uz(j)](kIdxEuler) + a * prev_x_[uz(j + 1)](kIdxEuler);
  }
  const SrbdModel& m = ocp_->model();
  x0_ = m.state_from(state, hint);
  p0_ = x0_.segment<3>(kIdxPos);
  yaw0_ = x0_(kIdxEuler);
  // The commanded pose: advanced by the command since the last step, kept within reach.
  if (warm_) {
    Eigen::Vector2d xy;
    double yaw = 0;
    base_reference(t0, xy, yaw);
    cmd_xy_ = xy;
    cmd_yaw_ = yaw;
  } else {
    cmd_xy_ = p0_.head<2>();
    cmd_yaw_ = yaw0_;
  }
  const Eigen::Vector2d lead = cmd_xy_ - p0_.head<2>();
  if (lead.norm() > cfg_.max_lead_xy) cmd_xy_ = p0_.head<2>() + cfg_.max_lead_xy * lead.normalized();
  cmd_yaw_ = yaw0_ + std::clamp(cmd_yaw_ - yaw0_, -cfg_.max_lead_yaw, cfg_.max_lead_yaw);
  t0_ = t0;
  Eigen::Vector3d v, w;
  m.base_twist(x0_, v, w);
  const Eigen::Vector2d v_cmd = Eigen::Rotation2Dd(yaw0_) * Eigen::Vector2d(cmd_.vx, cmd_.vy);
  velocity_error_ = reference_mode_ ? Eigen::Vector2d::Zero() : Eigen::Vector2d(v.head<2>() - v_cmd);
  plan_footholds(t0, gait);
  build_references(t0, gait);
  warm_start(t0);
}

const msg::MpcSolution& CentroidalMpc::step(const msg::BaseState& state, const GaitSchedule& gait) noexcept {
  prepare(state, gait);
  solver_->solve(x0_, warm_ ? cfg_.iterations : cfg_.initial_iterations);
  t_solution_ = t0_;
  const auto& data = ocp_->data();
  for (int k = 0; k <= n_; ++k) {
    prev_x_[uz(k)] = solver_->x()[uz(k)];
    prev_contact_[uz(k)] = data[uz(k)].contact;
  }
  for (int k = 0; k < n_; ++k) prev_u_[uz(k)] = solver_->u()[uz(k)];
  warm_ = true;
  publish(state);
  return solution_;
}

void CentroidalMpc::publish(const msg::BaseState& state) noexcept {
  solution_.t_sample = state.t_sample;
  solution_.count = static_cast<std::uint32_t>(n_ + 1);
  solution_.dt = cfg_.dt;
  const auto& data = ocp_->data();
  for (int k = 0; k <= n_; ++k) {
    const StateVector& x = prev_x_[uz(k)];
    const InputVector& u = prev_u_[uz(std::min(k, n_ - 1))];
    for (int j = 0; j < kNx; ++j) solution_.x[uz(k)][uz(j)] = x(j);
    for (int j = 0; j < kNu; ++j) solution_.u[uz(k)][uz(j)] = u(j);
    solution_.contact[uz(k)] = data[uz(k)].contact;
  }
  const auto put = [](msg::Vec3f& to, const Eigen::Vector3d& v) { to = {v.x(), v.y(), v.z()}; };
  for (std::size_t i = 0; i < msg::kLegs; ++i) {  // the contact plan the WBC switches by
    msg::MpcLegPlan& leg = solution_.legs[i];
    const SwingPlan& p = plan_[i];
    leg.count = static_cast<std::uint32_t>(std::min(p.count, msg::kMaxMpcSwings));
    for (std::size_t j = 0; j < leg.count; ++j) {
      leg.swing[j].liftoff = p.phase[j].liftoff;
      leg.swing[j].touchdown = p.phase[j].touchdown;
      put(leg.swing[j].target, p.phase[j].target);
      put(leg.swing[j].normal, p.phase[j].normal);
      const SwingTrajectory& tr = p.phase[j].trajectory;
      put(leg.swing[j].lift, tr.liftoff());
      leg.swing[j].apex = tr.apex_z();
      leg.swing[j].apex_fraction = tr.apex_fraction();
      leg.swing[j].touchdown_speed = tr.touchdown_speed();
    }
    put(leg.stance, p.stance);
    put(leg.stance_normal, p.stance_normal);
  }
  solution_.track_planned_swings = !cfg_.swing_from_solution;
  solution_.valid = true;
}

void CentroidalMpc::wbc_reference(double t, WbcReference& out) const noexcept {
  if (warm_) sample_wbc_reference(ocp_->model(), solution_, t, out);
}

}  // namespace quadpips::control::mpc
