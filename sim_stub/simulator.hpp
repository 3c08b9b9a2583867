#pragma once
// sim_stub: a deterministic MuJoCo simulation of one robot on one benchmark world (issue 3).
//
//   Simulator sim(load_robot("config/robots/go2.yaml"), load_world("config/worlds/go2/ramp.yaml"), {});
//   sim.set_command(sim.standing_command());
//   sim.step();                       // one control period (1 ms) of physics
//   sim.read_sensors(snapshot);       // encoders, IMU (seeded noise)
//   sim.render_depth(image, &labels); // the depth camera, by ray casting against the terrain
//   sim.judge().verdict();            // success | fell | off_terrain | timeout
//
// The robot is compiled from its URDF (urdfdom -> MJCF, see mjcf.hpp) with a torque motor per joint
// limited to the URDF effort; the joint command (tau_ff + kp (q - q_m) + kd (dq - dq_m)) is
// evaluated at every physics step, as a motor driver does. A trial (reset) jitters the start by
// the world's trial ranges, places the feet on the terrain, lets the robot settle for
// settle_time under the standing command, then starts the clock at t = 0.
//
// Determinism: one thread, fixed dt, no wall clock; all randomness from Rng streams of the seed.
// The same robot, world, options, seed and command sequence give bit-identical states
// (state_hash) in any run of the same build.
#include <mujoco/mujoco.h>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/math/se3.hpp"
#include "common/msg/messages.hpp"
#include "common/robot/robot_description.hpp"
#include "sim_stub/depth_camera.hpp"
#include "sim_stub/judge.hpp"
#include "sim_stub/rng.hpp"
#include "sim_stub/terrain.hpp"
#include "sim_stub/world.hpp"

namespace quadpips::sim {

// IMU at the base origin, axes of the base frame.
struct ImuNoise {
  double gyro_sigma = 0.005;         // rad/s white noise
  double gyro_bias = 0.01;           // rad/s, per-trial constant bias, uniform +-
  double accel_sigma = 0.05;         // m/s^2
  double accel_bias = 0.05;          // m/s^2
  double orientation_sigma = 0.002;  // rad, per axis
  double orientation_bias = 0.005;   // rad, per axis
};

struct EncoderNoise {
  double q_sigma = 2e-4;   // rad
  double dq_sigma = 0.02;  // rad/s
  double tau_sigma = 0.05; // N m
};

struct SimOptions {
  std::uint64_t seed = 1;
  double physics_dt = 0.001;   // s: 0.001 or 0.0005; must divide control_dt
  double control_dt = 0.001;   // s: one step()
  bool noise = true;           // sensor noise (encoders, IMU, depth); false: exact readings
  double foot_friction = -1.0; // < 0: the robot YAML's sim.foot_friction
  double settle_time = 0.5;    // s of standing before t = 0
  // MuJoCo's frictional/normal contact impedance ratio (MjcfOptions::impratio): 1 is MuJoCo's
  // default; 5 stops the loaded feet creeping (ANYmal C's especially) under tangential load.
  double impratio = 1.0;
  ImuNoise imu{};
  EncoderNoise encoders{};
  DepthNoise depth{};          // depth.enabled is ANDed with `noise`
  JudgeOptions judge{};
};

class Simulator {
 public:
  Simulator(robot::RobotDescription robot, World world, const SimOptions& opt);
  static std::unique_ptr<Simulator> from_files(const std::string& robot_yaml, const std::string& world_yaml,
                                               const SimOptions& opt);
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  // A new trial from `seed`: start jitter, placement, settling; the clock restarts at 0.
  void reset(std::uint64_t seed);
  // A trial that starts from the joint angles `q` instead of the nominal stance (e.g. legs folded:
  // the robot lying on the terrain): the start jitter of reset(seed), the robot dropped from just
  // above the terrain (every collision geom clear of it) and settled for settle_time under a joint
  // PD (the robot's gains, no feed-forward) holding `q`; the clock restarts at 0. The judge is
  // suspended (a lying torso touches the ground) until arm_judge(). The hold stays the command
  // until set_command().
  void reset_to_joints(std::uint64_t seed, const msg::Joints& q);
  // Starts judging the trial from time() (after a stand-up); a no-op when it already judges.
  void arm_judge();
  bool judge_armed() const { return judge_armed_; }
  // A push: adds dv (world, m/s) to the base's linear velocity and dw (base axes, rad/s) to its
  // angular velocity, at once, before the next step(). The state stays consistent (the next
  // physics step recomputes everything velocity-dependent).
  void apply_base_velocity_change(const Eigen::Vector3d& dv, const Eigen::Vector3d& dw = Eigen::Vector3d::Zero());

