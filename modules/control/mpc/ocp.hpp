#pragma once
// The discretised optimal control problem of the centroidal NMPC (paper eq. whole_to, Sec. VII-B),
// shared by the SQP solver (sqp.hpp), the tests and the Ipopt oracle. Everything is evaluated
// with analytic derivatives; nothing allocates after construction.
//
// Model: OCS2's single-rigid-body approximation of the centroidal dynamics (Orin et al. 2013):
// the centroidal momentum matrix is that of the robot locked at its nominal joint posture, so
// joint motion does not move the base; the feet follow the full leg kinematics.
//
//   state  x (24) = [ v_G   (3): linear momentum / m  (centre-of-mass velocity, world)
//                     k/m   (3): angular momentum about the CoM / m (world axes)
//                     p     (3): base origin (world)
//                     theta (3): base orientation, ZYX Euler angles (yaw, pitch, roll),
//                                R = Rz(yaw) Ry(pitch) Rx(roll)
//                     q_j  (12): joint angles (LF, RF, LH, RH; HAA, HFE, KFE) ]
//   input  u (24) = [ f (12): contact forces at the feet (world), then q_j-dot (12) ]
//
//   d/dt v_G = g + sum f_i / m
//   d/dt k/m = sum (p_i - p_G) x f_i / m           p_i foot centre, p_G = p + R c
//   d/dt p   = v_G - R (w x c)                     w = I^-1 R' k   (base-frame angular velocity)
//   d/dt theta = E(theta)^-1 w                     E: Euler rates to base-frame angular velocity
//   d/dt q_j = q_j-dot
// discretised with explicit Euler, x_{k+1} = x_k + dt f(x_k, u_k) (the same for the oracle).
//
// Cost (Sec. V-D): sum_k dt [ 1/2 |x_k - x_ref|^2_Q + 1/2 |u_k - u_ref|^2_R + barriers + footholds ]
//                  + 1/2 |x_N - x_ref|^2_Qf + dt (barriers + footholds)(x_N)
//   footholds (ours, OcpWeights::foothold): 1/2 w |p_i,xy - t_i,xy|^2 on each stance foot after a
//   planned touchdown t_i inside the horizon.
// Equality constraints (per knot, hard):
//   stance foot: foot velocity = 0 (3);  swing foot: f_i = 0 (3) and
//   v_i,z = v_z,ref + k_z (z_ref - p_i,z) (1), the swing trajectory's height.
// Inequalities, as relaxed log barriers (OCS2's RelaxedBarrierPenalty):
//   friction cones of stance feet  mu f_n - sqrt(|f_t|^2 + eps) >= 0 about the surface normal;
//   joint position and velocity limits;
//   touchdown inside the assigned planar region: its boundary half-spaces on the foot centre, at
//   the stance knots that follow a touchdown inside the horizon.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "common/msg/messages.hpp"
#include "common/robot/robot_description.hpp"
#include "control/gait/gait.hpp"
#include "control/model/model.hpp"

