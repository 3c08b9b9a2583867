#pragma once
// Centroidal NMPC (Control II, paper Sec. VII-B): the problem of eq. (whole_to) over a 1 s
// horizon at 15 ms knots (legged_control's), solved by a multiple-shooting SQP with a Riccati
// recursion, warm-started from the previous solution and run for one iteration per step.
//
//   CentroidalMpc mpc(model, robot, MpcConfig{});
//   mpc.set_command(twist);                       // or set_reference(x_ref, u_ref from the swing TO)
//   mpc.set_regions(&regions);                    // optional: footholds snap to planar regions
//   const msg::MpcSolution& s = mpc.step(state, gait);   // >= 50 Hz
//   mpc.wbc_reference(t, ref);                    // 1 kHz: what the WBC tracks at time t
//
// References (twist mode): the base pose integrates the commanded twist from a commanded pose
// (kept within max_lead of the measured one), at the nominal height over the planned footholds,
// pitched with them; the joints follow the inverse kinematics of the planned feet (stance: the
// foothold; swing: the swing trajectory); forces share the weight over the stance feet.
// Footholds are the blind heuristic of blind_footholds.hpp; swing trajectories the terrain-aware
// quintics of control/swing (their height is a constraint of the OCP, their xy only a reference:
// the MPC may step elsewhere, inside the snapped region's half-spaces). Reference mode takes
// x_ref, u_ref from a msg::ReferenceTrajectory; the contact schedule is always the GaitSchedule's
// (give it the planner's ContactSequence). Times: state.t_sample and the gait on one clock.
// Real-time: step() and wbc_reference() do not allocate (buffers sized at construction).
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "common/msg/messages.hpp"
#include "common/robot/robot_description.hpp"
#include "control/gait/gait.hpp"
#include "control/model/model.hpp"
#include "control/mpc/blind_footholds.hpp"
#include "control/mpc/ocp.hpp"
#include "control/mpc/sqp.hpp"
#include "control/swing/swing.hpp"
#include "control/wbc/wbc.hpp"

namespace quadpips::control::mpc {

struct MpcConfig {
  double dt = 0.015;      // s between knots (legged_control)
  double horizon = 1.0;   // s
  int iterations = 1;     // SQP iterations per step (the paper: one)
  int initial_iterations = 10;  // on the first step (cold start)
  OcpWeights weights{};
  SqpSettings sqp{};
  SwingConfig swing{0.08, 0.05, 0.0, 0.5};  // apex 0.08 m (legged_control)
  // Raibert footholds from the commanded twist alone (no capture term): the MPC corrects
  // velocity errors itself through the footholds it picks.
  BlindFootholdConfig footholds{0.0, 0.12, 0.04, 1.0};
  bool region_constraints = true;  // touchdown half-spaces of the snapped region in the OCP
  double touchdown_margin = 0.03;  // m, the half-spaces' margin inside the region
  bool pitch_with_terrain = true;  // pitch the base reference with the footholds
  // Twist mode integrates the command into a commanded pose (position hold when standing still,
  // no drift when walking) that leads the measured pose by at most these.
  double max_lead_xy = 0.1;        // m
  double max_lead_yaw = 0.2;       // rad
  // The WBC's swing-foot targets: the feet of x*, u* (the MPC's own footholds; true) or the
  // planned swing trajectories (false).
  bool swing_from_solution = true;
  // Reference mode: a swing whose own height profile (SwingTrajectory) needs a vertical foot
  // speed above this (m/s) follows the reference's swing height instead, which the swing TO
  // planned within the joint rate limits (a 0.3 m step up in a 0.4 s swing asks 3.6 m/s of the
  // quintic, and ANYmal C's 7.5 rad/s knees give about 2). 0: every swing its own profile.
  double max_swing_speed = 0.0;
};

// The robot's tunables of config/control.yaml (robots.<robot>.mpc, README-control.md) over the
// defaults above; a missing or out-of-range key is a config::ConfigError naming file, line and key.
MpcConfig load_mpc_config(const std::string& file, std::string_view robot);

// Per leg, the swing phases of the current plan.
struct SwingPlan {
  static constexpr std::size_t kMax = msg::kMaxMpcSwings;
  struct Phase {
    double liftoff = 0.0, touchdown = 0.0;  // s
    SwingTrajectory trajectory;             // foot centre, from lift-off
    Eigen::Vector3d target = Eigen::Vector3d::Zero();  // touchdown foot centre (world)
    // The foothold the OCP's foothold term pulls the touchdown to (OcpWeights::foothold): the
    // reference's own foothold when following a reference (the planner's, before the snap into
    // a region shrunk by the margin moves it), else the target.
    Eigen::Vector3d foothold = Eigen::Vector3d::Zero();
    Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
    int region = -1;                        // index into the regions given, -1: none
    bool height_from_reference = false;     // MpcConfig::max_swing_speed exceeded
  };
  std::array<Phase, kMax> phase{};
  std::size_t count = 0;
  Eigen::Vector3d stance = Eigen::Vector3d::Zero();  // where the foot is (or lifted off from)
  Eigen::Vector3d stance_normal = Eigen::Vector3d::UnitZ();
};

class CentroidalMpc {
 public:
  CentroidalMpc(const model::RigidBodyModel& model, const robot::RobotDescription& robot, const MpcConfig& cfg);
  ~CentroidalMpc();

