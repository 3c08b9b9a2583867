#pragma once
// Swing trajectory optimisation (paper Sec. V-D, eq. whole_to): one nonlinear program per transition
// between consecutive stances of a msg::FootholdPlan, solved by Ipopt (MUMPS) with exact sparse
// Jacobians and Hessians of the Lagrangian (analytic), warm-started from a spline guess with a
// small initial barrier (SwingToConfig::mu_init; a conservative retry on failure).
//
//   SwingTrajectoryOptimizer to(srbd, SwingToConfig{});
//   TransitionResult r;
//   to.solve(plan, i, regions, r);      // stance i -> i + 1; r.status says whether to use it
//
// Model: the MPC's own (control/mpc/ocp.hpp: SrbdModel::dynamics, the same state and input layout,
// explicit Euler): x = [v_G, k/m, p, theta (ZYX), q_j] (24), u = [f (12, world), q_j-dot (12)] (24).
// Horizon T (0.5 s) in N = 50 intervals: x_0..x_N, u_0..u_{N-1}.
//   min  sum_k dt/2 (|x_k - x_des,k|_Q^2 + |u_k|_R^2) + 1/2 |x_N - x_des,N|_Qf^2   (u_des = 0)
//   s.t. x_{k+1} = x_k + dt f(x_k, u_k)                       (centroidal dynamics)
//        x_0 = the start stance's IK state (at rest)
//        stance foot i at k and k+1: p_i(x_{k+1}) = p_i(x_k)   (no slip; the start stance's feet are
//                                                                fixed by x_0)
//        touchdown knot of a swing foot: n'p_i = d + r_foot (on the region's plane) and
//                                        a_h'p_i + b_h >= 0 (the boundary half-spaces, shrunk by a margin)
//        stance feet: the friction pyramid mu_p n'f +- t_j'f >= 0 (mu_p = mu / sqrt 2, inside the cone),
//                     in the NLP as face coordinates w = M^-1 f: three faces are the bounds w >= 0,
//                     the fourth one row (one slack per leg and knot instead of four)
//        swing feet: f_i = 0;  joint position limits (with a margin) and velocity limits.
// Qf: the solution of the discrete-time LQR Riccati equation of the model linearised at the
// nominal stance (standing, weight shared by the four feet), computed once at construction.
// x_des: the base pose moves from the start stance's torso to the target's along a smoothstep; the
// joints are the Jacobian pseudo-inverse IK of that pose with the stance feet held and the swing
// feet on cubic splines (xy: cubic Hermite, z: two cubics through an apex) between lift-off and
// touchdown. Torso poses are sampled (heights about the stance's nominal torso) and the first one
// whose IK reaches every foot inside the joint limits is used.
//
// Chaining: solve_plan() starts each transition from the previous one's x_N (feet where it left
// them), so the assembled reference has no junction jumps; independent subproblems (from rest in
// the IK posture) are available too, and planning/reference smooths their junctions.
// Allocation: solve() allocates (the NLP's index arrays, Ipopt's own storage): this is not a
// real-time path but the planner's low-priority rate group (>= 7 Hz).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "common/msg/messages.hpp"
#include "planning/foothold_search/foothold_search.hpp"
#include "control/gait/gait.hpp"
#include "control/mpc/ocp.hpp"

