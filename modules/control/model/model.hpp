#pragma once
// Rigid-body model of the floating-base quadruped (docs/architecture.md section 6), built from the
// URDF with urdfdom: forward kinematics of the feet and the camera, foot Jacobians and
// J-dot v, the joint-space mass matrix (composite rigid body algorithm), bias forces (recursive
// Newton-Euler), centre of mass, and the centroidal momentum matrix A(q) with A-dot v (Orin,
// Goswami and Lee 2013). Spatial algebra in Featherstone's body coordinates, fixed-size Eigen
// types, no allocation after construction. MuJoCo is the oracle in the tests.
//
// Generalised coordinates (identical to a MuJoCo free joint followed by the 12 hinges, so
// MuJoCo's qpos/qvel/qacc/qfrc map onto these one to one, with no conversion):
//   q (19) = [ p (3): base origin in world,
//              quat (4): base orientation, world_R_base, order (w, x, y, z),
//              joint angles (12) in the order given (LF, RF, LH, RH; HAA, HFE, KFE) ]
//   v (18) = [ base origin linear velocity, in WORLD axes (3),
//              base angular velocity, in BASE axes (3),
//              joint rates (12) ]
//   vdot (18) is the time derivative of v; generalised forces pair with v (power = tau' v),
//   so the base's first three entries are a world-frame force and the next three a
//   base-frame moment about the base origin.
// Equations of motion:  M(q) vdot + h(q, v) = S' tau + sum_i J_i' f_i,  h = C(q, v) v + g(q).
// Jacobians map v to WORLD-frame velocities: rows [linear (3); angular (3)] (mj_jac's jacp,
// jacr). Centroidal momentum h_G = A(q) v = [linear momentum; angular momentum about the centre
// of mass], both in world axes, and d/dt h_G = A vdot + (A-dot v).
//
// Links joined by fixed joints (feet, sensors) are merged into their moving parent body; any
// URDF link can still be used as a frame. Only revolute, continuous and prismatic joints move.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <string>
#include <string_view>
#include <vector>

namespace quadpips::control::model {

inline constexpr int kNumLegs = 4;
inline constexpr int kNumJoints = 12;
inline constexpr int kNumBodies = kNumJoints + 1;  // the base, then one body per joint
inline constexpr int kNq = 7 + kNumJoints;
inline constexpr int kNv = 6 + kNumJoints;

using ConfigVector = Eigen::Matrix<double, kNq, 1>;
using VelocityVector = Eigen::Matrix<double, kNv, 1>;
using MassMatrix = Eigen::Matrix<double, kNv, kNv>;
using Jacobian3 = Eigen::Matrix<double, 3, kNv>;
using Jacobian6 = Eigen::Matrix<double, 6, kNv>;
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;

struct ModelSpec {
  std::string urdf;  // URDF XML text (if it contains "<robot"), otherwise the path of a URDF file
  std::array<std::string, kNumJoints> joints;  // LF, RF, LH, RH; per leg HAA, HFE, KFE
  std::array<std::string, kNumLegs> feet;      // foot links (the foot centre is the link origin)
  std::string camera_link;                     // empty: no camera frame
  Eigen::Isometry3d camera_in_link = Eigen::Isometry3d::Identity();  // camera pose in that link
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};
  // Reflected rotor inertia of each joint's drive (kg m^2), added to the joint rows of the mass
  // matrix: a drive's rotor seen through its gearbox can outweigh the link it moves (ANYmal C's
  // shank 0.03 kg m^2 against the drive's 0.05).
  double armature = 0.0;
};

struct Pose {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // world_R_frame
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      // frame origin in world
};

struct JointLimits {
  std::array<double, kNumJoints> lower{}, upper{}, velocity{}, effort{};  // URDF <limit>
};

// Results and workspace of one model evaluation. Fill with update_kinematics() first; the other
// stages read what it wrote.
struct ModelData {
  // update_kinematics()
  std::array<Pose, kNumBodies> body;          // body frames in world
  std::array<Vector6, kNumBodies> velocity;   // spatial velocity [omega; v], body coordinates
  std::array<Vector6, kNumBodies> bias_acceleration;  // spatial acceleration at vdot = 0, no gravity
  std::array<Eigen::Vector3d, kNumLegs> foot_position;  // world
  Pose camera;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();  // centre of mass, world
  // compute_mass_matrix()
  MassMatrix mass_matrix = MassMatrix::Zero();
  Jacobian6 centroidal_matrix = Jacobian6::Zero();  // A(q)
  // compute_bias()
  VelocityVector bias = VelocityVector::Zero();     // h(q, v) = C v + g
  Vector6 centroidal_bias = Vector6::Zero();        // A-dot v
  // compute_foot_jacobians()
  std::array<Jacobian3, kNumLegs> foot_jacobian;             // world linear velocity of the foot
  std::array<Eigen::Vector3d, kNumLegs> foot_bias_acceleration;  // J-dot v, world