  // Twist mode: the commanded twist (base frame) holds until the next call.
  void set_command(const msg::TwistCommand& cmd) noexcept;
  // Reference mode: x_ref, u_ref (the MPC's own state and input layout, see ocp.hpp) from the
  // swing trajectory optimisation; footholds from its feet at touchdown. Invalid: twist mode.
  void set_reference(const msg::ReferenceTrajectory& ref) noexcept;
  // Planar regions for the footholds (nullptr: blind). The caller keeps them alive.
  void set_regions(const msg::PlanarRegions* regions) noexcept { regions_ = regions; }
  // The terrain between a swing's ends (nullptr: only the ends; their apex_height above the
  // higher). The apex clears it by swing.clearance (foot bottom); a swing in progress keeps the
  // highest terrain it was given, so its apex never drops under the foot. The caller keeps it
  // alive through step().
  void set_terrain(const SwingTerrain* terrain) noexcept { terrain_ = terrain; }

  // One MPC update from the state at state.t_sample with the gait schedule (same clock, s).
  // The solution's x and u use the layout of ocp.hpp; knot k is at t_sample + k dt.
  const msg::MpcSolution& step(const msg::BaseState& state, const GaitSchedule& gait) noexcept;
  // The WBC's reference at time t (s) from the latest solution: base pose, twist and
  // acceleration from x*, contact forces and joint rates from u*, swing feet from the feet of
  // x*, u* (or the planned swing trajectories, MpcConfig::swing_from_solution).
  void wbc_reference(double t, WbcReference& out) const noexcept;

  const msg::MpcSolution& solution() const { return solution_; }
  const SqpReport& report() const { return solver_->report(); }
  const CentroidalOcp& ocp() const { return *ocp_; }
  CentroidalOcp& ocp() { return *ocp_; }
  SqpSolver& solver() { return *solver_; }
  const SrbdModel& srbd() const { return ocp_->model(); }
  const std::array<SwingPlan, kLegs>& plan() const { return plan_; }
  const MpcConfig& config() const { return cfg_; }
  double solution_time() const { return t_solution_; }
  bool has_solution() const { return solution_.valid; }

  // Builds the references and warm start at state time t0 without solving (tests, oracle).
  void prepare(const msg::BaseState& state, const GaitSchedule& gait) noexcept;
  const StateVector& measured_state() const { return x0_; }

 private:
  void plan_footholds(double t0, const GaitSchedule& gait) noexcept;
  void build_references(double t0, const GaitSchedule& gait) noexcept;
  void warm_start(double t0) noexcept;
  void publish(const msg::BaseState& state) noexcept;
  // The base reference (xy, yaw) at time t from the command, integrated from the measured pose.
  void base_reference(double t, Eigen::Vector2d& xy, double& yaw) const noexcept;
  // Planned foot centre of leg i at time t; `phase`: the swing phase t falls in (in_swing) or
  // the one whose touchdown began the stance at t (-1: the current stance).
  Eigen::Vector3d planned_foot(std::size_t leg, double t, bool& in_swing, int& phase) const noexcept;
  // The reference trajectory's state and input at time t (s), reference mode.
  void reference_at(double t, StateVector& x, InputVector& u) const noexcept;
  // The reference's foot centres and their velocities at time t (false: outside the reference).
  bool reference_feet(double t, std::array<Eigen::Vector3d, kLegs>& p, std::array<Eigen::Vector3d, kLegs>& v) const noexcept;

  MpcConfig cfg_;
  int n_ = 0;
  std::unique_ptr<CentroidalOcp> ocp_;
  std::unique_ptr<SqpSolver> solver_;
  std::unique_ptr<msg::ReferenceTrajectory> reference_;
  bool reference_mode_ = false;
  msg::TwistCommand cmd_{};
  const msg::PlanarRegions* regions_ = nullptr;
  const SwingTerrain* terrain_ = nullptr;
  // Per leg, the swing in progress (its lift-off time) and the highest terrain given for it.
  std::array<double, kLegs> held_liftoff_{};
  std::array<double, kLegs> held_terrain_{};
  std::array<SwingPlan, kLegs> plan_{};
  // Half-spaces of each planned touchdown's region (plan_[leg].phase[j]).
  std::array<std::array<std::array<Eigen::Vector4d, kMaxHalfspaces>, SwingPlan::kMax>, kLegs> td_halfspace_{};
  std::array<std::array<std::uint8_t, SwingPlan::kMax>, kLegs> td_halfspaces_{};
  std::array<Eigen::Vector3d, kLegs> liftoff_{};   // foot centre when each leg last stood
  std::array<bool, kLegs> have_liftoff_{};
  std::array<Eigen::Vector2d, kLegs> nominal_xy_{};
  StateVector x0_ = StateVector::Zero();
  Eigen::Vector3d p0_ = Eigen::Vector3d::Zero();  // measured base position and yaw at t0
  double yaw0_ = 0.0;
  Eigen::Vector2d cmd_xy_ = Eigen::Vector2d::Zero();  // commanded pose at t0 (twist mode)
  double cmd_yaw_ = 0.0;
  Eigen::Vector2d velocity_error_ = Eigen::Vector2d::Zero();
  double t0_ = 0.0, t_solution_ = 0.0;
  bool warm_ = false;
  std::vector<StateVector> prev_x_;
  std::vector<InputVector> prev_u_;
  std::vector<ContactFlags> prev_contact_;
  msg::MpcSolution solution_{};
};

}  // namespace quadpips::control::mpc
