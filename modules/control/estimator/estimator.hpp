#pragma once
// State estimator (Control I, item 4): a linear Kalman filter of base position, base velocity and
// the four foot positions in the world, from the IMU and leg kinematics, contact-aided (as in
// legged_control and the MIT Cheetah). Orientation and angular velocity are taken from the IMU.
//
//   state x = [p (3), v (3), p_foot_1..4 (12)]                         world frame
//   predict: p += v dt + 1/2 a dt^2, v += a dt, a = R a_imu + g;  feet held (random walk,
//            large for swing feet so they follow the measurements)
//   measure: p_foot_i - p = R r_i            (r_i: foot in the base frame, kinematics)
//            v = -R (w x r_i + dr_i)         (stance feet do not slip)
//            p_foot_i,z = ground height      (stance feet on the ground, optional)
// Kinematic measurements of swing feet get a huge variance, so swing feet simply track the legs.
// A ground-truth mode passes the simulation's ground truth through (the paper's simulation).
// The IMU is taken to sit at the base origin (both robots' IMUs are within a few cm of it).
//
// Real-time: fixed-size Eigen matrices, no allocation per step.
#include <Eigen/Core>
#include <array>
#include <memory>

#include "common/msg/messages.hpp"
#include "control/model/model.hpp"

namespace quadpips::control {

struct EstimatorConfig {
  double imu_accel_noise = 0.1;        // m/s^2 (process noise on v)
  double imu_position_noise = 0.02;    // process noise on p per step (m, scaled by dt)
  double foot_process_noise = 0.002;   // stance foot random walk (m per step)
  double swing_process_noise = 1000.0; // swing feet follow the kinematics
  double foot_position_noise = 0.002;  // kinematic foot position measurement (m)
  double foot_velocity_noise = 0.05;   // stance foot non-slip velocity measurement (m/s)
  double foot_height_noise = 0.005;    // stance foot height measurement (m)
  bool use_foot_height = true;         // measure stance-foot height against `ground_height`
  double ground_height = 0.0;          // m, height of the floor the robot starts on
  double gravity = 9.81;
};

struct EstimatorInput {
  TimeNs t_sample = 0;
  double dt = 0.001;                               // since the previous step, s
  msg::ImuSample imu{};                            // orientation world_R_base, gyro, accel (base)
  std::array<Eigen::Vector3d, msg::kLegs> foot_in_base{};      // kinematics r_i
  std::array<Eigen::Vector3d, msg::kLegs> foot_vel_in_base{};  // kinematics dr_i = J_i dq
  std::array<bool, msg::kLegs> contact{};          // from the gait schedule or foot sensors
  msg::Joints q{};
  msg::Joints dq{};
};

class StateEstimator {
 public:
  static constexpr int kN = 18;
  using StateVec = Eigen::Matrix<double, kN, 1>;
  using StateMat = Eigen::Matrix<double, kN, kN>;

  explicit StateEstimator(const EstimatorConfig& cfg);

  // Starts the filter at a known base position (and the feet from the kinematics).
  void reset(const Eigen::Vector3d& base_position, const EstimatorInput& in);

  // One Kalman predict + update; fills `out` (valid once reset or after the first step).
  void step(const EstimatorInput& in, msg::BaseState& out) noexcept;

  // Ground-truth mode: the simulation's state, passed through in the same message.
  static void from_ground_truth(const msg::GroundTruth& gt, const EstimatorInput& in, msg::BaseState& out) noexcept;

  const StateVec& state() const { return x_; }
  const StateMat& covariance() const { return P_; }

 private:
  EstimatorConfig cfg_;
  StateVec x_ = StateVec::Zero();
  StateMat P_ = StateMat::Identity();
  bool initialised_ = false;
};

// Leg odometry for the filter from the rigid-body model: per foot, the point of the foot sphere
// that was lowest (the contact point: sphere centre minus the radius along the contact normal,
// world z) when the foot last touched down, held fixed on the foot link through the stance, in
// base coordinates, and its velocity from the joint rates. The sphere rolls while the leg turns
// over it, so its centre and its lowest point move along the ground by radius x the link's
// rotation (about a centimetre per stance of a walking Go2); the touched-down point does not, so
// the filter's no-slip measurement holds. Its height is taken from the lowest point (the held
// point rises by r (1 - cos theta) as the link turns by theta, e.g. through a stand-up). With
// these, the filter's ground_height is the terrain's.
class LegOdometry {
 public:
  LegOdometry(const model::RigidBodyModel& model, double foot_radius);
  ~LegOdometry();
  LegOdometry(const LegOdometry&) = delete;
  LegOdometry& operator=(const LegOdometry&) = delete;

  // Fills in.foot_in_base and in.foot_vel_in_base from in.q, in.dq, in.imu (orientation, gyro)
  // and in.contact (a foot not in contact takes its lowest point afresh). Allocation-free.
  void compute(EstimatorInput& in) noexcept;

 private:
  const model::RigidBodyModel& model_;
  double radius_;
  std::unique_ptr<model::ModelData> d_;
  std::array<Eigen::Vector3d, msg::kLegs> sole_{};  // the contact point in the foot link's frame
  std::array<bool, msg::kLegs> was_contact_{};
};

}  // namespace quadpips::control
