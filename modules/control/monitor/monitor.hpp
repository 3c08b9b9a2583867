#pragma once
// Safety monitor (paper Sec. VII-A, "reference trajectory publication monitoring"): watches the
// sensors, the state estimate and the executive for abnormal roll/pitch, joint velocity or torque,
// a NaN anywhere, a stale snapshot, a frozen IMU or a streak of control overruns. A joint past its
// rate or torque limit, with the sensors and the estimate healthy, or no good depth frame for
// `depth_timeout` (the perception has nothing new to plan on), asks the controller to stand
// (kStand: the swings in progress land, then all feet down; freezing the joints mid-trot threw
// ANYmal C over); if it lasts `stand_timeout`, or any other cause triggers, it aborts the reference
// and holds the stance (stiff joint PD at the joints' last good positions, closed by the motor
// drivers themselves, so it holds even without fresh sensor data); if the hold does not settle
// the robot within `hold_timeout` it damps (kp = 0). A transient fault resumes: once no cause has
// been active and the robot has been settled and at rest (every foot of the tracked reference
// down, the base slower than `rest_speed`) for `resume_after`, the action returns to none and the
// controller walks on (at most `max_resumes` times; after that, and with resume_after = 0, the
// action latches until reset()). Every trigger is counted per cause and logged with its time and value. An operator stop
// (MonitorInput::stop_requested) is the orderly end of a run: let the controller finish the step
// in progress and come to rest (the reference it tracks has every foot down and the base is
// slower than `rest_speed`; `stop_wait` at most), hold that stance, damp after `stop_hold`
// whatever the attitude, and stay damped (reset() does not undo it).
//
// Real-time: step() allocates nothing, locks nothing, throws nothing.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "common/msg/messages.hpp"

namespace quadpips::control {

struct MonitorConfig {
  double max_roll = 0.6;              // rad
  double max_pitch = 0.6;             // rad
  double max_joint_velocity = 25.0;   // rad/s
  msg::Joints max_joint_torque{};     // Nm (per joint, from the robot's effort limits)
  std::uint32_t limit_samples = 1;    // consecutive snapshots beyond a rate or torque limit that count
  TimeNs stale_after = 20 * kNsPerMs; // no new snapshot for this long
  std::uint32_t frozen_imu_samples = 50;  // identical IMU samples in a row
  std::uint32_t overrun_streak = 10;  // consecutive control-group overruns
  TimeNs hold_timeout = 1000 * kNsPerMs;  // hold must settle (attitude back in range) by then
  TimeNs stop_wait = 1000 * kNsPerMs;  // an operator stop waits this long at most for the robot at rest
  double rest_speed = 0.05;           // m/s: "at rest" (a stop, a resume): the base slower than this
  TimeNs stop_hold = 1000 * kNsPerMs;  // then holds the stance this long, then damps
  TimeNs stop_damp = 500 * kNsPerMs;   // and is over (stopped()) once it has damped this long
  double settle_factor = 0.5;         // "settled": roll/pitch below this share of the limits
  TimeNs stand_timeout = 200 * kNsPerMs;  // a rate or torque fault still active after this holds
  TimeNs depth_timeout = 0;           // no good depth frame for this long: kBadFrame, stand (0: off)
  TimeNs resume_after = 0;            // a stand or hold resumes once clear, settled and at rest this long (0: latch)
  std::uint32_t max_resumes = 0;      // resumes per run; the action after the last one latches
  msg::Joints hold_kp{};              // stiff stance hold
  msg::Joints hold_kd{};
  msg::Joints damp_kd{};              // damping after a failed hold
  msg::Joints nominal_q{};            // fallback joint targets where a reading is unusable
};

// The robot's monitor tunables of config/control.yaml (robots.<robot>.monitor, README-control.md);
// the caller turns the factors into MonitorConfig limits with the robot's URDF limits. A missing
// block keeps these defaults; a bad key is a config::ConfigError naming file, line and key.
struct MonitorTunables {
  double joint_velocity_factor = 1.2;  // max_joint_velocity = this x the fastest joint's URDF rate limit
  double joint_torque_factor = 1.05;   // max_joint_torque = this x each joint's effort limit
  std::uint32_t limit_samples = 10;    // MonitorConfig::limit_samples (snapshots)
  double resume_after = 0.0;           // s, MonitorConfig::resume_after (0: a hold latches)
  double depth_timeout = 0.0;          // s, MonitorConfig::depth_timeout (0: off)
  std::uint32_t max_resumes = 0;       // MonitorConfig::max_resumes
};
MonitorTunables load_monitor_tunables(const std::string& file, std::string_view robot);

// What the monitor looks at in one step.
struct MonitorInput {
  TimeNs now = 0;
  bool snapshot_fresh = false;           // read_sensors delivered a new snapshot this step
  const msg::SensorSnapshot* snapshot = nullptr;  // newest snapshot (may be old)
  const msg::BaseState* state = nullptr;          // newest estimate (may be null / invalid)
  std::uint32_t control_overrun_streak = 0;       // from the executive's accounting
  bool stop_requested = false;  // the operator asked to stop: at rest, hold the stance; damp after stop_hold
  // The contacts of the reference the controller tracks (ControlStatus::contact): an operator
  // stop holds the stance once they are all down, not a trot's two feet mid-swing.
  std::array<bool, msg::kLegs> reference_contact{true, true, true, true};
  const msg::DepthHealth* depth = nullptr;  // the camera's health check (null: no camera)
};

struct MonitorEvent {
  TimeNs t = 0;
  msg::MonitorCause cause = msg::MonitorCause::kNone;
  msg::SafetyAction action = msg::SafetyAction::kNone;
  double value = 0;      // the offending value (angle, velocity, age in s, ...)
  std::int16_t joint = -1;  // the joint concerned, where one is
};

const char* cause_name(msg::MonitorCause c);
const char* action_name(msg::SafetyAction a);

class SafetyMonitor {
 public:
  static constexpr std::size_t kLogCapacity = 64;
  static constexpr std::size_t kCauses = 12;  // MonitorCause values

