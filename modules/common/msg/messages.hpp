#pragma once
// Every message that crosses a task boundary, in one place (docs/architecture.md section 2).
// Plain fixed-capacity, trivially copyable structs; each carries t_sample, the time of the
// measurement it is based on (PX4's timestamp_sample), so latency is always traceable.
// Large images travel as FrameRef into a FramePool (common/frame_pool.hpp), never by value.
#include <array>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "common/clock.hpp"
#include "common/frame_pool.hpp"

namespace quadpips::msg {

inline constexpr std::size_t kLegs = 4;          // LF, RF, LH, RH
inline constexpr std::size_t kJointsPerLeg = 3;  // hip abduction, hip flexion, knee
inline constexpr std::size_t kJoints = kLegs * kJointsPerLeg;

using Vec3f = std::array<double, 3>;
using Quatd = std::array<double, 4>;  // w, x, y, z
using Joints = std::array<double, kJoints>;

// A rigid transform parent_T_child as plain data (math::Pose on the hot side).
struct PoseData {
  Quatd rotation{1.0, 0.0, 0.0, 0.0};
  Vec3f translation{0.0, 0.0, 0.0};
};

// ---------------------------------------------------------------- HAL in/out (1 kHz)

struct ImuSample {
  Quatd orientation{1.0, 0.0, 0.0, 0.0};  // world_R_imu estimate of the IMU (w, x, y, z)
  Vec3f gyro{};                           // rad/s, IMU frame
  Vec3f accel{};                          // m/s^2 specific force, IMU frame
};

// One snapshot of every proprioceptive sensor, read by the HAL.
struct SensorSnapshot {
  TimeNs t_sample = 0;      // when the joint encoders were sampled
  std::uint64_t seq = 0;    // increments per snapshot; a gap means a lost one
  Joints q{};               // rad
  Joints dq{};              // rad/s
  Joints tau{};             // Nm measured / estimated
  ImuSample imu{};
  std::array<double, kLegs> foot_force{};  // N, where the robot measures it (Go2); else 0
  std::uint32_t fault_flags = 0;           // backend-specific (motor lost, CRC errors, ...)
};

enum class CommandMode : std::uint8_t {
  kPassive = 0,  // no torque (motor off)
  kDamp = 1,     // kp = 0, kd > 0: the safe fallback
  kActive = 2,   // full MIT-style command
};

// Joint-level command written to the HAL: tau = tau_ff + kp (q - q_m) + kd (dq - dq_m).
struct JointCommand {
  TimeNs t_sample = 0;  // t_sample of the state the command was computed from
  CommandMode mode = CommandMode::kPassive;
  Joints q{};
  Joints dq{};
  Joints kp{};
  Joints kd{};
  Joints tau_ff{};
};

// Ground truth from the simulation (evaluation, estimator ground-truth mode).
struct GroundTruth {
  TimeNs t_sample = 0;
  PoseData world_T_base{};
  Vec3f linear_velocity{};   // world frame
  Vec3f angular_velocity{};  // base frame
  std::array<bool, kLegs> foot_contact{};
  std::array<Vec3f, kLegs> foot_position{};  // world
};

// ---------------------------------------------------------------- depth camera (30 Hz)

inline constexpr int kDepthMaxWidth = 640;
inline constexpr int kDepthMaxHeight = 480;

// The payload of a depth frame slot. Depth along the optical axis in metres; invalid pixels are
// NaN (never 0, never a number that could be mistaken for a range).
struct DepthImage {
  TimeNs t_sample = 0;
  int width = 0;
  int height = 0;
  float fx = 0, fy = 0, cx = 0, cy = 0;
  PoseData world_T_camera{};  // at t_sample, from the state estimate (or ground truth in sim)
  std::array<float, static_cast<std::size_t>(kDepthMaxWidth) * kDepthMaxHeight> depth{};
};

// The camera task's health check of the depth stream (perception/depth_check): bad frames are
// counted and dropped there; the monitor stands the robot when no good frame came for too long.
struct DepthHealth {
  TimeNs t_sample = 0;     // of the newest frame read
  TimeNs last_good = -1;   // of the newest good (published) frame; -1: none yet
  std::uint8_t verdict = 0;  // perception::DepthVerdict of the newest frame (0: ok)
  std::uint64_t bad_frames = 0;  // dropped so far
};

// What travels on the channel: which pool slot holds the frame.
struct DepthFrame {
  TimeNs t_sample = 0;
  std::uint64_t seq = 0;
  FrameRef frame{};
};

// ---------------------------------------------------------------- commands

struct TwistCommand {
  TimeNs t_sample = 0;
  double vx = 0, vy = 0, yaw_rate = 0;  // base frame, m/s and rad/s
};

struct GoalCommand {
  TimeNs t_sample = 0;
  double x = 0, y = 0, yaw = 0;  // world
  double radius = 0.25;
  bool active = false;
};

// ---------------------------------------------------------------- state estimate (1 kHz)

struct BaseState {
  TimeNs t_sample = 0;
  PoseData world_T_base{};
  Vec3f linear_velocity{};   // world frame, m/s
  Vec3f angular_velocity{};  // base frame, rad/s
  Joints q{};
  Joints dq{};
  std::array<Vec3f, kLegs> foot_position{};  // world
  std::array<bool, kLegs> contact{};
  bool valid = false;
};

// ---------------------------------------------------------------- perception

// Steppability labels (docs/architecture.md section 5).
enum class Steppability : std::uint8_t { kUnknown = 0, kSteppable = 1, kPassable = 2, kNonPassable = 3 };

inline constexpr int kLabelMaxWidth = 640;
inline constexpr int kLabelMaxHeight = 480;
struct LabelImage {
  TimeNs t_sample = 0;  // the depth frame it was inferred from
  int width = 0;
  int height = 0;
  std::array<std::uint8_t, static_cast<std::size_t>(kLabelMaxWidth) * kLabelMaxHeight> label{};
};
struct StepLabels {
  TimeNs t_sample = 0;
  FrameRef frame{};
};
// The payload StepLabels.frame refers to (a FramePool<StepLabelFrame> owned by the steppability
// task): the labels of one depth frame together with that frame as the network saw it (the
// conditioned, model-sized depth, its intrinsics and its own world_T_camera at t_sample), so the
// egocan task can place the labels with the frame's pose after the robot has moved on
// (LeggedEgocan::apply_labels). depth and label are row-major width x height.
inline constexpr int kStepLabelMaxWidth = 320;
inline constexpr int kStepLabelMaxHeight = 240;
struct StepLabelFrame {
  TimeNs t_sample = 0;  // of the depth frame the labels were inferred from
  int width = 0;
  int height = 0;
  float fx = 0, fy = 0, cx = 0, cy = 0;
  PoseData world_T_camera{};
  static constexpr std::size_t kPixels = static_cast<std::size_t>(kStepLabelMaxWidth) * kStepLabelMaxHeight;
  std::array<float, kPixels> depth{};         // m along the optical axis, NaN invalid
  std::array<std::uint8_t, kPixels> label{};  // Steppability
};

// Lower cap of the legged egocan, I_low (5 channels + flags), in the egocan frame E at t_sample.
inline constexpr int kFloorMaxSize = 256;
namespace floor_flags {
inline constexpr std::uint8_t kObserved = 1u << 0;  // ever observed (else default ground)
inline constexpr std::uint8_t kValid = 1u << 1;     // holds a point now
}  // namespace floor_flags
struct EgocanFloorImage {
  TimeNs t_sample = 0;
  int size = 0;                 // square: size x size pixels
  double f_low = 0;             // cap focal length (pixels per unit x/|y|)
  PoseData world_T_egocan{};    // E: gravity-aligned, at the camera
  static constexpr std::size_t kPixels = static_cast<std::size_t>(kFloorMaxSize) * kFloorMaxSize;
  std::array<float, kPixels> abs_y{};                 // |y| below the camera, m
  std::array<std::array<float, 3>, kPixels> normal{};  // in E
  std::array<std::uint8_t, kPixels> label{};
  std::array<std::uint8_t, kPixels> flags{};
};
struct EgocanFloor {
  TimeNs t_sample = 0;
  FrameRef frame{};
};

// Convex planar regions (paper Sec. IV-E), in the world frame.
inline constexpr std::size_t kMaxRegions = 384;
inline constexpr std::size_t kMaxRegionVertices = 24;
struct PlanarRegion {
  std::uint32_t id = 0;
  PoseData world_T_region{};  // z along the plane normal, origin at the centroid
  Vec3f normal{};             // world
  std::uint8_t n_vertices = 0;
  std::array<std::array<double, 2>, kMaxRegionVertices> boundary{};  // region-frame xy, CCW, convex
  double area = 0;             // m^2
  // m: how far the origin lies inside the region's real edges, those beyond which the surface
  // ends (a drop, a wall, the unseen), not counting the edges it shares with coplanar
  // neighbours. Negative: not known (the boundary's own clearance, msg::region_clearance, stands
  // in: every edge of an exact world region is real).
  double edge_clearance = -1.0;
  std::uint32_t support = 0;   // pixels / cells behind it
  Steppability label = Steppability::kSteppable;
};
struct PlanarRegions {
  TimeNs t_sample = 0;
  std::uint32_t count = 0;
  std::array<PlanarRegion, kMaxRegions> regions{};
};

// ---------------------------------------------------------------- planning

inline constexpr std::size_t kMaxTorsoPath = 64;
struct TorsoPath {
  TimeNs t_sample = 0;
  std::uint32_t count = 0;
  std::array<PoseData, kMaxTorsoPath> poses{};
  PoseData local_goal{};  // q_LG
  bool reached_goal = false;
  bool valid = false;
};

inline constexpr std::size_t kMaxStances = 32;
inline constexpr std::uint32_t kNoRegion = UINT32_MAX;
struct Stance {
  std::array<bool, kLegs> in_contact{};
  std::array<Vec3f, kLegs> foot{};          // world
  std::array<std::uint32_t, kLegs> region{};  // PlanarRegion::id or kNoRegion
  PoseData torso{};                         // nominal torso pose for this stance
};
enum class PlanStatus : std::uint8_t { kNone = 0, kReachedGoal, kPartial, kNoPlan };
struct FootholdPlan {
  TimeNs t_sample = 0;
  PlanStatus status = PlanStatus::kNone;
  // A continuation (ReplanRequest::continuation): the request's t_sample; its stances[0] is the
  // previous plan's last stance. 0: planned from the measured stance.
  TimeNs continues = 0;
  std::uint32_t count = 0;
  std::array<Stance, kMaxStances> stances{};
};

// Whole-body reference x_ref, u_ref (paper eq. whole_to): x = [h (6), base pose (6), q (12)],
// u = [contact forces (12), joint velocities (12)].
inline constexpr std::size_t kStateDim = 24;
inline constexpr std::size_t kInputDim = 24;
inline constexpr std::size_t kMaxReferenceKnots = 256;
struct ReferenceKnot {
  double t = 0;  // s since the reference's t_sample
  std::array<double, kStateDim> x{};
  std::array<double, kInputDim> u{};
  std::array<bool, kLegs> contact{};
};
struct ReferenceTrajectory {
  TimeNs t_sample = 0;
  std::uint32_t count = 0;
  std::array<ReferenceKnot, kMaxReferenceKnots> knots{};
  bool valid = false;
  // Starts from a standing robot (all feet down, at rest): a late one may start on arrival. A
  // continuation (false) re-states the tail of the reference it replaces and must keep its times.
  bool from_rest = true;
};

// Why the reference task asks the foothold planner for a new plan (paper Sec. VI-A's monitor).
enum class ReplanCause : std::uint8_t {
  kNone = 0,
  kReferenceCompleted,  // the reference's last knot is (about to be) reached
  kTipping,             // base tilt beyond its limit, or off the reference's by too much
  kSwingToFailed,       // a transition's swing TO failed (see transition, ipopt_status)
};
struct ReplanRequest {
  TimeNs t_sample = 0;  // the state (or plan) it was raised from
  ReplanCause cause = ReplanCause::kNone;
  std::uint32_t transition = 0;  // kSwingToFailed: stance index i of the failed i -> i + 1
  std::int32_t ipopt_status = 0;  // kSwingToFailed: Ipopt's ApplicationReturnStatus
  // kReferenceCompleted ahead of time: plan on from the stance the current reference ends at
  // (end; before: the stance ahead of it, whose step fixes the next swing set), so that the
  // reference goes on without a stop.
  bool continuation = false;
  Stance before{}, end{};
};

// ---------------------------------------------------------------- control

inline constexpr std::size_t kMaxMpcKnots = 80;
inline constexpr std::size_t kMaxMpcSwings = 6;  // swing phases per leg within one horizon
// One leg's contact plan over the MPC horizon: the swing phases (s, on the state clock) with
// their touchdown footholds, and the foot's stance before the first. The whole-body controller
// takes its contact switches from these times, not from the knots (15 ms apart).
struct MpcLegPlan {
  struct Swing {
    double liftoff = 0, touchdown = 0;  // s
    Vec3f target{};                     // touchdown foot centre, world
    Vec3f normal{0, 0, 1};              // surface normal at the touchdown
    // The planned swing foot trajectory (control/swing's SwingTrajectory::through_apex): from
    // `lift` (foot centre at lift-off, world) to `target`, its apex height (world z) reached at
    // `apex_fraction` of the swing, arriving at `touchdown_speed` (m/s, downward).
    Vec3f lift{};
    double apex = 0, apex_fraction = 0.5, touchdown_speed = 0;
  };
  std::uint32_t count = 0;
  std::array<Swing, kMaxMpcSwings> swing{};
  Vec3f stance{};             // foot centre where the leg stands (or lifted off from)
  Vec3f stance_normal{0, 0, 1};
};
struct MpcSolution {
  TimeNs t_sample = 0;  // state it was solved from
  std::uint32_t count = 0;  // knots: x[0..count), u[0..count-1)
  double dt = 0.015;
  std::array<std::array<double, kStateDim>, kMaxMpcKnots> x{};
  std::array<std::array<double, kInputDim>, kMaxMpcKnots> u{};
  std::array<std::array<bool, kLegs>, kMaxMpcKnots> contact{};
  std::array<MpcLegPlan, kLegs> legs{};
  // The WBC's swing-foot targets: the planned swing trajectories of `legs` (true) or the feet
  // of x, u (false); control/mpc's MpcConfig::swing_from_solution.
  bool track_planned_swings = false;
  bool valid = false;
};

// What the 1 kHz controller is doing: standing up (joint space) or balancing (whole-body), and
// the contacts of the reference it tracks (the estimator's leg odometry takes its stance feet).
struct ControlStatus {
  TimeNs t_sample = 0;
  bool balancing = false;
  std::array<bool, kLegs> contact{true, true, true, true};
  std::uint64_t wbc_failures = 0;
};

enum class MonitorCause : std::uint8_t {
  kNone = 0,
  kAttitude,        // abnormal roll / pitch
  kJointVelocity,
  kJointTorque,
  kNotANumber,
  kStaleSnapshot,   // no new sensor snapshot for too long
  kFrozenImu,       // IMU bit-identical for too many snapshots (a real IMU always jitters)
  kOverrunStreak,   // the control rate group overran its budget repeatedly
  kBadFrame,
  kBadMessage,
  kOperatorStop,    // the operator asked the stack to stop (SIGINT / SIGTERM): hold, then damp
};
// kStand: the controller, healthy, lands the swings in progress and stands (its command stands);
// kHoldStance: stiff joint PD at the last good joints; kDamp: kp = 0.
enum class SafetyAction : std::uint8_t { kNone = 0, kHoldStance, kDamp, kStand };
struct SafetyStatus {
  TimeNs t_sample = 0;
  SafetyAction action = SafetyAction::kNone;
  MonitorCause cause = MonitorCause::kNone;
  std::uint64_t triggers = 0;
};

// Every message must stay a plain value.
static_assert(std::is_trivially_copyable_v<SensorSnapshot>);
static_assert(std::is_trivially_copyable_v<JointCommand>);
static_assert(std::is_trivially_copyable_v<DepthImage>);
static_assert(std::is_trivially_copyable_v<StepLabelFrame>);
static_assert(std::is_trivially_copyable_v<EgocanFloorImage>);
static_assert(std::is_trivially_copyable_v<PlanarRegions>);
static_assert(std::is_trivially_copyable_v<FootholdPlan>);
static_assert(std::is_trivially_copyable_v<ReferenceTrajectory>);
static_assert(std::is_trivially_copyable_v<MpcSolution>);
static_assert(std::is_trivially_copyable_v<ReplanRequest>);

}  // namespace quadpips::msg