namespace quadpips::planning::swing_to {

using control::ContactFlags;
using control::mpc::InputVector;
using control::mpc::StateMatrix;
using control::mpc::StateVector;

inline constexpr int kKnots = 50;  // N intervals (x_0..x_N)
inline constexpr int kNx = control::mpc::kNx;
inline constexpr int kNu = control::mpc::kNu;
inline constexpr int kLegs = control::mpc::kLegs;

struct SwingToConfig {
  double horizon = 0.5;    // s, T
  double liftoff = 0.1;    // s into the transition: swing feet lift off
  double touchdown = 0.4;  // s: swing feet touch down
  double apex = 0.08;      // m above the higher of lift-off and touchdown
  // x_des on two diagonal feet: the base's xy is moved this share of the way from the smoothstep
  // path toward the line through the two stance feet, on a sine over the swing (0 at lift-off and
  // touchdown, full mid-swing). 0: the smoothstep path (the paper's interpolation).
  double support_line = 0.0;
  double friction = 0.5;   // mu of the cone; the pyramid uses mu / sqrt(2)
  double region_margin = 0.02;       // m inside the region boundary
  double joint_limit_margin = 0.05;  // rad inside the URDF limits
  // Joint rates planned at most this fraction of the URDF's velocity limits: the WBC's tracking
  // of a swing overshoots the planned rate, and the drive's limit is a hard one (ANYmal C's
  // 7.5 rad/s knees reached 9 rad/s tracking a swing planned at the limit).
  double joint_rate_fraction = 0.8;
  // Q diagonal (v_G, k/m, p, theta, q_j) and R (forces per f_nom^2, joint rates).
  std::array<double, kNx> Q{20, 20, 20, 20, 20, 20, 500, 500, 500, 300, 300, 300,
                            30, 30, 30, 30, 30, 30, 30, 30, 30, 30, 30, 30};
  double R_force = 1.0;      // x (f / f_nom)^2, f_nom = m g / 4
  double R_joint_rate = 0.05;
  // A transition whose start (base pose and joint angles, m and rad) and stances (feet, end
  // planes) lie within this of one of the last kRememberedFailures that failed, with the same
  // swing legs, fails again at once with that result instead of being solved again: a standing
  // robot was re-planned the same few infeasible first steps every 100 ms, each time 4 s of Ipopt.
  // 0: always solve.
  double repeat_tolerance = 0.0;
  // Ipopt.
  int max_iterations = 200;
  double tolerance = 1e-7;          // Ipopt's tol (optimality; feasibility is constraint_tolerance)
  double constraint_tolerance = 1e-9;  // Ipopt's constr_viol_tol (unscaled)
  double max_wall_time = 2.0;       // s of CPU time per transition (Ipopt max_cpu_time)
  int print_level = 0;
  // Speed (issue 10): the spline guess is close to the optimum and far inside the friction
  // pyramids, so the barrier starts small (mu_init, bound multipliers mu_init / slack, zero
  // constraint multipliers): 3 iterations instead of 14 on the static walks. Each iteration is
  // one MUMPS factorisation of the KKT system (AMF ordering, no scaling: the system is well
  // scaled and the matching-based scaling costs more than it saves).
  double mu_init = 1e-6;
  // The barrier update of that fast start: monotone (the cheapest per iteration) when the guess
  // violates the constraints by at most this (max_violation of x_guess, u_guess: starts at rest,
  // chained transitions, about 0.01); adaptive (Ipopt's quality function, extra back-solves per
  // iteration) above, e.g. from a moving start state (at 0.3 m/s: 11-16 iterations, where the
  // monotone fast start needs 15-34 and Ipopt's default start 20-27).
  double monotone_guess_violation = 0.05;
  // A transition the fast start does not solve (or whose re-check fails) is solved once more
  // with Ipopt's conservative start (mu_init 0.1, constant bound multipliers, least-squares
  // constraint multipliers, MUMPS's automatic ordering and scaling).
  bool conservative_retry = true;
  // Accepted only when the solver says so AND the independent re-check finds every constraint
  // within this (the "never hand back a non-converged trajectory" rule).
  double accept_violation = 1e-7;
  std::array<double, 7> torso_height_samples{0.0, -0.02, 0.02, -0.04, 0.04, -0.06, -0.08};  // m, along the torso's z
  // The foothold planner's check of a stance (StanceKinematics::reachable) keeps this much more
  // from the joint limits than the TO: the TO starts from where the feet really are, a few cm
  // from the planned footholds, and must still reach the stance the planner accepted.
  double planner_joint_margin = 0.05;  // rad
};

// The robot's transition timing and swing height from config/planning.yaml
// (`robots.<robot>.swing_to`: horizon, liftoff, touchdown, apex; README-planning.md), over the
// defaults above; absent keys keep them. A large robot with joint rate limits low for its leg
// length (ANYmal C: 7.5 rad/s) needs a slower swing than the Go2's 0.3 s.
SwingToConfig load_swing_to_config(const std::string& planning_yaml, std::string_view robot);

enum class SolveStatus : std::uint8_t {
  kNone = 0,
  kSuccess,          // converged, re-checked
  kBadInput,         // transition index, contact sets or regions unusable
  kInfeasibleStance, // no sampled torso pose reaches the stance's feet (IK)
  kNotConverged,     // Ipopt stopped without success (see ipopt_status)
  kViolated,         // Ipopt reported success but the re-check found a violated constraint
};
const char* to_string(SolveStatus s);

// One subproblem as data: everything the solver and the independent checks need.
struct TransitionProblem {
  std::uint32_t transition = 0;      // stance index it starts from
  double dt = 0.01;
  StateVector x_init = StateVector::Zero();
  std::array<StateVector, kKnots + 1> x_des{};
  std::array<StateVector, kKnots + 1> x_guess{};
  std::array<InputVector, kKnots> u_guess{};
  std::array<ContactFlags, kKnots + 1> contact{};  // knot k: u_k's forces (k < N) and no-slip
  std::array<bool, kLegs> swing{};                 // legs lifting off in this transition
  int liftoff_knot = 10, touchdown_knot = 40;      // first swing knot, first stance knot after
  // Per leg: the region it stands on at the end of the transition (for a swing leg: where it lands).
  std::array<Eigen::Vector3d, kLegs> normal{};      // start-stance contact normal (friction)
  std::array<Eigen::Vector3d, kLegs> normal_end{};  // end-stance contact normal
  std::array<bool, kLegs> has_region{};             // end region known (plane and half-spaces apply)
  std::array<Eigen::Vector4d, kLegs> plane{};       // (n, -d): n'p - d = 0 on the plane (ground point)
  std::array<std::array<Eigen::Vector4d, msg::kMaxRegionVertices>, kLegs> halfspace{};  // (a, b): a'p + b >= 0
  std::array<std::uint8_t, kLegs> halfspaces{};
  std::array<Eigen::Vector3d, kLegs> foot_start{}, foot_end{};  // foot centres (world)
  std::array<std::uint32_t, kLegs> region_end{};
};

struct TransitionResult {
  SolveStatus status = SolveStatus::kNone;
  int ipopt_status = 0;              // Ipopt::ApplicationReturnStatus
  std::string ipopt_status_name;     // e.g. "Solve_Succeeded", "Maximum_Iterations_Exceeded"
  std::uint32_t transition = 0;      // stance index i of the transition i -> i + 1
  int iterations = 0;                // Ipopt iterations, both attempts together when retried
  bool retried = false;              // the fast start failed; this is the conservative attempt
  double solve_ms = 0.0;             // both attempts together when retried
  double cost = 0.0;
  double max_violation = 0.0;        // independent re-check (dynamics, equalities, inequalities)
  std::string message;               // what went wrong, naming the transition
  double dt = 0.01;
  std::array<StateVector, kKnots + 1> x{};
  std::array<InputVector, kKnots> u{};
  std::array<ContactFlags, kKnots + 1> contact{};
  bool ok() const { return status == SolveStatus::kSuccess; }
};

// Max violation of the subproblem's constraints at (x, u), evaluated with the MPC's model
// functions (SrbdModel::dynamics, ::feet) rather than the NLP callbacks; worst_violation() also
// names the constraint (for a failed solve's message: what made the transition infeasible).
struct ConstraintViolation {
  double value = 0.0;
  const char* what = "none";  // "dynamics", "upper joint limit", "joint rate", "region boundary", ...
  int knot = -1;
  int leg = -1;               // -1: not one leg's (dynamics, initial state)
  int joint = -1;             // 0..11 for a joint's limit or rate; -1: not a joint's
};
ConstraintViolation worst_violation(const control::mpc::SrbdModel& model, const SwingToConfig& cfg,
                                    const TransitionProblem& p, const std::array<StateVector, kKnots + 1>& x,
                                    const std::array<InputVector, kKnots>& u);
std::string to_string(const ConstraintViolation& v);
double max_violation(const control::mpc::SrbdModel& model, const SwingToConfig& cfg, const TransitionProblem& p,
                     const std::array<StateVector, kKnots + 1>& x, const std::array<InputVector, kKnots>& u);

// The NLP of one subproblem: variables z = [x_0 w_0 x_1 w_1 ... x_{N-1} w_{N-1} x_N] with
// w_k = [the stance forces in face coordinates (3 per leg, f_i = M_i w_i), q_j-dot_k] (unpack()
// gives u_k = [f, q_j-dot]); the constraints in knot order. Exposed for the derivative tests; the
// solver wraps it in a TNLP.
class TransitionNlp {
 public:
  TransitionNlp(const control::mpc::SrbdModel& model, const SwingToConfig& cfg, const StateMatrix& Qf,
                const TransitionProblem& p);
  int n() const { return n_; }
  int m() const { return m_; }
  int nnz_jacobian() const { return static_cast<int>(jrow_.size()); }
  int nnz_hessian() const { return static_cast<int>(hrow_.size()); }
  void bounds(double* x_l, double* x_u, double* g_l, double* g_u) const;
  void initial_point(double* z) const;
  double objective(const double* z) const;
  void gradient(const double* z, double* grad) const;
  void constraints(const double* z, double* g) const;
  void jacobian_structure(int* rows, int* cols) const;
  void jacobian_values(const double* z, double* values) const;
  void hessian_structure(int* rows, int* cols) const;  // lower triangle
  void hessian_values(const double* z, double obj_factor, const double* lambda, double* values) const;
  // Knot trajectories of a primal point.
  void unpack(const double* z, std::array<StateVector, kKnots + 1>& x, std::array<InputVector, kKnots>& u) const;

