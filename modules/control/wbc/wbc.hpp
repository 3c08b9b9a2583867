#pragma once
// Whole-body controller (paper Sec. VII-C, after Bellicoso et al. 2016): a hierarchy of QPs over
// the generalised accelerations and the stance-foot contact forces, x = [vdot (18), f_stance (3
// per stance foot)]; joint torques follow from the floating-base equations of motion,
//   tau = M_j vdot + h_j - J_j' f          (the actuated rows)
// Priorities (each level optimal in the null space of the equalities above it, never violating
// the inequalities above it):
//   1. floating-base equations of motion (unactuated rows), no stance-foot motion,
//      torque limits, joint rate limits, friction pyramids (0 <= f_n <= f_max, |f_t| <= mu f_n);
//   2. base linear/angular acceleration tracking (PD on pose and twist) and swing-foot
//      acceleration tracking (PD on the swing trajectory);
//   3. contact-force tracking (the MPC's forces) and regularisation.
// A weighted single-QP variant (all tasks in one cost, weights 1e4 / 1e2 / 1) is kept for
// comparison. Output: joint torques plus PD feed-through targets for the HAL.
//
// Real-time: every matrix has a fixed maximum size; step() does not allocate.
#include <Eigen/Core>
#include <array>
#include <memory>

#include "common/msg/messages.hpp"
#include "control/model/model.hpp"
#include "control/qp/qp.hpp"

namespace quadpips::control {

struct WbcConfig {
  double friction = 0.6;              // mu of the friction pyramid
  double max_normal_force = 1000.0;   // N per foot
  std::array<double, msg::kJoints> torque_limit{};  // N m (the robot's effort limits)
  // rad/s (the robot's velocity limits; 0: none), a hard inequality of priority 1 on the rate
  // one horizon ahead: |dq + ddq h| <= limit.
  std::array<double, msg::kJoints> joint_velocity_limit{};
  double velocity_limit_horizon = 0.02;  // s, h
  Eigen::Vector3d kp_base_linear{400, 400, 400};    // 1/s^2
  Eigen::Vector3d kd_base_linear{40, 40, 40};       // 1/s
  Eigen::Vector3d kp_base_angular{900, 900, 900};
  Eigen::Vector3d kd_base_angular{60, 60, 60};
  double kp_swing = 900.0, kd_swing = 60.0;
  double force_weight = 1e-2;         // level 3: contact-force tracking
  double regularisation = 1e-6;       // level 3 (and every level's z): keeps the QPs strictly convex
  // PD feed-through to the HAL around the WBC's joint targets (the motor drivers close it at
  // their own rate): small gains, the torque carries the motion.
  double kp_feedthrough = 0.0, kd_feedthrough = 1.0;
  bool hierarchical = true;           // false: the weighted single QP
  // The drives' viscous damping (N m s/rad) and Coulomb friction (N m), which the rigid-body
  // model leaves out, compensated in the feed-forward torque along the reference joint rates:
  //   tau_ff += damping dq_ref + friction tanh(dq_ref / friction_velocity)
  // (the robot YAML's sim.joint_damping / sim.joint_friction: MuJoCo's joint damping and
  // frictionloss in the simulation). Zero: no compensation.
  double joint_damping = 0.0;
  double joint_friction = 0.0;
  double friction_velocity = 0.05;    // rad/s, smoothing of the Coulomb term
};

// What the WBC tracks in one step (world frame unless stated).
struct WbcReference {
  Eigen::Vector3d base_position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond base_orientation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d base_linear_velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d base_angular_velocity = Eigen::Vector3d::Zero();  // world
  Eigen::Vector3d base_linear_acceleration = Eigen::Vector3d::Zero();
  Eigen::Vector3d base_angular_acceleration = Eigen::Vector3d::Zero();
  std::array<bool, msg::kLegs> contact{true, true, true, true};
  std::array<Eigen::Vector3d, msg::kLegs> foot_position{};      // swing feet
  std::array<Eigen::Vector3d, msg::kLegs> foot_velocity{};
  std::array<Eigen::Vector3d, msg::kLegs> foot_acceleration{};
  std::array<Eigen::Vector3d, msg::kLegs> contact_force{};      // stance feet, e.g. from the MPC
  std::array<Eigen::Vector3d, msg::kLegs> surface_normal{};     // stance feet; zero: world z
  msg::Joints joint_position{};  // feed-through targets (e.g. the stance posture)
  msg::Joints joint_velocity{};
};

enum class WbcStatus : std::uint8_t { kOk = 0, kTorqueLimitsRelaxed, kFailed };

struct WbcOutput {
  WbcStatus status = WbcStatus::kFailed;
  model::VelocityVector vdot = model::VelocityVector::Zero();
  std::array<Eigen::Vector3d, msg::kLegs> force{};  // world, zero for swing feet
  msg::Joints tau{};
  int qp_iterations = 0;
};

class WholeBodyController {
 public:
  WholeBodyController(const model::RigidBodyModel& model, const WbcConfig& cfg);
  ~WholeBodyController();

  // One control step at the measured state (q, v in the model's coordinates).
  const WbcOutput& step(const model::ConfigVector& q, const model::VelocityVector& v, const WbcReference& ref) noexcept;
  // The joint command for the HAL: tau_ff = the WBC torques, with PD feed-through.
  void command(const WbcReference& ref, msg::JointCommand& out) const noexcept;

  const model::ModelData& model_data() const { return *data_; }
  const WbcConfig& config() const { return cfg_; }

 private:
  struct Work;
  const model::RigidBodyModel& model_;
  WbcConfig cfg_;
  std::unique_ptr<model::ModelData> data_;
  std::unique_ptr<Work> w_;
  WbcOutput out_;
};

// The model state from a BaseState (estimator output): q (19) and v (18) in the model's
// conventions (base linear velocity in world axes, angular velocity in base axes).
void state_to_model(const msg::BaseState& s, model::ConfigVector& q, model::VelocityVector& v) noexcept;

}  // namespace quadpips::control