  explicit SafetyMonitor(const MonitorConfig& cfg);

  // Checks one step; returns the current action (latched).
  msg::SafetyStatus step(const MonitorInput& in) noexcept;

  // The command that enforces the current action (kHoldStance / kDamp); for kNone and kStand the
  // caller's controller command stands and this returns false.
  bool safe_command(msg::JointCommand& out) const noexcept;

  // Operator reset after the cause is gone: back to kNone, counters kept.
  void reset() noexcept;

  msg::SafetyAction action() const { return action_; }
  bool stopping() const { return stop_asked_ >= 0; }
  // The operator stop has held and damped for its whole time at `now`: the run may end.
  bool stopped(TimeNs now) const { return stop_since_ >= 0 && now - stop_since_ >= cfg_.stop_hold + cfg_.stop_damp; }
  std::uint64_t count(msg::MonitorCause c) const { return counts_[static_cast<std::size_t>(c)]; }
  std::uint64_t triggers() const { return triggers_; }
  std::uint64_t resumes() const { return resumes_; }
  // Events oldest first; at most kLogCapacity are kept (older ones are overwritten, counted).
  std::size_t events(std::array<MonitorEvent, kLogCapacity>& out) const noexcept;

 private:
  void trigger(TimeNs t, msg::MonitorCause cause, double value, int joint) noexcept;
  void log(const MonitorEvent& e) noexcept;  // into the ring of the last kLogCapacity events
  void remember_good_joints(const msg::SensorSnapshot& s) noexcept;

  MonitorConfig cfg_;
  msg::SafetyAction action_ = msg::SafetyAction::kNone;
  msg::MonitorCause cause_ = msg::MonitorCause::kNone;
  TimeNs hold_since_ = 0;   // since when the action is kStand or kHoldStance
  TimeNs clear_since_ = -1;  // holding: since when nothing is active and the robot is settled (-1: not)
  std::uint64_t resumes_ = 0;
  TimeNs stop_asked_ = -1;  // when the operator stop was first seen (-1: none)
  TimeNs stop_since_ = -1;  // when its hold began (-1: not yet)
  TimeNs last_fresh_ = -1;
  std::uint32_t imu_same_ = 0;
  msg::ImuSample last_imu_{};
  bool have_imu_ = false;
  msg::Joints hold_q_{};  // joint targets of the hold
  std::array<bool, msg::kJoints> joint_bad_{};  // joints whose readings are unusable
  std::array<std::uint32_t, msg::kJoints> over_velocity_{}, over_torque_{};  // consecutive snapshots beyond
  std::array<bool, kCauses> was_active_{};
  std::array<std::uint64_t, kCauses> counts_{};
  std::uint64_t triggers_ = 0;
  std::array<MonitorEvent, kLogCapacity> log_{};
  std::uint64_t logged_ = 0;
};

}  // namespace quadpips::control