namespace quadpips::control::mpc {

inline constexpr int kNx = 24;
inline constexpr int kNu = 24;
inline constexpr int kLegs = 4;
inline constexpr int kMaxEq = 16;  // 3 per stance foot, 4 per swing foot
inline constexpr std::size_t kMaxHalfspaces = msg::kMaxRegionVertices;

// Index of each block in x and u.
inline constexpr int kIdxVcom = 0, kIdxMom = 3, kIdxPos = 6, kIdxEuler = 9, kIdxJoints = 12;
inline constexpr int kIdxForce = 0, kIdxJointVel = 12;

using StateVector = Eigen::Matrix<double, kNx, 1>;
using InputVector = Eigen::Matrix<double, kNu, 1>;
using StateMatrix = Eigen::Matrix<double, kNx, kNx>;
using InputMatrix = Eigen::Matrix<double, kNu, kNu>;
using InputStateMatrix = Eigen::Matrix<double, kNu, kNx>;
using StateInputMatrix = Eigen::Matrix<double, kNx, kNu>;
using EqVector = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxEq, 1>;
using EqStateMatrix = Eigen::Matrix<double, Eigen::Dynamic, kNx, Eigen::ColMajor, kMaxEq, kNx>;
using EqInputMatrix = Eigen::Matrix<double, Eigen::Dynamic, kNu, Eigen::ColMajor, kMaxEq, kNu>;

// ------------------------------------------------------------------ leg kinematics (base frame)

// One leg as three revolute joints: fixed origin in the parent (with the fixed joints before it
// merged in), rotation about `axis`, and the foot centre's offset in the last joint's frame.
struct LegChain3 {
  std::array<Eigen::Matrix3d, 3> rotation{};  // parent_R_joint at zero angle
  std::array<Eigen::Vector3d, 3> position{};  // joint origin in the parent
  std::array<Eigen::Vector3d, 3> axis{};      // in the joint frame
  Eigen::Vector3d foot = Eigen::Vector3d::Zero();
  // From the robot description's chain (throws std::runtime_error unless it is three revolute
  // joints of this leg, in order).
  static LegChain3 from_description(const robot::LegChain& chain, std::size_t leg);
};

struct LegKinematics {
  Eigen::Vector3d foot = Eigen::Vector3d::Zero();      // foot centre, base frame
  Eigen::Matrix3d jacobian = Eigen::Matrix3d::Zero();  // d foot / d q_leg
  std::array<Eigen::Vector3d, 3> axis{}, origin{};     // joint axes and origins, base frame
};

void leg_kinematics(const LegChain3& chain, const Eigen::Vector3d& q, LegKinematics& out) noexcept;
// d (J q_dot) / d q: the column m is sum_k q_dot_k dJ_k / dq_m.
Eigen::Matrix3d leg_jacobian_derivative(const LegKinematics& k, const Eigen::Vector3d& qd) noexcept;
// Joint angles putting the foot centre at `target` (base frame), by damped Newton from `q`
// (few iterations, joint limits clamped). Returns the remaining distance (m).
double leg_inverse_kinematics(const LegChain3& chain, const Eigen::Vector3d& target, const Eigen::Vector3d& lower,
                              const Eigen::Vector3d& upper, Eigen::Vector3d& q) noexcept;

// ------------------------------------------------------------------ Euler angles

Eigen::Matrix3d rotation_zyx(const Eigen::Vector3d& theta) noexcept;  // theta = (yaw, pitch, roll)
// R and its three partial derivatives dR/dtheta_j.
void rotation_zyx_derivatives(const Eigen::Vector3d& theta, Eigen::Matrix3d& R, std::array<Eigen::Matrix3d, 3>& dR) noexcept;
// (yaw, pitch, roll) of R, the yaw unwrapped to the branch nearest `yaw_hint`.
Eigen::Vector3d euler_zyx(const Eigen::Matrix3d& R, double yaw_hint) noexcept;

// ------------------------------------------------------------------ the single rigid body

struct SrbdModel {
  double mass = 1.0;
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Identity();      // about the CoM, base axes, / mass
  Eigen::Matrix3d inertia_inv = Eigen::Matrix3d::Identity();  // its inverse
  Eigen::Vector3d com = Eigen::Vector3d::Zero();              // CoM in the base frame (nominal posture)
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};
  std::array<LegChain3, kLegs> legs{};
  std::array<double, msg::kJoints> q_min{}, q_max{}, dq_max{}, nominal_joints{};
  double foot_radius = 0.0;
  double nominal_base_height = 0.0;

  // From the rigid-body model locked at the nominal posture, and the robot description.
  static SrbdModel build(const model::RigidBodyModel& model, const robot::RobotDescription& robot);

  // The measured state in the MPC's coordinates (yaw unwrapped near `yaw_hint`).
  StateVector state_from(const msg::BaseState& s, double yaw_hint) const noexcept;
  // Base twist of a state: linear velocity of the base origin and angular velocity, both world.
  void base_twist(const StateVector& x, Eigen::Vector3d& v, Eigen::Vector3d& omega) const noexcept;
  // Foot centres (world) and their velocities for (x, u).
  void feet(const StateVector& x, const InputVector& u, std::array<Eigen::Vector3d, kLegs>& p,
            std::array<Eigen::Vector3d, kLegs>* v) const noexcept;
  // Continuous-time dynamics f(x, u), with the Jacobians when A and B are given.
  void dynamics(const StateVector& x, const InputVector& u, StateVector& f, StateMatrix* A,
                StateInputMatrix* B) const noexcept;
};

// ------------------------------------------------------------------ problem data

struct OcpWeights {
  // Q diagonal: v_G, k/m, p, theta, joints. legged_control's magnitudes, except the horizontal
  // CoM velocity (15 there): 1000 keeps the trot's sideways sway (the CoM falling off each
  // diagonal) to a few cm/s; the MPC then picks footholds that catch it.
  std::array<double, kNx> Q{1000, 1000, 30, 10, 30, 30, 1000, 1000, 1500, 100, 300, 300,
                            5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5, 5};
  // R on the contact forces: force / f_nom^2 per component, f_nom = m g / 4 (one foot's share).
  double force = 1.0;
  // R on the joint rates, through the nominal leg Jacobian (foot-velocity space, about the
  // reference rates): small, so that the MPC may move its swing feet off the heuristic footholds.
  double foot_velocity = 20.0;
  double terminal = 10.0;            // Qf = terminal x dt x Q (the weight of `terminal` knots)
  double friction = 0.3;             // mu (legged_control)
  // Friction-cone barrier: OCS2's ANYmal values (eps 25 N^2, delta 5 N for f_nom ~ 100 N), scaled
  // by f_nom / 100 N (eps by its square) so that both robots see the same cone in relative terms.
  double friction_eps = 25.0;
  double barrier_mu = 0.1, barrier_delta = 5.0;
  double limit_mu = 0.1, limit_delta = 0.05;           // joint position / velocity limits
  double region_mu = 0.5, region_delta = 0.01;         // touchdown half-spaces (m)
  double joint_limit_margin = 0.05;  // rad inside the URDF limits
  double swing_height_gain = 20.0;   // k_z of the swing height constraint, 1/s
  // Foothold tracking (ours): at stance knots after a planned touchdown, 0.5 w |p_xy - t_xy|^2 on
  // the foot centre's horizontal distance from its planned foothold (1/m^2, times dt as every
  // stage term), so that the swing lands where the planner put it. 0: off (the feet land where the
  // joint and foot-velocity costs let them).
  double foothold = 0.0;
};

