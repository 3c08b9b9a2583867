#pragma once
// Stand-up and hand-over to the whole-body controller (the `wbc` row's start-up, Control I):
//   1. joint space: a PD on a smoothstep from the measured posture to the nominal one over
//      `duration` (zero velocity at both ends), with the static feed-forward torques that hold
//      the weight at the nominal stance blended in along the same smoothstep;
//   2. once the blend is complete and the base stands above handover_height_ratio x its nominal
//      height, the hierarchical WBC holds the stance: base at the nominal height over where it
//      stood up, level, at the yaw it stood up with.
// A robot that is already standing (a simulated trial starts settled) skips step 1.
//
//   StandUp su(model, robot, StandUpConfig{}, wbc);
//   su.step(state, cmd);   // 1 kHz: state from the estimator, cmd to the HAL
//   su.balancing();        // true once the WBC holds the stance; su.reference() is its target
//
// Real-time: step() does not allocate.
#include <cstdint>

#include "common/msg/messages.hpp"
#include "common/robot/robot_description.hpp"
#include "control/model/model.hpp"
#include "control/wbc/wbc.hpp"

namespace quadpips::control {

struct StandUpConfig {
  double duration = 1.5;                // s of the joint-space stand-up
  double handover_height_ratio = 0.8;   // of the nominal base height, to hand over to the WBC
  double already_standing_ratio = 0.9;  // at the first step: above this, balance at once
};

// Joint torques holding the robot's weight evenly on its four feet at the nominal posture and
// height, base level (static equilibrium of the rigid-body model, least-norm foot forces).
msg::Joints static_stance_torques(const model::RigidBodyModel& model, const robot::RobotDescription& robot);

// The legs folded under the base, as a robot lies on the floor before standing up: each knee
// 0.2 rad short of its folding limit (the side its nominal angle bends to), the hip flexion scaled
// with the knee so the foot stays under the hip, abduction nominal. Within the joint limits.
msg::Joints folded_posture(const robot::RobotDescription& robot);

class StandUp {
 public:
  StandUp(const model::RigidBodyModel& model, const robot::RobotDescription& robot, const StandUpConfig& cfg,
          WholeBodyController& wbc);

  // Restarts from the measured posture at the next step().
  void restart() noexcept { t0_ = -1; balancing_ = false; }
  // One control step at the state estimate; fills the joint command.
  void step(const msg::BaseState& state, msg::JointCommand& cmd) noexcept;

  bool balancing() const { return balancing_; }
  TimeNs handover_time() const { return t_handover_; }
  // The WBC's stance target (valid once balancing()); callers may edit it (e.g. the MPC's).
  WbcReference& reference() { return ref_; }
  const WbcOutput& wbc_output() const { return *out_; }
  std::uint64_t wbc_failures() const { return failures_; }
  const msg::Joints& stance_torques() const { return tau_hold_; }

 private:
  const robot::RobotDescription& robot_;
  StandUpConfig cfg_;
  WholeBodyController& wbc_;
  WbcReference ref_{};
  msg::Joints start_{}, tau_hold_{};
  model::ConfigVector q_ = model::ConfigVector::Zero();
  model::VelocityVector v_ = model::VelocityVector::Zero();
  WbcOutput idle_{};  // wbc_output() before the WBC's first step
  const WbcOutput* out_ = &idle_;
  TimeNs t0_ = -1, t_handover_ = -1;
  bool balancing_ = false;
  std::uint64_t failures_ = 0;
};

}  // namespace quadpips::control