  // Workspace.
  std::array<Eigen::Matrix3d, kNumBodies> parent_rotation;  // body_R_parent (Featherstone's E)
  std::array<Eigen::Vector3d, kNumBodies> parent_offset;    // body origin in parent coordinates (r)
  std::array<Vector6, kNumBodies> joint_velocity_product;   // v_i x (S_i qdot_i)
  std::array<Matrix6, kNumBodies> composite_inertia;
  std::array<Vector6, kNumBodies> acceleration;
  std::array<Vector6, kNumBodies> force;
  Jacobian6 momentum_base = Jacobian6::Zero();  // system momentum per unit v, base coordinates
};

class RigidBodyModel {
 public:
  // Parses the URDF and builds the tree. Throws std::runtime_error naming the URDF and the
  // joint or link at fault (unknown name, unsupported joint type, a movable joint not in the
  // list, a joint listed before the joint it hangs from, ...).
  explicit RigidBodyModel(const ModelSpec& spec);

  // Stage 1: body poses and velocities, velocity-product accelerations, feet, camera, CoM.
  void update_kinematics(const ConfigVector& q, const VelocityVector& v, ModelData& d) const;
  // Composite rigid body algorithm: M(q) and the centroidal momentum matrix A(q).
  void compute_mass_matrix(ModelData& d) const;
  // Recursive Newton-Euler at vdot = 0: h(q, v) = C v + g, and A-dot v.
  void compute_bias(ModelData& d) const;
  // Foot Jacobians and J-dot v (world-frame linear velocity and acceleration of the foot centre).
  void compute_foot_jacobians(ModelData& d) const;
  // All of the above in order.
  void compute_all(const ConfigVector& q, const VelocityVector& v, ModelData& d) const;

  // Recursive Newton-Euler: tau = M vdot + h (needs update_kinematics()).
  void inverse_dynamics(const VelocityVector& vdot, ModelData& d, VelocityVector& tau) const;

  // Any URDF link as a frame: its index (-1 if unknown), world pose, and the world-frame
  // Jacobian [linear; angular] of a point fixed in it (needs update_kinematics()).
  int link_index(std::string_view link_name) const;
  Pose link_pose(int link, const ModelData& d) const;
  void link_jacobian(int link, const Eigen::Vector3d& point_in_link, const ModelData& d, Jacobian6& J) const;

  double total_mass() const { return total_mass_; }
  const JointLimits& joint_limits() const { return limits_; }
  const std::string& robot_name() const { return robot_name_; }
  const std::array<std::string, kNumJoints>& joint_names() const { return joint_names_; }
  // Index of the body each foot belongs to (1..12) and its parent body, for inspection.
  int foot_body(int foot) const { return foot_body_[static_cast<std::size_t>(foot)]; }
  int parent(int body) const { return parent_[static_cast<std::size_t>(body)]; }

  // Base at the origin, identity orientation, joints at zero.
  static ConfigVector neutral_configuration();
  // q advanced by v for dt seconds (base orientation integrated on the sphere of unit quaternions).
  static ConfigVector integrate(const ConfigVector& q, const VelocityVector& v, double dt);

 private:
  enum class JointType { kRevolute, kPrismatic };
  struct LinkFrame {
    std::string name;
    int body;
    Eigen::Matrix3d rotation;  // body_R_link
    Eigen::Vector3d position;  // link origin in body coordinates
  };

  // Spatial velocity of joint i's motion subspace S_i per unit rate, body coordinates.
  Vector6 motion_subspace(int body) const;
  void rnea(const VelocityVector* vdot, ModelData& d, VelocityVector& tau) const;
  void point_jacobian(int body, const Eigen::Vector3d& point_world, const ModelData& d, Jacobian6& J) const;

  std::string robot_name_;
  std::array<std::string, kNumJoints> joint_names_;
  std::array<int, kNumBodies> parent_{};
  std::array<JointType, kNumBodies> joint_type_{};
  std::array<Eigen::Matrix3d, kNumBodies> tree_rotation_;  // parent_R_joint at q = 0
  std::array<Eigen::Vector3d, kNumBodies> tree_position_;  // joint origin in parent coordinates
  std::array<Eigen::Vector3d, kNumBodies> axis_;           // unit joint axis, body coordinates
  std::array<Matrix6, kNumBodies> inertia_;                // spatial inertia, body coordinates
  std::array<double, kNumBodies> body_mass_{};
  std::array<Eigen::Vector3d, kNumBodies> body_com_;       // body centre of mass, body coordinates
  double total_mass_ = 0.0;
  std::array<int, kNumLegs> foot_body_{};
  std::array<Eigen::Vector3d, kNumLegs> foot_offset_;      // foot centre, body coordinates
  bool has_camera_ = false;
  int camera_body_ = 0;
  Eigen::Matrix3d camera_rotation_ = Eigen::Matrix3d::Identity();  // body_R_camera
  Eigen::Vector3d camera_position_ = Eigen::Vector3d::Zero();
  std::vector<LinkFrame> links_;  // every URDF link, for link_index()
  JointLimits limits_;
  Eigen::Vector3d gravity_{0.0, 0.0, -9.81};
  double armature_ = 0.0;
};

}  // namespace quadpips::control::model