  // Held until the next call. A command with a non-finite value is refused (returns false) and
  // the previous one stands.
  bool set_command(const msg::JointCommand& cmd);
  // One control period of physics; judges the trial at its end. Real-time safe.
  void step();
  TimeNs time() const { return time_; }
  TimeNs control_period() const { return control_ns_; }

  // Joint PD to the nominal stance, plus the feed-forward torques that hold the robot's weight
  // evenly on its feet there (static equilibrium computed by MuJoCo at the nominal pose).
  const msg::JointCommand& standing_command() const { return standing_; }

  // Sensors at time(), with noise when enabled.
  void read_sensors(msg::SensorSnapshot& out);
  void ground_truth(msg::GroundTruth& out) const;
  math::Pose base_pose() const;
  math::Pose camera_pose() const;  // world_T_camera, optical frame, from the true base pose
  // Renders the depth camera at time() (labels may be null). Real-time safe.
  void render_depth(msg::DepthImage& out, msg::LabelImage* labels);

  const TrialJudge& judge() const { return judge_; }
  // The verdict and progress curve as JSON, with robot, world and seed.
  std::string trial_json() const;
  // FNV-1a over the bits of time, qpos, qvel, qacc and ctrl.
  std::uint64_t state_hash() const;

  const robot::RobotDescription& robot() const { return robot_; }
  const World& world() const { return world_; }
  const TerrainScene& terrain() const { return *terrain_; }
  DepthCamera& camera() { return *camera_; }
  const mjModel* model() const { return m_; }
  const mjData* data() const { return d_; }
  std::uint64_t seed() const { return seed_; }
  const msg::Joints& applied_torque() const { return applied_; }
  // MuJoCo geom ids of each foot's collision sphere(s) (first one), LF, RF, LH, RH.
  const std::array<int, msg::kLegs>& foot_geoms() const { return foot_geom_; }
  // MuJoCo warnings since the model was made (constraint or contact buffers full, bad qacc, ...):
  // zero in every healthy run.
  int warnings() const;
  // Name of a world entry of terrain() ("ground" or the geom's name).
  std::string terrain_name(int terrain) const;

 private:
  void compile(const SimOptions& opt);
  void compute_standing();
  void begin_trial(std::uint64_t seed);           // seeded streams, biases and start of a trial
  void settle(const msg::JointCommand& cmd);      // settle_time of physics under cmd; clock to 0
  void arm_judge_now();
  void apply_command();
  void physics_steps(int n);
  void judge_tick();

  robot::RobotDescription robot_;
  World world_;
  SimOptions opt_;
  mjModel* m_ = nullptr;
  mjData* d_ = nullptr;
  std::unique_ptr<TerrainScene> terrain_;
  std::unique_ptr<DepthCamera> camera_;
  TrialJudge judge_;

  std::array<int, msg::kJoints> qadr_{}, vadr_{};
  int base_body_ = -1;
  std::array<int, msg::kLegs> foot_body_{}, foot_geom_{};
  std::vector<int> geom_terrain_;  // MuJoCo geom id -> terrain entry, -1 for robot geoms
  std::vector<int> geom_leg_;      // MuJoCo geom id -> leg whose foot it is, -1 otherwise
  std::vector<char> geom_base_;    // MuJoCo geom id -> belongs to the base body
  Eigen::Isometry3d base_T_camera_ = Eigen::Isometry3d::Identity();

  msg::JointCommand cmd_{};
  msg::JointCommand standing_{};
  msg::Joints applied_{};
  std::array<double, msg::kLegs> foot_force_{};
  TimeNs time_ = 0;
  TimeNs control_ns_ = kNsPerMs;
  int substeps_ = 1;
  bool step1_done_ = false;
  bool judge_armed_ = true;
  std::uint64_t seed_ = 0;
  std::uint64_t seq_ = 0;
  Rng enc_rng_, imu_rng_;
  Eigen::Vector3d gyro_bias_ = Eigen::Vector3d::Zero(), accel_bias_ = Eigen::Vector3d::Zero(),
                  orient_bias_ = Eigen::Vector3d::Zero();
  double start_x_ = 0, start_y_ = 0, start_yaw_ = 0;
};

}  // namespace quadpips::sim