 private:
  enum class Kind : std::uint8_t { kNoSlip, kPlane, kHalfspace, kFriction };
  struct Row {  // one block of constraint rows after a knot's dynamics
    Kind kind;
    int knot;   // the knot whose x (x_k, and x_{k+1} for no-slip) or u it constrains
    int leg;
    int index;  // half-space or pyramid face
    int row;    // first row
  };
  const control::mpc::SrbdModel& model_;
  const SwingToConfig& cfg_;
  const StateMatrix& Qf_;
  const TransitionProblem& p_;
  int n_ = 0, m_ = 0;
  std::vector<int> dyn_row_;             // first row of knot k's dynamics
  std::vector<Row> rows_;
  std::vector<std::array<int, 2>> fill_;  // dynamics Jacobian pattern: (row, col) within [x_k w_k]
  std::vector<int> jrow_, jcol_;
  std::vector<int> hrow_, hcol_;
  std::vector<std::array<int, 2>> hfill_;  // per-knot Hessian pattern (r >= c) within [x_k w_k]
  std::vector<std::array<int, 2>> hfill_last_;
  Eigen::Matrix<double, kNu, 1> Rdiag_;
  std::vector<std::array<Eigen::Matrix3d, kLegs>> face_map_;  // per knot and leg: f = M w (face coordinates)
};

// The kinematic model of a stance the swing TO solves from, shared with the foothold planner
// (planning::StanceFeasibility): torso poses sampled along the stance's torso z
// (torso_height_samples), the first whose leg IK (Jacobian pseudo-inverse Newton from the
// nominal joints, joint limits less joint_limit_margin) places every foot centre on its contact.
class StanceKinematics final : public StanceFeasibility {
 public:
  StanceKinematics(const control::mpc::SrbdModel& model, const SwingToConfig& cfg) : model_(model), cfg_(cfg) {}
  bool reachable(const msg::PoseData& torso, const std::array<msg::Vec3f, msg::kLegs>& contact,
                 const std::array<msg::Vec3f, msg::kLegs>& normal) const noexcept override;
  // The sampled pose: position, ZYX Euler angles (yaw on the branch of yaw_hint) and joints, for
  // foot centres `feet` (world). False when no sample reaches every foot.
  bool pose(const Eigen::Vector3d& torso_position, const Eigen::Matrix3d& torso_rotation, double yaw_hint,
            const std::array<Eigen::Vector3d, kLegs>& feet, Eigen::Vector3d& position, Eigen::Vector3d& theta,
            Eigen::Matrix<double, 12, 1>& q, double extra_margin = 0.0) const noexcept;
  // Joint angles placing the foot centres at `feet` (world) under the base pose (p, theta), from
  // `q` (per leg, joint limits clamped). Returns the largest remaining foot error (m).
  double inverse_kinematics(const Eigen::Vector3d& p, const Eigen::Vector3d& theta,
                            const std::array<Eigen::Vector3d, kLegs>& feet, Eigen::Matrix<double, 12, 1>& q,
                            double extra_margin = 0.0) const noexcept;