// What the reference builder gives each knot (k = 0..N, time t0 + k dt).
struct KnotData {
  StateVector x_ref = StateVector::Zero();
  InputVector u_ref = InputVector::Zero();
  ContactFlags contact{true, true, true, true};
  std::array<double, kLegs> swing_z{}, swing_vz{};  // swing feet: foot-centre height and rate
  std::array<Eigen::Vector3d, kLegs> normal{};      // stance feet: surface normal (world)
  // Touchdown region half-spaces a' p + b >= 0 on the foot centre (world), stance knots only.
  std::array<std::array<Eigen::Vector4d, kMaxHalfspaces>, kLegs> halfspace{};
  std::array<std::uint8_t, kLegs> halfspaces{};
  // Stance knots after a planned touchdown: the foothold (foot centre, world) the foot should
  // stand on (OcpWeights::foothold).
  std::array<Eigen::Vector3d, kLegs> foothold{};
  std::array<bool, kLegs> has_foothold{};
};

// The quadratic model of one knot (Gauss-Newton Hessians of the barriers).
struct KnotLinearisation {
  double cost = 0.0;
  StateVector qx = StateVector::Zero();
  InputVector ru = InputVector::Zero();
  StateMatrix Qxx = StateMatrix::Zero();
  InputMatrix Ruu = InputMatrix::Zero();
  InputStateMatrix Pux = InputStateMatrix::Zero();
  // x_{k+1} ~ next + A dx + B du
  StateVector next = StateVector::Zero();
  StateMatrix A = StateMatrix::Zero();
  StateInputMatrix B = StateInputMatrix::Zero();
  // g + C dx + D du = 0
  EqVector g;
  EqStateMatrix C;
  EqInputMatrix D;
};

class CentroidalOcp {
 public:
  CentroidalOcp(const SrbdModel& model, const OcpWeights& weights, double dt, int knots);

  int knots() const { return n_; }  // N: x_0..x_N, u_0..u_{N-1}
  double dt() const { return dt_; }
  const SrbdModel& model() const { return model_; }
  const OcpWeights& weights() const { return w_; }
  std::vector<KnotData>& data() { return data_; }  // N + 1 entries
  const std::vector<KnotData>& data() const { return data_; }
  // Number of equality constraints at knot k.
  int equalities(int k) const noexcept;

  // Stage k < N: cost, next state, equalities (values only when lin is null).
  double stage(int k, const StateVector& x, const InputVector& u, StateVector& next, EqVector& g,
               KnotLinearisation* lin) const noexcept;
  // The terminal cost; gradient and Hessian when given.
  double terminal(const StateVector& x, StateVector* grad, StateMatrix* hess) const noexcept;

  // Cost and constraints of a whole trajectory (x: N+1, u: N), with the initial state x0.
  struct Evaluation {
    double cost = 0.0;
    double dynamics_violation = 0.0;  // sum of |defect|_1 (x_0 - x0 included)
    double equality_violation = 0.0;  // sum of |g|_1
  };
  Evaluation evaluate(const StateVector& x0, const std::vector<StateVector>& x, const std::vector<InputVector>& u) const noexcept;

 private:
  // Barrier terms of the state at knot k (joint limits, touchdown half-spaces).
  double state_barriers(int k, const StateVector& x, StateVector* grad, StateMatrix* hess) const noexcept;

  SrbdModel model_;
  OcpWeights w_;
  double dt_;
  int n_;
  std::vector<KnotData> data_;
  StateVector Qdiag_;
  InputMatrix R_;  // constant input weight (forces diagonal, joint rates per-leg blocks)
  double friction_eps_ = 25.0, friction_delta_ = 5.0;
};

// Relaxed log barrier of h >= 0 (value, first and second derivative).
void relaxed_barrier(double h, double mu, double delta, double& value, double& d1, double& d2) noexcept;

}  // namespace quadpips::control::mpc
