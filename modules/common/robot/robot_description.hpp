#pragma once
// Robot description: the robot YAML (config/robots/<robot>.yaml, keys in config/robots/README.md)
// plus the URDF it names, parsed with urdfdom and checked once at start-up. Joint order is LF, RF,
// LH, RH with hip abduction (HAA), hip flexion (HFE), knee (KFE) per leg (docs/architecture.md sec 4).
// Only the kinematics needed to place the feet live here; the rigid-body model (Jacobians, mass
// matrix, ...) lives in modules/control/model.
#include <Eigen/Geometry>

#include <array>
#include <cstddef>
#include <string>

namespace quadpips::robot {

inline constexpr std::size_t kNumLegs = 4;
inline constexpr std::size_t kJointsPerLeg = 3;
inline constexpr std::size_t kNumJoints = kNumLegs * kJointsPerLeg;

// From the URDF <limit>: position [rad], speed [rad/s], torque [N m].
struct JointLimits {
  double q_min = 0.0, q_max = 0.0, dq_max = 0.0, tau_max = 0.0;
};

// Depth camera rigidly mounted on the base.
struct CameraMount {
  std::string parent;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // camera centre in the base frame [m]
  double pitch = 0.0;  // [rad], positive pitches the optical axis down
  int width = 0, height = 0;
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;  // pinhole intrinsics [px]
  double rate_hz = 0.0, min_range = 0.0, max_range = 0.0;

  // Pose of the camera optical frame (x right, y down, z forward; docs/architecture.md sec 4) in the
  // base frame (x forward, y left, z up): p_base = base_T_camera() * p_camera.
  Eigen::Isometry3d base_T_camera() const;
};

// One leg's path through the URDF tree, base to foot centre: each segment is the joint's fixed
// origin in its parent link, then (if `joint` >= 0) a rotation by q[joint] about `axis`.
struct LegChain {
  static constexpr std::size_t kMaxSegments = 8;
  struct Segment {
    Eigen::Isometry3d parent_T_joint = Eigen::Isometry3d::Identity();
    Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
    int joint = -1;  // index into the 12 joints; -1 for a fixed joint
  };
  std::array<Segment, kMaxSegments> segments{};
  std::size_t count = 0;
};

struct RobotDescription {
  std::string name, urdf_path, urdf_xml, base_link;  // urdf_path resolved; urdf_xml its text
  std::array<std::string, kNumJoints> joint_names;
  std::array<std::string, kNumLegs> foot_links;
  std::array<JointLimits, kNumJoints> limits{};
  double foot_radius = 0.0;  // [m]
  std::array<double, kNumJoints> nominal_joints{};  // standing posture [rad]
  double nominal_base_height = 0.0;  // base origin over flat ground at the nominal posture [m]
  std::array<double, kJointsPerLeg> kp{}, kd{};  // standing joint PD, per leg joint [N m/rad], [N m s/rad]
  double joint_damping = 0.0, armature = 0.0, joint_friction = 0.0, foot_friction = 0.0;  // sim
  // sim: MuJoCo's frictional-to-normal impedance ratio of the foot contacts (impratio; 1 is
  // MuJoCo's default, under which a loaded foot creeps below its friction limit).
  double contact_impratio = 1.0;
  CameraMount camera;
  double total_mass = 0.0;  // sum of the URDF link masses [kg]
  std::array<LegChain, kNumLegs> legs{};  // filled by load_robot()

  // Foot centres in the base frame at joint angles q (12, YAML joint order). Allocation-free.
  std::array<Eigen::Vector3d, kNumLegs> foot_positions(const std::array<double, kNumJoints>& q) const;
};

// Reads and validates a robot YAML and its URDF. Any problem throws quadpips::config::ConfigError
// naming the file, the key and what is wrong. Start-up only.
RobotDescription load_robot(const std::string& yaml_path);

}  // namespace quadpips::robot
