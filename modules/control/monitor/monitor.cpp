#include "control/monitor/monitor.hpp"

#include <cmath>
#include <cstring>

namespace quadpips::control {

namespace {
using msg::MonitorCause;
using msg::SafetyAction;

bool finite3(const msg::Vec3f& v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

// Roll and pitch of a world_R_body quaternion (w, x, y, z), Z-Y-X convention.
void roll_pitch(const msg::Quatd& q, double& roll, double& pitch) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  roll = std::atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
  const double s = 2.0 * (w * y - z * x);
  pitch = std::asin(s > 1.0 ? 1.0 : (s < -1.0 ? -1.0 : s));
}
}  // namespace

const char* cause_name(MonitorCause c) {
  switch (c) {
    case MonitorCause::kNone: return "none";
    case MonitorCause::kAttitude: return "attitude";
    case MonitorCause::kJointVelocity: return "joint_velocity";
    case MonitorCause::kJointTorque: return "joint_torque";
    case MonitorCause::kNotANumber: return "not_a_number";
    case MonitorCause::kStaleSnapshot: return "stale_snapshot";
    case MonitorCause::kFrozenImu: return "frozen_imu";
    case MonitorCause::kOverrunStreak: return "overrun_streak";
    case MonitorCause::kBadFrame: return "bad_frame";
    case MonitorCause::kBadMessage: return "bad_message";
    case MonitorCause::kOperatorStop: return "operator_stop";
  }
  return "?";
}

const char* action_name(SafetyAction a) {
  switch (a) {
    case SafetyAction::kNone: return "none";
    case SafetyAction::kHoldStance: return "hold_stance";
    case SafetyAction::kDamp: return "damp";
    case SafetyAction::kStand: return "stand";
  }
  return "?";
}

SafetyMonitor::SafetyMonitor(const MonitorConfig& cfg) : cfg_(cfg), hold_q_(cfg.nominal_q) {}

void SafetyMonitor::reset() noexcept {
  if (stop_asked_ >= 0) return;  // an operator stop ends the run
  action_ = SafetyAction::kNone;
  cause_ = MonitorCause::kNone;
  clear_since_ = -1;
  joint_bad_.fill(false);
  imu_same_ = 0;
}

void SafetyMonitor::remember_good_joints(const msg::SensorSnapshot& s) noexcept {
  for (std::size_t j = 0; j < msg::kJoints; ++j) {
    if (std::isfinite(s.q[j])) hold_q_[j] = s.q[j];
  }
}

void SafetyMonitor::log(const MonitorEvent& e) noexcept {
  log_[logged_ % kLogCapacity] = e;
  ++logged_;
}

void SafetyMonitor::trigger(TimeNs t, MonitorCause cause, double value, int joint) noexcept {
  ++counts_[static_cast<std::size_t>(cause)];
  ++triggers_;
  // The controller can still stand the robot on a rate or torque fault or a depth stream gone
  // bad; on anything else (or while it stands) the joints are held.
  const bool controller_can_stand =
      cause == MonitorCause::kJointVelocity || cause == MonitorCause::kJointTorque || cause == MonitorCause::kBadFrame;
  if (action_ == SafetyAction::kNone || (action_ == SafetyAction::kStand && !controller_can_stand)) {
    action_ = action_ == SafetyAction::kNone && controller_can_stand ? SafetyAction::kStand : SafetyAction::kHoldStance;
    cause_ = cause;
    hold_since_ = t;
    clear_since_ = -1;
  }
  log(MonitorEvent{t, cause, action_, value, static_cast<std::int16_t>(joint)});
}

msg::SafetyStatus SafetyMonitor::step(const MonitorInput& in) noexcept {
  const TimeNs now = in.now;
  if (last_fresh_ < 0) last_fresh_ = now;  // the clock starts with the monitor
  // Conditions of this step; a cause is counted and logged on its rising edge only, so a
  // persistent fault is one event, not one per millisecond.
  std::array<bool, kCauses> active{};
  std::array<double, kCauses> value{};
  std::array<int, kCauses> joint{};
  joint.fill(-1);
  auto raise = [&](MonitorCause c, double v, int j) {
    const auto i = static_cast<std::size_t>(c);
    if (!active[i]) {
      active[i] = true;
      value[i] = v;
      joint[i] = j;
    }
  };

  double roll = 0.0, pitch = 0.0;
  bool attitude_known = false;
  if (in.snapshot_fresh && in.snapshot != nullptr) {
    const msg::SensorSnapshot& s = *in.snapshot;
    last_fresh_ = now;
    for (std::size_t j = 0; j < msg::kJoints; ++j) {
      const int ji = static_cast<int>(j);
      if (!std::isfinite(s.q[j]) || !std::isfinite(s.dq[j]) || !std::isfinite(s.tau[j])) {
        joint_bad_[j] = true;
        raise(MonitorCause::kNotANumber, 0.0, ji);
        continue;
      }
      // A rate or torque beyond its limit counts once it has lasted limit_samples snapshots: a
      // swing's momentary overshoot is no fault, a runaway is (the hold mid-swing it caused threw
      // the robot off its stance).
      over_velocity_[j] = std::fabs(s.dq[j]) > cfg_.max_joint_velocity ? over_velocity_[j] + 1 : 0;
      over_torque_[j] = cfg_.max_joint_torque[j] > 0 && std::fabs(s.tau[j]) > cfg_.max_joint_torque[j] ? over_torque_[j] + 1 : 0;
      if (over_velocity_[j] >= cfg_.limit_samples) raise(MonitorCause::kJointVelocity, s.dq[j], ji);
      if (over_torque_[j] >= cfg_.limit_samples) raise(MonitorCause::kJointTorque, s.tau[j], ji);
    }
    const auto& imu = s.imu;
    const bool imu_finite = std::isfinite(imu.orientation[0]) && std::isfinite(imu.orientation[1]) &&
                            std::isfinite(imu.orientation[2]) && std::isfinite(imu.orientation[3]) &&
                            finite3(imu.gyro) && finite3(imu.accel);
    if (!imu_finite) {
      raise(MonitorCause::kNotANumber, 0.0, -1);
    } else {
      if (have_imu_ && std::memcmp(&imu, &last_imu_, sizeof imu) == 0) {
        ++imu_same_;
      } else {
        imu_same_ = 0;
      }
      last_imu_ = imu;
      have_imu_ = true;
      if (cfg_.frozen_imu_samples > 0 && imu_same_ >= cfg_.frozen_imu_samples) raise(MonitorCause::kFrozenImu, static_cast<double>(imu_same_), -1);
      roll_pitch(imu.orientation, roll, pitch);
      attitude_known = cfg_.frozen_imu_samples == 0 || imu_same_ < cfg_.frozen_imu_samples;
    }
    if (action_ == SafetyAction::kNone || action_ == SafetyAction::kStand) remember_good_joints(s);
  }
  if (now - last_fresh_ > cfg_.stale_after) raise(MonitorCause::kStaleSnapshot, to_seconds(now - last_fresh_), -1);

  if (in.state != nullptr && in.state->valid) {
    const auto& st = *in.state;
    if (!finite3(st.world_T_base.translation) || !finite3(st.linear_velocity) || !finite3(st.angular_velocity)) {
      raise(MonitorCause::kNotANumber, 0.0, -1);
    } else if (!attitude_known) {
      roll_pitch(st.world_T_base.rotation, roll, pitch);
      attitude_known = std::isfinite(roll) && std::isfinite(pitch);
    }
  }
  if (attitude_known && (std::fabs(roll) > cfg_.max_roll || std::fabs(pitch) > cfg_.max_pitch)) {
    raise(MonitorCause::kAttitude, std::fabs(roll) > cfg_.max_roll ? roll : pitch, -1);
  }
  if (cfg_.depth_timeout > 0 && in.depth != nullptr && in.depth->last_good >= 0 && now - in.depth->last_good > cfg_.depth_timeout) {
    raise(MonitorCause::kBadFrame, to_seconds(now - in.depth->last_good), -1);
  }
  if (cfg_.overrun_streak > 0 && in.control_overrun_streak >= cfg_.overrun_streak) {
    raise(MonitorCause::kOverrunStreak, static_cast<double>(in.control_overrun_streak), -1);
  }

  if (in.stop_requested && stop_asked_ < 0) stop_asked_ = now;
  // At rest: every foot of the tracked reference down and the base slower than rest_speed.
  const auto& rc = in.reference_contact;
  const bool at_rest = rc[0] && rc[1] && rc[2] && rc[3] && in.state != nullptr && in.state->valid &&
                       finite3(in.state->linear_velocity) &&
                       std::hypot(in.state->linear_velocity[0], in.state->linear_velocity[1], in.state->linear_velocity[2]) <
                           cfg_.rest_speed;
  if (stop_asked_ >= 0 && stop_since_ < 0) {
    // Freezing the joints mid-swing (a trot on two feet) or at walking speed threw the robot over:
    // the controller lands the step and stops first, unless something else already holds it.
    const bool held = action_ == SafetyAction::kHoldStance || action_ == SafetyAction::kDamp;
    if (at_rest || held || now - stop_asked_ >= cfg_.stop_wait) stop_since_ = now;
  }
  if (stop_since_ >= 0) raise(MonitorCause::kOperatorStop, to_seconds(now - stop_asked_), -1);

  const SafetyAction before = action_;
  static_assert(kCauses > static_cast<std::size_t>(MonitorCause::kOperatorStop));
  for (std::size_t c = 1; c < kCauses; ++c) {
    if (active[c] && !was_active_[c]) trigger(now, static_cast<MonitorCause>(c), value[c], joint[c]);
    was_active_[c] = active[c];
  }

  const bool settled = attitude_known && now - last_fresh_ <= cfg_.stale_after &&
                       std::fabs(roll) < cfg_.settle_factor * cfg_.max_roll &&
                       std::fabs(pitch) < cfg_.settle_factor * cfg_.max_pitch;
  // A stand whose rate or torque fault has not gone: hold.
  if (action_ == SafetyAction::kStand && now - hold_since_ >= cfg_.stand_timeout &&
      (active[static_cast<std::size_t>(MonitorCause::kJointVelocity)] || active[static_cast<std::size_t>(MonitorCause::kJointTorque)])) {
    action_ = SafetyAction::kHoldStance;
    hold_since_ = now;
    clear_since_ = -1;
    log(MonitorEvent{now, cause_, action_, to_seconds(cfg_.stand_timeout), -1});
  }
  // A hold that begins mid-step: the legs the tracked reference swings go to their nominal
  // joints (the foot under its hip, at standing height), so that the robot holds on four feet
  // rather than on a diagonal with two feet frozen in the air.
  if (action_ == SafetyAction::kHoldStance && before != SafetyAction::kHoldStance) {
    for (std::size_t leg = 0; leg < msg::kLegs; ++leg) {
      if (in.reference_contact[leg]) continue;
      for (std::size_t k = 0; k < msg::kJointsPerLeg; ++k) {
        hold_q_[leg * msg::kJointsPerLeg + k] = cfg_.nominal_q[leg * msg::kJointsPerLeg + k];
      }
    }
  }
  // Resume: a stand or hold whose cause has gone (nothing active), with the robot settled and at
  // rest, for resume_after; an operator stop never resumes.
  if ((action_ == SafetyAction::kHoldStance || action_ == SafetyAction::kStand) && stop_asked_ < 0 && cfg_.resume_after > 0 &&
      resumes_ < cfg_.max_resumes) {
    bool clear = settled && at_rest;
    for (std::size_t c = 1; c < kCauses; ++c) clear = clear && !active[c];
    if (!clear) {
      clear_since_ = -1;
    } else if (clear_since_ < 0) {
      clear_since_ = now;
    } else if (now - clear_since_ >= cfg_.resume_after) {
      ++resumes_;
      log(MonitorEvent{now, cause_, SafetyAction::kNone, to_seconds(now - hold_since_), -1});
      action_ = SafetyAction::kNone;
      cause_ = MonitorCause::kNone;
      clear_since_ = -1;
      joint_bad_.fill(false);
    }
  }
  // Escalation: a hold that has not settled the robot in time (attitude still beyond
  // settle_factor of the limits, or no fresh data to tell) falls back to damping.
  if (action_ == SafetyAction::kHoldStance && now - hold_since_ > cfg_.hold_timeout) {
    if (!settled) {
      action_ = SafetyAction::kDamp;
      log(MonitorEvent{now, cause_, action_, roll, -1});
    }
  }
  // An operator stop damps once its hold has lasted stop_hold, settled or not.
  if (stop_since_ >= 0 && action_ != SafetyAction::kDamp && now - stop_since_ >= cfg_.stop_hold) {
    action_ = SafetyAction::kDamp;
    log(MonitorEvent{now, MonitorCause::kOperatorStop, action_, to_seconds(now - stop_since_), -1});
  }
  msg::SafetyStatus out;
  out.t_sample = in.snapshot != nullptr ? in.snapshot->t_sample : now;
  out.action = action_;
  out.cause = cause_;
  out.triggers = triggers_;
  return out;
}

bool SafetyMonitor::safe_command(msg::JointCommand& out) const noexcept {
  if (action_ == SafetyAction::kNone || action_ == SafetyAction::kStand) return false;
  out.mode = action_ == SafetyAction::kHoldStance ? msg::CommandMode::kActive : msg::CommandMode::kDamp;
  for (std::size_t j = 0; j < msg::kJoints; ++j) {
    out.q[j] = hold_q_[j];
    out.dq[j] = 0.0;
    out.tau_ff[j] = 0.0;
    const bool hold = action_ == SafetyAction::kHoldStance && !joint_bad_[j];
    out.kp[j] = hold ? cfg_.hold_kp[j] : 0.0;
    out.kd[j] = hold ? cfg_.hold_kd[j] : cfg_.damp_kd[j];
  }
  return true;
}

std::size_t SafetyMonitor::events(std::array<MonitorEvent, kLogCapacity>& out) const noexcept {
  const std::size_t n = logged_ < kLogCapacity ? static_cast<std::size_t>(logged_) : kLogCapacity;
  const std::uint64_t first = logged_ - n;
  for (std::size_t i = 0; i < n; ++i) out[i] = log_[(first + i) % kLogCapacity];
  return n;
}

}  // namespace quadpips::control