 private:
  const control::mpc::SrbdModel& model_;
  const SwingToConfig& cfg_;
};

class SwingTrajectoryOptimizer {
 public:
  SwingTrajectoryOptimizer(const control::mpc::SrbdModel& model, const SwingToConfig& cfg);
  ~SwingTrajectoryOptimizer();

  // Builds the subproblem of transition i -> i + 1 (false, with the reason in `why`, when the
  // plan, the regions or the IK do not allow it).
  // `start` (optional): begin at this state (the previous transition's x_N, feet where it left
  // them) instead of at rest in the IK posture of stance i.
  bool setup(const msg::FootholdPlan& plan, std::size_t i, const msg::PlanarRegions& regions, TransitionProblem& p,
             SolveStatus& status, std::string& why, const StateVector* start = nullptr) const;
  // Sets up and solves transition i -> i + 1; returns r.ok().
  bool solve(const msg::FootholdPlan& plan, std::size_t i, const msg::PlanarRegions& regions, TransitionResult& r,
             const StateVector* start = nullptr);
  // Transitions first .. first + out.size() - 1, each chained to the previous one's x_N (so the
  // reference has no junction jumps) unless `chain` is false (independent subproblems, each from
  // rest). `start` (optional): the first transition's start state (e.g. the measured one,
  // SrbdModel::state_from). Stops at the first failure; returns how many succeeded (out[that]
  // says why not).
  std::size_t solve_plan(const msg::FootholdPlan& plan, std::size_t first, const msg::PlanarRegions& regions,
                         std::span<TransitionResult> out, bool chain = true, const StateVector* start = nullptr);
  // Solves a prepared problem (or fails it at once as a repeat, repeat_tolerance).
  bool solve(const TransitionProblem& p, TransitionResult& r);

  // Transitions failed at once as the repeat of a recent failed one (repeat_tolerance).
  std::uint64_t repeated_failures() const { return repeated_failures_; }
  const StateMatrix& terminal_weight() const { return Qf_; }
  const control::mpc::SrbdModel& model() const { return model_; }
  const SwingToConfig& config() const { return cfg_; }
  // The TO's stance kinematics, for the foothold planner (FootholdSearch::set_feasibility).
  const StanceKinematics& kinematics() const { return kin_; }

  // Joint angles placing the foot centres at `feet` (world) under the base pose (p, theta), by
  // Jacobian pseudo-inverse Newton from `q` (per leg, joint limits clamped). Returns the largest
  // remaining foot error (m).
  double inverse_kinematics(const Eigen::Vector3d& p, const Eigen::Vector3d& theta,
                            const std::array<Eigen::Vector3d, kLegs>& feet, Eigen::Matrix<double, 12, 1>& q) const;

 private:
  struct Solver;  // the Ipopt applications (fast and conservative start), created once
  control::mpc::SrbdModel model_;
  SwingToConfig cfg_;
  StanceKinematics kin_{model_, cfg_};
  StateMatrix Qf_ = StateMatrix::Identity();
  std::unique_ptr<Solver> solver_;
  // The last transitions that failed Ipopt and their results, oldest overwritten first
  // (repeat_tolerance); a converged solve clears them (the robot has moved on).
  static constexpr std::size_t kRememberedFailures = 8;
  int repeat_of_failed(const TransitionProblem& p) const;  // index, or -1
  bool solve_now(const TransitionProblem& p, TransitionResult& r);
  std::vector<TransitionProblem> failed_problems_ = std::vector<TransitionProblem>(kRememberedFailures);
  std::vector<TransitionResult> failed_results_ = std::vector<TransitionResult>(kRememberedFailures);
  std::size_t failed_count_ = 0, failed_next_ = 0;
  std::uint64_t repeated_failures_ = 0;
};

// Foot centre of a swing spline at phase s in [0, 1] from a to b (the guess and x_des).
Eigen::Vector3d swing_spline(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double apex, double s);

}  // namespace quadpips::planning::swing_to
