#include "stack/stack.hpp"
#include "stack/channels.hpp"
#include "stack/plan_trace.hpp"
#include "stack/tracking_trace.hpp"
#include "tasks/elevation_map_task.hpp"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "common/config/config.hpp"
#include "common/frame_pool.hpp"
#include "common/let_channel.hpp"
#include "common/msg/messages.hpp"
#include "common/msg/pose.hpp"
#include "common/robot/robot_description.hpp"
#include "control/estimator/estimator.hpp"
#include "common/math/se3.hpp"
#include "control/gait/gait.hpp"
#include "control/model/model.hpp"
#include "control/model/robot_model.hpp"
#include "control/monitor/monitor.hpp"
#include "control/standup/standup.hpp"
#include "control/mpc/mpc.hpp"
#include "control/mpc/wbc_reference.hpp"
#include "control/wbc/wbc.hpp"
#include "executive/task_table.hpp"
// superpixels before egocan: egocan.hpp declares a namespace-scope kEmpty that the enum would shadow
#include "perception/depth_check/depth_check.hpp"
#include "perception/regions/regions.hpp"
#include "perception/superpixels/superpixels.hpp"
#include "perception/egocan/egocan.hpp"
#include "perception/egocan/floor_profile.hpp"
#include "perception/steppability/labeller.hpp"
#include "planning/foothold_search/foothold_search.hpp"
#include "planning/reference/reference.hpp"
#include "planning/swing_to/swing_to.hpp"
#include "planning/torso_search/torso_search.hpp"
#include "hal/fault/fault_hal.hpp"
#ifdef QUADPIPS_HAVE_SIM
#include "hal/sim/sim_hal.hpp"
#include "sim_stub/terrain_regions.hpp"
#include "sim_stub/world.hpp"
#endif
#ifdef QUADPIPS_HAVE_LOG
#include "hal/log/recording_hal.hpp"
#include "hal/log/replay_hal.hpp"
#endif
#ifdef QUADPIPS_HAVE_GO2
#include "hal/go2/go2_hal.hpp"
#endif
#ifdef QUADPIPS_HAVE_CAN
#include "hal/can/can_hal.hpp"
#endif

namespace quadpips::app {

namespace model = control::model;

namespace {

using exec::Task;
using exec::TaskContext;

// MPC updates the tracking trace holds: 10 min at 50 Hz.
constexpr std::size_t kTraceCapacity = 30000;
constexpr std::size_t kPlanTraceCapacity = 2500;  // a plan every 50 ms for two minutes

double yaw_of(const msg::BaseState& s) { return math::yaw_of(msg::to_pose(s.world_T_base).rotation); }

struct HalReadTask final : Task {
  hal::Hal& hal;
  Channels& ch;
  msg::SensorSnapshot snap{};
  msg::GroundTruth gt{};
  HalReadTask(hal::Hal& h, Channels& c) : hal(h), ch(c) {}
  void step(const TaskContext& c) override {
    if (hal.read_sensors(snap)) ch.snapshot.write(snap, c.publish_now);
    if (hal.ground_truth(gt)) ch.ground_truth.write(gt, c.publish_now);
  }
};

struct EstimatorTask final : Task {
  Channels& ch;
  bool ground_truth_mode;
  control::StateEstimator kf;
  control::LegOdometry odometry;  // contact points of the stance feet, from the rigid-body model
  msg::SensorSnapshot snap{};
  msg::GroundTruth gt{};
  msg::BaseState out{};
  msg::ControlStatus status{};
  control::EstimatorInput in{};
  std::uint64_t last_seq = UINT64_MAX;
  EstimatorTask(Channels& c, const robot::RobotDescription& r, const model::RigidBodyModel& m, bool gt_mode,
                const control::EstimatorConfig& cfg)
      : ch(c), ground_truth_mode(gt_mode), kf(cfg), odometry(m, r.foot_radius) {}

  void step(const TaskContext& c) override {
    if (ch.snapshot.read(c.read_same_group, snap) == kNoLabel || snap.seq == last_seq) return;
    const double dt = last_seq == UINT64_MAX ? 0.001 : to_seconds(snap.t_sample - in.t_sample);
    last_seq = snap.seq;
    in.t_sample = snap.t_sample;
    in.dt = dt > 0 ? dt : 0.001;
    in.imu = snap.imu;
    in.q = snap.q;
    in.dq = snap.dq;
    // Stance feet for the leg odometry: those of the reference the WBC tracked last tick.
    in.contact = ch.control_status.read(c.read_same_group, status) != kNoLabel ? status.contact : msg::ControlStatus{}.contact;
    if (ground_truth_mode) {
      if (ch.ground_truth.read(c.read_same_group, gt) == kNoLabel) return;
      control::StateEstimator::from_ground_truth(gt, in, out);
    } else {
      odometry.compute(in);
      kf.step(in, out);
    }
    ch.base_state.write(out, c.publish_now);
  }
};

struct MonitorTask final : Task {
  Channels& ch;
  control::SafetyMonitor monitor;
  const exec::TaskStats* control_stats = nullptr;
  msg::SensorSnapshot snap{};
  msg::BaseState state{};
  msg::JointCommand safe{};
  msg::ControlStatus control{};
  msg::DepthHealth depth{};
  std::uint64_t last_seq = UINT64_MAX;
  const std::atomic<bool>* stop_requested = nullptr;  // Stack::request_stop()
  MonitorTask(Channels& c, const control::MonitorConfig& cfg) : ch(c), monitor(cfg) {}
  void step(const TaskContext& c) override {
    const bool have = ch.snapshot.read(c.read_same_group, snap) != kNoLabel;
    const bool have_state = ch.base_state.read(c.read_same_group, state) != kNoLabel;
    control::MonitorInput in;
    in.now = c.t_release;
    in.snapshot_fresh = have && snap.seq != last_seq;
    in.snapshot = have ? &snap : nullptr;
    in.state = have_state ? &state : nullptr;
    in.control_overrun_streak = control_stats ? control_stats->overrun_streak() : 0;
    in.stop_requested = stop_requested != nullptr && stop_requested->load(std::memory_order_relaxed);
    if (ch.control_status.read(c.read_same_group, control) != kNoLabel) in.reference_contact = control.contact;
    if (ch.depth_health.read(c.read, depth) != kNoLabel) in.depth = &depth;
    last_seq = have ? snap.seq : last_seq;
    const msg::SafetyStatus status = monitor.step(in);
    ch.safety.write(status, c.publish_now);
    if (monitor.safe_command(safe)) {
      safe.t_sample = status.t_sample;
      ch.safe_command.write(safe, c.publish_now);
    }
  }
};

// The `wbc` row: stand up in joint space (control/standup: from lying on hardware, skipped in a
// simulation that starts standing), then balance with the hierarchical whole-body controller:
// holding the stance until the MPC publishes a solution, then tracking its x*, u* (Sec. VII-B).
struct WbcTask final : Task {
  Channels& ch;
  control::WholeBodyController wbc;
  control::StandUp stand_up;
  control::mpc::SrbdModel srbd;
  control::WbcReference ref{};
  msg::BaseState state{};
  msg::MpcSolution solution{};
  msg::ControlStatus status{};
  msg::JointCommand cmd{};
  model::ConfigVector q = model::ConfigVector::Zero();
  model::VelocityVector v = model::VelocityVector::Zero();
  std::uint64_t tracked = 0;   // ticks on the MPC's reference
  std::uint64_t mpc_failures = 0;
  WbcTask(Channels& c, const robot::RobotDescription& r, const model::RigidBodyModel& m, const control::WbcConfig& cfg)
      : ch(c), wbc(m, cfg), stand_up(m, r, control::StandUpConfig{}, wbc), srbd(control::mpc::SrbdModel::build(m, r)) {}
  bool balancing() const { return stand_up.balancing(); }
  std::uint64_t failures() const { return stand_up.wbc_failures() + mpc_failures; }
  void step(const TaskContext& c) override {
    if (ch.base_state.read(c.read_same_group, state) == kNoLabel || !state.valid) return;
    const bool mpc = stand_up.balancing() && ch.mpc_solution.read(c.read, solution) != kNoLabel &&
                     control::mpc::sample_wbc_reference(srbd, solution, to_seconds(state.t_sample), ref);
    if (mpc) {
      ++tracked;
      control::state_to_model(state, q, v);
      if (wbc.step(q, v, ref).status == control::WbcStatus::kFailed) ++mpc_failures;
      wbc.command(ref, cmd);  // with the drives' damping and friction fed forward (WbcConfig)
    } else {
      if (tracked > 0) {  // the MPC went quiet: hold the stance where the robot now stands
        stand_up.reference().base_position.x() = state.world_T_base.translation[0];
        stand_up.reference().base_position.y() = state.world_T_base.translation[1];
      }
      stand_up.step(state, cmd);
    }
    cmd.t_sample = state.t_sample;
    ch.joint_command.write(cmd, c.publish_now);
    status.t_sample = state.t_sample;
    status.balancing = stand_up.balancing();
    status.contact = mpc ? ref.contact : msg::ControlStatus{}.contact;
    status.wbc_failures = failures();
    ch.control_status.write(status, c.publish_now);
  }
};

// The `mpc` row: the centroidal NMPC (one SQP iteration per update) walking the robot to the
// mission's goal once the WBC balances: the operator's twist heads along the line from where
// walking began to the goal (lateral offset and heading corrected), zero inside the goal radius;
// footholds snapped to the perceived planar regions where configured.
struct MpcTask final : Task {
  Channels& ch;
  control::mpc::CentroidalMpc mpc;
  control::Gait gait_spec;
  control::GaitSchedule gait;
  double speed;
  bool on_regions;
  msg::BaseState state{};
  msg::ControlStatus status{};
  msg::GoalCommand goal{};
  msg::PlanarRegions regions{};
  bool started = false;
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();
  double heading = 0.0;
  double walk_start = 0.0;  // s, state clock
  std::uint64_t updates = 0;
  double cost = 0.0, violation = 0.0;  // of the last update
  msg::TwistCommand twist{};
  // walking.reference: swing_to: the swing TO's reference (x_ref, u_ref and its contact
  // schedule) replaces the operator twist; until the first one, and after a dropped one, the
  // robot stands (zero twist, all feet down).
  bool follow_reference = false;
  std::unique_ptr<msg::ReferenceTrajectory> reference = std::make_unique<msg::ReferenceTrajectory>();
  TimeNs reference_t = -1;
  bool on_reference = false;
  std::uint64_t references = 0, late_references = 0;
  TimeNs max_lateness = 0;
  control::ContactSequence sequence{};
  TrackingTrace* trace = nullptr;  // `trace:`: what each update saw and tracked
  msg::SensorSnapshot snapshot{};  // the trace's measured joint torques
  // Stack::request_stop(): the walk ends - the swings in progress land, then the robot stands on
  // a zero twist, which the monitor's hold takes over.
  const std::atomic<bool>* stop_requested = nullptr;
  bool stopping = false;
  double stop_all_down = 0.0;  // s, state clock: the swings in progress have landed
  // The monitor's action. kStand: as an operator stop, the swings in progress land, then the MPC
  // stands; kHoldStance, kDamp: the joints are held, the MPC stands where the robot is (its
  // reference dropped). Back to none: the walk resumes from where the robot stands.
  msg::SafetyStatus safety{};
  msg::SafetyAction monitor_action = msg::SafetyAction::kNone;
  double stand_all_down = 0.0;  // s, state clock: the swings in progress when kStand came have landed
  // The terrain under the swings: the newest egocan floor image, held for the update
  // (perception.yaml `swing_terrain:`; without it, floor_pool stays null and swings clear their
  // ends only).
  struct FloorTerrain final : control::SwingTerrain {
    const msg::EgocanFloorImage* floor = nullptr;
    perception::FloorProfileSettings settings{};
    double highest_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const noexcept override {
      return floor != nullptr ? perception::highest_floor_between(*floor, a, b, settings)
                              : -std::numeric_limits<double>::infinity();
    }
  } terrain;
  FramePool<msg::EgocanFloorImage>* floor_pool = nullptr;
  msg::EgocanFloor floor{};
  const model::RigidBodyModel& model;
  std::unique_ptr<model::ModelData> model_data;  // the trace's whole-robot CoM (with `trace` only)
  MpcTask(Channels& c, const model::RigidBodyModel& m, const robot::RobotDescription& r, const control::mpc::MpcConfig& mc,
          const control::Gait& g, double v, bool use_regions, bool use_reference)
      : ch(c), mpc(m, r, mc), gait_spec(g), gait(g, 0.0), speed(v), on_regions(use_regions),
        follow_reference(use_reference), model(m) {}

  // The walk begins (or resumes) at t: reference mode stands until the swing TO's first
  // reference; twist mode starts its gait, the twist ramping in from walk_start.
  void begin_walk(double t) {
    if (follow_reference) {
      stand_from(t);
    } else {
      gait.set_gait(gait_spec, t);
    }
    walk_start = t;
  }
  // A zero twist (leaves reference mode).
  void stand_still() {
    twist = msg::TwistCommand{};
    twist.t_sample = state.t_sample;
    mpc.set_command(twist);
  }
  void stand_from(double t) {
    sequence.count = 1;
    sequence.start[0] = t;
    sequence.contact[0] = {true, true, true, true};
    gait.set_sequence(sequence);
  }
  // A new reference from the swing_to row: track it; an invalid one (tipping): stand. True while
  // the MPC is on a reference (the last one stays, its final knot held, until a newer one).
  bool take_reference(const TaskContext& c, double t) {
    if (ch.reference.read(c.read, *reference) != kNoLabel && reference->t_sample != reference_t) {
      reference_t = reference->t_sample;
      on_reference = reference->valid;
      if (on_reference) {
        ++references;
        // Published late (a real-time solve longer than its row's period): it starts from a
        // standing robot, so it starts now instead of partly in the past.
        const TimeNs late = state.t_sample - reference->t_sample;
        if (late > 0 && reference->from_rest) {
          ++late_references;
          max_lateness = std::max(max_lateness, late);
          reference->t_sample = state.t_sample;
        }
        mpc.set_reference(*reference);
        planning::reference::contact_sequence(*reference, sequence);
        gait.set_sequence(sequence);
      } else {
        stand_from(t);
      }
    }
    return on_reference;
  }

  void operator_twist(double t) {
    const Eigen::Vector2d p(state.world_T_base.translation[0], state.world_T_base.translation[1]);
    const Eigen::Vector2d to_goal = Eigen::Vector2d(goal.x, goal.y) - p;
    twist = msg::TwistCommand{};
    twist.t_sample = state.t_sample;
    if (!goal.active || to_goal.norm() < 0.5 * goal.radius) return;
    const double yaw = yaw_of(state);
    const Eigen::Vector2d dir(std::cos(heading), std::sin(heading));
    const Eigen::Vector2d off = p - origin;
    const double lateral = dir.x() * off.y() - dir.y() * off.x();  // left of the line: positive
    // Ramped in over the first second, and out over the last 0.3 m.
    const double ramp = std::min({1.0, t - walk_start, to_goal.norm() / 0.3});
    twist.vx = std::max(0.0, ramp) * speed;
    twist.vy = std::clamp(-1.0 * lateral, -0.15, 0.15) * std::cos(yaw - heading);
    twist.yaw_rate = std::clamp(-1.5 * math::wrap_angle(yaw - heading), -0.5, 0.5);
  }
  // The CoM and foot centres (world) of a state in the MPC's layout.
  void support(const control::mpc::StateVector& x, std::array<double, 3>& com_out,
               std::array<std::array<double, 3>, 4>& feet_out) const noexcept {
    const Eigen::Vector3d com = x.segment<3>(control::mpc::kIdxPos) +
                                control::mpc::rotation_zyx(x.segment<3>(control::mpc::kIdxEuler)) * mpc.srbd().com;
    com_out = {com.x(), com.y(), com.z()};
    std::array<Eigen::Vector3d, control::mpc::kLegs> feet;
    mpc.srbd().feet(x, control::mpc::InputVector::Zero(), feet, nullptr);
    for (std::size_t leg = 0; leg < 4; ++leg) feet_out[leg] = {feet[leg].x(), feet[leg].y(), feet[leg].z()};
  }
  void record(const TaskContext& c, double t, const msg::MpcSolution& sol) noexcept {
    TrackingSample smp;
    smp.t = t;
    smp.base = state.world_T_base.translation;
    const math::Vec3 rpy = math::rpy_from_quat(msg::to_pose(state.world_T_base).rotation);
    smp.rpy = {rpy.x(), rpy.y(), rpy.z()};
    smp.on_reference = on_reference && reference->count > 0;
    if (smp.on_reference) {  // what the MPC samples at t (x = [h (6), base pose (6), q (12)])
      planning::swing_to::StateVector xr;
      planning::reference::reference_state(*reference, t, xr);
      smp.reference = {xr(6), xr(7), xr(8)};
      support(xr, smp.reference_com, smp.reference_feet);
      smp.reference_vcom = {xr(0), xr(1), xr(2)};
      for (std::size_t j = 0; j < msg::kJoints; ++j) smp.reference_q[j] = xr(control::mpc::kIdxJoints + static_cast<int>(j));
      planning::reference::reference_state(*reference, t + kLookahead, xr);
      smp.reference_ahead = {xr(6), xr(7), xr(8)};
      planning::swing_to::StateVector x0, x1;
      planning::reference::reference_state(*reference, t - 0.5 * kRateStep, x0);
      planning::reference::reference_state(*reference, t + 0.5 * kRateStep, x1);
      for (std::size_t j = 0; j < msg::kJoints; ++j) smp.reference_dq[j] = (x1(control::mpc::kIdxJoints + static_cast<int>(j)) - x0(control::mpc::kIdxJoints + static_cast<int>(j))) / kRateStep;
    }
    if (sol.count > 0) {
      const auto k = std::min<std::size_t>(sol.count - 1, static_cast<std::size_t>(std::lround(kLookahead / sol.dt)));
      smp.plan_ahead = {sol.x[k][control::mpc::kIdxPos], sol.x[k][control::mpc::kIdxPos + 1], sol.x[k][control::mpc::kIdxPos + 2]};
      for (std::size_t leg = 0; leg < 4; ++leg) smp.force_z[leg] = sol.u[0][control::mpc::kIdxForce + 3 * leg + 2];
      for (std::size_t j = 0; j < msg::kJoints; ++j) smp.mpc_dq[j] = sol.u[0][control::mpc::kIdxJointVel + j];
    }
    support(mpc.measured_state(), smp.com, smp.feet);
    model::ConfigVector q;
    model::VelocityVector v;
    control::state_to_model(state, q, v);
    model.update_kinematics(q, v, *model_data);
    smp.com_full = {model_data->com.x(), model_data->com.y(), model_data->com.z()};
    smp.contact = sol.contact[0];
    if (ch.snapshot.read(c.read, snapshot) != kNoLabel) {
      for (std::size_t j = 0; j < msg::kJoints; ++j) {
        smp.tau[j] = snapshot.tau[j];
        smp.dq[j] = snapshot.dq[j];
        smp.q[j] = snapshot.q[j];
      }
    }
    smp.violation = mpc.report().violation;
    smp.step = mpc.report().step;
    trace->record(smp);
  }
  void step(const TaskContext& c) override {
    if (ch.base_state.read(c.read, state) == kNoLabel || !state.valid ||
        ch.control_status.read(c.read, status) == kNoLabel || !status.balancing) {
      return;
    }
    const double t = to_seconds(state.t_sample);
    if (!started) {  // the gait and the walking line begin where the WBC took over
      started = true;
      ch.goal.read(c.read, goal);
      origin = Eigen::Vector2d(state.world_T_base.translation[0], state.world_T_base.translation[1]);
      heading = std::atan2(goal.y - origin.y(), goal.x - origin.x());
      begin_walk(t);
    }
    ch.goal.read(c.read, goal);
    if (on_regions && ch.planar_regions.read(c.read, regions) != kNoLabel) mpc.set_regions(&regions);
    if (!stopping && stop_requested != nullptr && stop_requested->load(std::memory_order_relaxed)) {
      stopping = true;
      stop_all_down = gait.stand_after_swings(t);
    }
    const msg::SafetyAction action = ch.safety.read(c.read, safety) != kNoLabel ? safety.action : msg::SafetyAction::kNone;
    const bool held = action == msg::SafetyAction::kHoldStance || action == msg::SafetyAction::kDamp;
    if (action != monitor_action) {
      if (action == msg::SafetyAction::kStand) {
        stand_all_down = gait.stand_after_swings(t);
      } else if (held) {
        on_reference = false;
        stand_from(t);
      } else if (action == msg::SafetyAction::kNone) {
        on_reference = false;
        begin_walk(t);  // from where the robot stands; the twist ramps in again
      }
      monitor_action = action;
    }
    if (held || (action == msg::SafetyAction::kStand && !(on_reference && t < stand_all_down))) {
      if (on_reference) {
        on_reference = false;
        stand_from(t);
      }
      stand_still();
    } else if (action == msg::SafetyAction::kStand) {
      // on the reference until the swings in progress have landed on their footholds
    } else if (stopping) {
      // On a reference the swings land where it planned them (on the footholds); then, as in
      // twist mode at once, the MPC stands on a zero twist.
      if (!(on_reference && t < stop_all_down)) stand_still();
    } else if (follow_reference) {
      // set_command() would leave reference mode: only while there is no reference.
      twist = msg::TwistCommand{};
      twist.t_sample = state.t_sample;
      if (!take_reference(c, t)) mpc.set_command(twist);
    } else {
      operator_twist(t);
      mpc.set_command(twist);
    }
    const bool have_floor = floor_pool != nullptr && ch.egocan_floor.read(c.read, floor) != kNoLabel &&
                            floor_pool->retain(floor.frame);
    terrain.floor = have_floor ? floor_pool->get(floor.frame) : nullptr;
    mpc.set_terrain(floor_pool != nullptr ? &terrain : nullptr);
    const msg::MpcSolution& sol = mpc.step(state, gait);
    if (have_floor) floor_pool->release(floor.frame);
    terrain.floor = nullptr;
    if (trace != nullptr) record(c, t, sol);
    ++updates;
    cost = mpc.report().cost;
    violation = mpc.report().violation;
    ch.mpc_solution.write(sol, c.publish);
  }
};

// Applies the monitor's safe command when it has taken over, the controller's otherwise. Holding
// the stance keeps the feed-forward torques of the last healthy controller command (they carry
// the robot's weight), so the stiff joint PD of the hold does not have to.
struct HalWriteTask final : Task {
  hal::Hal& hal;
  Channels& ch;
  msg::SafetyStatus safety{};
  msg::JointCommand cmd{};
  msg::Joints last_good_tau{};
  std::uint64_t overridden = 0;
  HalWriteTask(hal::Hal& h, Channels& c) : hal(h), ch(c) {}
  void step(const TaskContext& c) override {
    const bool have_safety = ch.safety.read(c.read_same_group, safety) != kNoLabel;
    const bool monitor_commands = safety.action == msg::SafetyAction::kHoldStance || safety.action == msg::SafetyAction::kDamp;
    if (have_safety && monitor_commands && ch.safe_command.read(c.read_same_group, cmd) != kNoLabel) {
      ++overridden;
      if (safety.action == msg::SafetyAction::kHoldStance) {
        for (std::size_t j = 0; j < msg::kJoints; ++j) cmd.tau_ff[j] = cmd.kp[j] > 0.0 ? last_good_tau[j] : 0.0;
      }
      hal.write_command(cmd);
      return;
    }
    if (ch.joint_command.read(c.read_same_group, cmd) != kNoLabel) {
      last_good_tau = cmd.tau_ff;
      hal.write_command(cmd);
    }
  }
};

// Polls the camera; new frames are checked (perception/depth_check), a bad one counted and
// dropped, a good one goes into the frame pool and out as a FrameRef. The newest few published
// frames stay referenced here, so a consumer that reads the ref a period later can still retain it.
struct CameraReadTask final : Task {
  static constexpr std::size_t kKeep = 3;
  hal::Hal& hal;
  Channels& ch;
  FramePool<msg::DepthImage>& pool;
  perception::DepthCheck check;
  msg::DepthHealth health{};
  std::array<FrameRef, kKeep> kept{};
  std::size_t next = 0;
  std::uint64_t seq = 0, dropped = 0;
  CameraReadTask(hal::Hal& h, Channels& c, FramePool<msg::DepthImage>& p, const perception::DepthCheckSettings& s)
      : hal(h), ch(c), pool(p), check(s) {}
  void step(const TaskContext& c) override {
    const FrameRef ref = pool.acquire();
    if (!ref.valid()) {
      ++dropped;
      return;
    }
    msg::DepthImage* img = pool.get(ref);
    if (!hal.read_depth(*img)) {
      pool.release(ref);
      return;
    }
    const perception::DepthVerdict v = check.check(*img);
    health.t_sample = img->t_sample;
    health.verdict = static_cast<std::uint8_t>(v);
    if (v != perception::DepthVerdict::kOk) {
      ++health.bad_frames;
      pool.release(ref);
      ch.depth_health.write(health, c.publish_now);
      return;
    }
    health.last_good = img->t_sample;
    ch.depth_health.write(health, c.publish_now);
    pool.release(kept[next]);
    kept[next] = ref;
    next = (next + 1) % kKeep;
    ch.depth_frame.write(msg::DepthFrame{img->t_sample, ++seq, ref}, c.publish);
  }
};

// Keeps the newest few published frames of a pool referenced, so that a consumer reading the
// ref a period later can still retain it.
template <typename T, std::size_t Keep = 3>
struct PublishedFrames {
  FramePool<T>& pool;
  std::array<FrameRef, Keep> kept{};
  std::size_t next = 0;
  explicit PublishedFrames(FramePool<T>& p) : pool(p) {}
  void keep(FrameRef r) {
    pool.release(kept[next]);
    kept[next] = r;
    next = (next + 1) % Keep;
  }
};

// The legged egocan: propagation by the base motion at 200 Hz, and insertion of every new depth
// frame (same rate group: one thread touches the egocan), publishing I_low into a floor pool.
struct EgocanTasks {
  Channels& ch;
  perception::EgocanPipeline pipeline;
  FramePool<msg::DepthImage>& depth_pool;
  FramePool<msg::EgocanFloorImage> floor_pool{6};  // 3 kept, the one being written, regions and mpc each holding one
  PublishedFrames<msg::EgocanFloorImage> published{floor_pool};
  msg::BaseState state{};
  msg::DepthFrame frame{};
  std::uint64_t last_seq = 0, inserted = 0, stale = 0;
  EgocanTasks(Channels& c, const perception::EgocanSettings& s, const math::Pose& base_T_camera,
              FramePool<msg::DepthImage>& pool)
      : ch(c), pipeline(s, base_T_camera), depth_pool(pool) {}

  struct Propagate final : Task {
    EgocanTasks* e = nullptr;
    void step(const TaskContext& c) override {
      if (e->ch.base_state.read(c.read, e->state) != kNoLabel && e->state.valid) e->pipeline.on_base_state(e->state);
    }
  } propagate;

  // Steppability labels (the steppability row, 5 Hz): placed with their own frame's pose, after
  // this tick's frame so that its points get them too (set by the stack when that row runs).
  FramePool<msg::StepLabelFrame>* label_pool = nullptr;
  msg::StepLabels labels{};
  TimeNs last_labels = -1;
  std::uint64_t labels_applied = 0, labels_too_old = 0, labels_stale = 0;
  bool apply_labels(const TaskContext& c) {
    if (label_pool == nullptr || ch.step_labels.read(c.read, labels) == kNoLabel || labels.t_sample == last_labels) return false;
    last_labels = labels.t_sample;
    if (!label_pool->retain(labels.frame)) {
      ++labels_stale;
      return false;
    }
    const bool applied = pipeline.on_step_labels(*label_pool->get(labels.frame));
    label_pool->release(labels.frame);
    ++(applied ? labels_applied : labels_too_old);
    return applied;
  }

  struct Insert final : Task {
    EgocanTasks* e = nullptr;
    void step(const TaskContext& c) override {
      const bool fresh_frame = e->ch.depth_frame.read(c.read, e->frame) != kNoLabel && e->frame.seq != e->last_seq;
      bool changed = false;
      if (fresh_frame) {
        e->last_seq = e->frame.seq;
        if (e->depth_pool.retain(e->frame.frame)) {
          e->pipeline.on_depth_frame(*e->depth_pool.get(e->frame.frame));
          e->depth_pool.release(e->frame.frame);
          ++e->inserted;
          changed = true;
        } else {
          ++e->stale;  // recycled before we got to it
        }
      }
      changed = e->apply_labels(c) || changed;
      if (!changed) return;
      const FrameRef out = e->floor_pool.acquire();
      if (!out.valid()) return;
      e->pipeline.publish_floor(*e->floor_pool.get(out));
      e->published.keep(out);
      e->ch.egocan_floor.write(msg::EgocanFloor{e->floor_pool.get(out)->t_sample, out}, c.publish);
    }
  } insert;
};

// Superpixels over the floor image and their convex planar regions (20 Hz).
struct RegionsTask final : Task {
  Channels& ch;
  FramePool<msg::EgocanFloorImage>& floor_pool;
  perception::Superpixels superpixels;
  perception::ConvexRegions convex;
  double foot_radius;
  double ground_margin;
  msg::EgocanFloor floor{};
  msg::PlanarRegions regions{};
  msg::BaseState state{};
  TimeNs last = -1;
  RegionsTask(Channels& c, FramePool<msg::EgocanFloorImage>& pool, const perception::RegionSettings& s, double foot_r)
      : ch(c), floor_pool(pool), superpixels(s.superpixels), convex(perception::with_foot_radius(s.regions, foot_r)), foot_radius(foot_r),
        ground_margin(s.superpixels.default_ground_margin) {}
  void step(const TaskContext& c) override {
    if (ch.egocan_floor.read(c.read, floor) == kNoLabel || floor.t_sample == last) return;
    // The start floor is the one under the stance at the first update (sized by the robot).
    if (!superpixels.has_default_ground()) {
      if (ch.base_state.read(c.read, state) == kNoLabel || !state.valid) return;
      superpixels.set_default_ground(perception::start_floor(state, foot_radius, ground_margin));
    }
    if (!floor_pool.retain(floor.frame)) return;
    last = floor.t_sample;
    superpixels.update(*floor_pool.get(floor.frame));
    floor_pool.release(floor.frame);
    convex.convexify(superpixels, regions);
    ch.planar_regions.write(regions, c.publish);
  }
};

// The `steppability` row (paper Sec. IV-B: inference in its own thread at 5 Hz): the newest
// depth frame, copied out of the camera's pool at once (its slots recycle within ~100 ms),
// conditioned and labelled by the network; the labelled frame goes to the egocan task, which
// places the labels with the frame's own pose. A failed, stale or slow inference publishes
// nothing: the egocan never waits, and points inserted meanwhile keep what they have.
struct SteppabilityTask final : Task {
  Channels& ch;
  FramePool<msg::DepthImage>& depth_pool;
  perception::SteppabilityLabeller labeller;
  FramePool<msg::StepLabelFrame> label_pool{3};
  PublishedFrames<msg::StepLabelFrame, 2> published{label_pool};
  std::unique_ptr<msg::DepthImage> copy = std::make_unique<msg::DepthImage>();
  msg::DepthFrame frame{};
  std::uint64_t last_seq = 0, stale = 0, pool_exhausted = 0;
  SteppabilityTask(Channels& c, FramePool<msg::DepthImage>& pool, const perception::StepLabellerSettings& s)
      : ch(c), depth_pool(pool), labeller(s) {}
  void step(const TaskContext& c) override {
    if (ch.depth_frame.read(c.read, frame) == kNoLabel || frame.seq == last_seq) return;
    last_seq = frame.seq;
    if (!depth_pool.retain(frame.frame)) {
      ++stale;
      return;
    }
    *copy = *depth_pool.get(frame.frame);
    depth_pool.release(frame.frame);
    const FrameRef out = label_pool.acquire();
    if (!out.valid()) {
      ++pool_exhausted;
      return;
    }
    if (labeller.step(*copy, c.t_release, *label_pool.get(out)) != perception::LabelStatus::kLabelled) {
      label_pool.release(out);
      return;
    }
    published.keep(out);
    ch.step_labels.write(msg::StepLabels{label_pool.get(out)->t_sample, out}, c.publish);
  }
};

struct TorsoSearchTask final : Task {
  Channels& ch;
  planning::TorsoSearch search;
  msg::PlanarRegions regions{};
  msg::BaseState state{};
  msg::GoalCommand goal{};
  TorsoSearchTask(Channels& c, const planning::TorsoSearchParams& p) : ch(c), search(p) {}
  void step(const TaskContext& c) override {
    if (ch.planar_regions.read(c.read, regions) == kNoLabel || ch.base_state.read(c.read, state) == kNoLabel ||
        ch.goal.read(c.read, goal) == kNoLabel) {
      return;
    }
    ch.torso_path.write(search.step(regions, state, goal), c.publish);
  }
};

struct FootholdSearchTask final : Task {
  Channels& ch;
  planning::FootholdSearch search;
  msg::PlanarRegions regions{};
  msg::BaseState state{};
  msg::TorsoPath torso{};
  std::uint64_t plans = 0;
  std::uint64_t acyclic_retries = 0;  // plans from the acyclic retry (acyclic_when_stuck)
  msg::PlanStatus last_status = msg::PlanStatus::kNone;
  std::uint32_t last_count = 0;
  // With a swing_to row the plans are made on its requests (the replan channel: a reference
  // completed, a transition failed, tipping), as the paper's monitor triggers re-planning; a plan
  // nobody takes costs the planner's whole budget every 50 ms. Without one: every release.
  bool on_request = false;
  msg::ReplanRequest request{};
  TimeNs served = -1;  // the newest request planned for
  std::uint64_t skipped = 0;
  PlanTrace* trace = nullptr;  // `trace:`: every plan, the torso path it searched toward, its regions
  FootholdSearchTask(Channels& c, const planning::FootholdSearchParams& p) : ch(c), search(p) {}
  void step(const TaskContext& c) override {
    if (ch.planar_regions.read(c.read, regions) == kNoLabel || ch.base_state.read(c.read, state) == kNoLabel ||
        ch.torso_path.read(c.read, torso) == kNoLabel) {
      return;
    }
    if (on_request) {
      if (ch.replan.read(c.read, request) == kNoLabel || request.t_sample <= served) {
        ++skipped;
        return;
      }
      served = request.t_sample;
    }
    const msg::FootholdPlan& plan =
        on_request && request.continuation ? search.continue_from(regions, request, torso) : search.step(regions, state, torso);
    ++plans;
    if (search.stats().acyclic_retry) ++acyclic_retries;
    if (trace != nullptr) trace->record(to_seconds(c.t_release), plan, torso, regions);
    last_status = plan.status;
    last_count = plan.count;
    ch.foothold_plan.write(plan, c.publish);
    ch.plan_regions.write(regions, c.publish);  // the swing TO looks the plan's region ids up here
  }
};

// region_source: world (simulation only): the world's exact geometry as planar regions, the
// planners' input without perception (as the ground-truth estimator is for the state): the
// regions near the robot, as a local map, so that a world of any size fits the message.
#ifdef QUADPIPS_HAVE_SIM
struct WorldRegionsTask final : Task {
  Channels& ch;
  sim::LocalTerrainRegions local;
  msg::BaseState state{};
  std::unique_ptr<msg::PlanarRegions> regions = std::make_unique<msg::PlanarRegions>();
  std::size_t left_out = 0;  // in the last update: near but beyond the message's capacity
  WorldRegionsTask(Channels& c, std::vector<msg::PlanarRegion> all, double radius) : ch(c), local(std::move(all), radius) {}
  void step(const TaskContext& c) override {
    if (ch.base_state.read(c.read, state) == kNoLabel || !state.valid) return;
    left_out = local.select(state.world_T_base.translation[0], state.world_T_base.translation[1], *regions);
    regions->t_sample = c.t_release;
    ch.planar_regions.write(*regions, c.publish);
  }
};
#endif

// The `swing_to` row (paper Sec. V-D, VI-A): while the robot stands (no reference yet, or the
// last one completed), the newest foothold plan made since then becomes the MPC's reference:
// its first `transitions` stance transitions, one Ipopt subproblem each, chained from the
// measured state and assembled. Stop-and-go: each reference starts where the previous one left
// the robot standing; with walking.continuous the plan's next stances continue the reference
// before it ends (extend()), and once they run out a plan made from the stance the reference
// ends at (receding(): the planner's continue_from) goes on from there, so the robot stops only
// when no plan continues it. A failed transition is never handed on: the converged ones before it are
// (if any), and a ReplanRequest names the transition and Ipopt's status; with none converged
// the robot keeps standing until a newer plan. Tipping off the reference drops it (the MPC holds
// the stance). Ipopt allocates: this row is the planner's low-priority rate group.
struct SwingToTask final : Task {
  Channels& ch;
  control::mpc::SrbdModel srbd;
  planning::swing_to::SwingTrajectoryOptimizer to;
  planning::reference::ReferenceConfig rcfg{};
  planning::reference::ReplanMonitor monitor{rcfg};
  std::size_t transitions;
  bool continuous;
  std::vector<planning::swing_to::TransitionResult> results, next;
  std::size_t used = 0;       // transitions in the current reference (results[0..used))
  std::size_t plan_next = 0;  // the plan's stance the current reference ends at
  TimeNs ref_start = 0;
  bool extended = false;      // the current reference's continuation was attempted
  std::uint64_t continuations = 0;
  std::unique_ptr<msg::FootholdPlan> plan = std::make_unique<msg::FootholdPlan>();
  std::unique_ptr<msg::PlanarRegions> regions = std::make_unique<msg::PlanarRegions>();
  std::unique_ptr<msg::ReferenceTrajectory> ref = std::make_unique<msg::ReferenceTrajectory>();
  std::unique_ptr<msg::ReferenceTrajectory> next_ref = std::make_unique<msg::ReferenceTrajectory>();  // extend()
  std::unique_ptr<msg::FootholdPlan> next_plan = std::make_unique<msg::FootholdPlan>();  // receding()
  std::unique_ptr<msg::PlanarRegions> next_regions = std::make_unique<msg::PlanarRegions>();
  TimeNs continuation_asked = -1;  // the continuation request for the current plan's end (-1: none)
  std::uint64_t receded = 0;       // plans continued onto without a stop
  msg::BaseState state{};
  msg::ControlStatus status{};
  msg::SafetyStatus safety{};
  bool active = false;
  std::uint64_t aborted = 0;  // references cut short by a monitor stand or hold
  TimeNs ref_end = -1;  // state clock: the last reference's end (a plan must be newer)
  std::uint64_t solves = 0, solved_transitions = 0, failed = 0, references = 0, tipping = 0, iterations = 0;
  double solve_ms_total = 0.0, solve_ms_max = 0.0;
  std::string last_failure;
  SwingToTask(Channels& c, const model::RigidBodyModel& m, const robot::RobotDescription& r, int n,
              const planning::swing_to::SwingToConfig& cfg, bool cont)
      : ch(c), srbd(control::mpc::SrbdModel::build(m, r)), to(srbd, cfg), transitions(static_cast<std::size_t>(n)),
        continuous(cont), results(static_cast<std::size_t>(n)), next(static_cast<std::size_t>(n)) {}

  void count(std::span<const planning::swing_to::TransitionResult> r, std::size_t ok) {
    for (std::size_t i = 0; i < std::min(r.size(), ok + 1); ++i) {
      iterations += static_cast<std::uint64_t>(r[i].iterations);
      solve_ms_total += r[i].solve_ms;
      solve_ms_max = std::max(solve_ms_max, r[i].solve_ms);
    }
    solved_transitions += ok;
  }
  // Continuous walking: once the current reference's last transition has begun, the plan's next
  // stances are solved from that transition's final state and published as a reference that
  // re-states the last transition (same knots, same times) and goes on from there; the MPC takes
  // it mid-transition without a seam. Nothing converged: the current reference runs out and the
  // robot stops to re-plan as in stop-and-go.
  void extend(const TaskContext& c, std::size_t new_plan_at = 0) {
    extended = true;
    const std::size_t m = std::min(transitions - 1, plan->count - 1 - plan_next);
    next[0] = results[used - 1];
    const planning::swing_to::StateVector start = results[used - 1].x[planning::swing_to::kKnots];
    const std::size_t ok = to.solve_plan(*plan, plan_next, *regions, std::span(next.data() + 1, m), true, &start);
    count(std::span<const planning::swing_to::TransitionResult>(next.data() + 1, m), ok);
    if (ok < m) {
      ++failed;
      last_failure = next[1 + ok].message;
      request(c, msg::ReplanCause::kSwingToFailed, next[1 + ok].transition, next[1 + ok].ipopt_status);
    }
    if (ok == 0) return;
    const TimeNs t_start = ref_start + static_cast<TimeNs>(used - 1) * from_seconds(to.config().horizon);
    planning::reference::AssemblyReport rep;
    // Assembled aside: a refusal leaves the reference the MPC is tracking (and the monitor checks).
    if (!planning::reference::assemble(std::span<const planning::swing_to::TransitionResult>(next.data(), 1 + ok), t_start, rcfg,
                                       *next_ref, rep, new_plan_at)) {
      ++failed;
      request(c, msg::ReplanCause::kSwingToFailed, rep.transition, rep.ipopt_status);
      return;
    }
    ref.swap(next_ref);
    ref->from_rest = false;
    ch.reference.write(*ref, c.publish);
    ++references;
    ++continuations;
    results.swap(next);
    used = 1 + ok;
    plan_next += ok;
    ref_start = t_start;
    ref_end = ref->t_sample + from_seconds(ref->knots[ref->count - 1].t);
    extended = false;
  }

  // Receding plans: the current plan's stances are all in the reference. Once its second-to-last
  // transition has begun, ask the planner to plan on from the stance the reference ends at; when
  // the last transition begins, continue onto that plan (extend() from its stance 0). Later than
  // half a transition the continuation would reach the MPC after the touch-down it re-states:
  // give up and stop as in stop-and-go.
  void receding(const TaskContext& c, TimeNs last_begins, TimeNs horizon) {
    if (continuation_asked < 0) {
      if (state.t_sample < last_begins - horizon || plan->count < 2) return;
      msg::ReplanRequest q;
      q.t_sample = state.t_sample;
      q.cause = msg::ReplanCause::kReferenceCompleted;
      q.continuation = true;
      q.before = plan->stances[plan->count - 2];
      q.end = plan->stances[plan->count - 1];
      ch.replan.write(q, c.publish);
      continuation_asked = q.t_sample;
      return;
    }
    if (state.t_sample < last_begins) return;
    if (state.t_sample > last_begins + horizon / 2) {
      extended = true;
      return;
    }
    if (ch.foothold_plan.read(c.read, *next_plan) == kNoLabel || next_plan->continues != continuation_asked ||
        ch.plan_regions.read(c.read, *next_regions) == kNoLabel) {
      return;  // not answered yet
    }
    if (next_plan->count < 2) {  // nothing to go on with: stop at the end of this one
      extended = true;
      return;
    }
    plan.swap(next_plan);
    regions.swap(next_regions);
    plan_next = 0;
    continuation_asked = -1;
    ++receded;
    extend(c, 1);
  }

  void request(const TaskContext& c, msg::ReplanCause cause, std::uint32_t transition, std::int32_t ipopt) {
    msg::ReplanRequest q;
    q.t_sample = state.t_sample;
    q.cause = cause;
    q.transition = transition;
    q.ipopt_status = ipopt;
    ch.replan.write(q, c.publish);
  }
  void step(const TaskContext& c) override {
    if (ch.base_state.read(c.read, state) == kNoLabel || !state.valid || ch.control_status.read(c.read, status) == kNoLabel ||
        !status.balancing) {
      return;
    }
    if (ch.safety.read(c.read, safety) != kNoLabel && safety.action != msg::SafetyAction::kNone) {
      // The monitor stands or holds the robot: the reference goes no further (a hold voids it; a
      // stand lets the MPC land the swings in progress on it), and what is planned next starts
      // from where the robot stands once the walk resumes (a plan must be newer than that).
      if (active) {
        ++aborted;
        active = false;
        if (safety.action != msg::SafetyAction::kStand) {
          ref->valid = false;
          ref->t_sample = state.t_sample;
          ch.reference.write(*ref, c.publish);
        }
      }
      ref_end = state.t_sample;
      return;
    }
    if (active) {
      const msg::ReplanRequest q = monitor.check(*ref, state);
      if (q.cause == msg::ReplanCause::kTipping) {
        ++tipping;
        active = false;
        ref_end = state.t_sample;
        ref->valid = false;
        ref->t_sample = state.t_sample;
        ch.reference.write(*ref, c.publish);
        ch.replan.write(q, c.publish);
        return;
      }
      if (q.cause != msg::ReplanCause::kReferenceCompleted) {  // still on it
        const TimeNs horizon = from_seconds(to.config().horizon);
        const TimeNs last_begins = ref_start + static_cast<TimeNs>(used - 1) * horizon;
        if (continuous && !extended) {
          if (plan_next + 1 < plan->count) {
            if (state.t_sample >= last_begins) extend(c);
          } else {
            receding(c, last_begins, horizon);
          }
        }
        return;
      }
      active = false;
    }
    // Standing: ask the planner for a plan made from here (it plans on request, not at 20 Hz).
    const bool fresh = ch.foothold_plan.read(c.read, *plan) != kNoLabel && ch.plan_regions.read(c.read, *regions) != kNoLabel &&
                       plan->t_sample > ref_end;
    continuation_asked = -1;
    if (!fresh || plan->count < 2 || plan->continues != 0) {  // none made since the robot stood again, or no step in it
      request(c, msg::ReplanCause::kReferenceCompleted, 0, 0);
      return;
    }
    const std::size_t n = std::min<std::size_t>(plan->count - 1, transitions);
    const planning::swing_to::StateVector x0 = srbd.state_from(state, yaw_of(state));
    const std::size_t ok = to.solve_plan(*plan, 0, *regions, std::span(results.data(), n), true, &x0);
    ++solves;
    if (ok < n) {
      ++failed;
      last_failure = results[ok].message;
      request(c, msg::ReplanCause::kSwingToFailed, results[ok].transition, results[ok].ipopt_status);
    }
    ref_end = plan->t_sample;  // the next plan must be newer than this one
    if (ok == 0) return;
    planning::reference::AssemblyReport rep;
    // The reference starts when the MPC can first see it (this row's LET publication): the robot
    // stands until then, and every transition begins with all feet down.
    if (!planning::reference::assemble(std::span<const planning::swing_to::TransitionResult>(results.data(), ok),
                                       std::max(state.t_sample, c.t_publish), rcfg, *ref, rep)) {
      ++failed;
      request(c, msg::ReplanCause::kSwingToFailed, rep.transition, rep.ipopt_status);
      return;
    }
    ref->from_rest = true;
    ch.reference.write(*ref, c.publish);
    ++references;
    active = true;
    used = ok;
    plan_next = ok;
    ref_start = ref->t_sample;
    extended = false;
    ref_end = ref->t_sample + from_seconds(ref->knots[ref->count - 1].t);
  }
};

control::MonitorConfig monitor_config(const robot::RobotDescription& r, const control::MonitorTunables& t) {
  control::MonitorConfig m;
  for (std::size_t j = 0; j < msg::kJoints; ++j) {
    m.max_joint_torque[j] = t.joint_torque_factor * r.limits[j].tau_max;
    m.hold_kp[j] = r.kp[j % msg::kJointsPerLeg];
    m.hold_kd[j] = r.kd[j % msg::kJointsPerLeg];
    m.damp_kd[j] = r.kd[j % msg::kJointsPerLeg];
    m.nominal_q[j] = r.nominal_joints[j];
  }
  double max_dq = 0;
  for (const auto& l : r.limits) max_dq = std::max(max_dq, l.dq_max);
  m.max_joint_velocity = t.joint_velocity_factor * max_dq;
  m.limit_samples = t.limit_samples;
  m.resume_after = from_seconds(t.resume_after);
  m.depth_timeout = from_seconds(t.depth_timeout);
  m.max_resumes = t.max_resumes;
  return m;
}

}  // namespace

struct Stack::Impl {
  cli::StackConfig cfg;
  std::atomic<bool> stop_requested{false};  // request_stop(): the walk stops, the monitor holds, damps, the run ends
  // status(): published by the tick hook, from what its own thread owns (the 1 kHz group: the
  // monitor, the simulation's judge).
  std::atomic<std::int64_t> status_t{0};
  std::atomic<double> status_progress{-1.0};
  std::atomic<std::uint8_t> status_action{0};
  robot::RobotDescription robot;
  std::unique_ptr<hal::Hal> hal;
  std::unique_ptr<hal::FaultInjectionHal> faults;  // wraps `hal` when faults are configured
#ifdef QUADPIPS_HAVE_LOG
  std::unique_ptr<hal::RecordingHal> recorder;  // wraps the outermost HAL (destroyed first)
  hal::RecordingStats recorded{};
  hal::ReplayHal* replay = nullptr;
#endif
#ifdef QUADPIPS_HAVE_SIM
  hal::SimHal* sim = nullptr;
#endif
  std::unique_ptr<Channels> ch = std::make_unique<Channels>();
  std::unique_ptr<FramePool<msg::DepthImage>> depth_pool = std::make_unique<FramePool<msg::DepthImage>>(6);
  exec::Executive ex{exec::stack_task_table()};
  std::unique_ptr<HalReadTask> hal_read;
  std::unique_ptr<EstimatorTask> estimator;
  std::unique_ptr<MonitorTask> monitor;
  std::unique_ptr<model::RigidBodyModel> model;
  std::unique_ptr<WbcTask> wbc;
  std::unique_ptr<MpcTask> mpc;
  std::unique_ptr<TrackingTrace> trace;  // `trace:` only
  std::unique_ptr<PlanTrace> plan_trace;  // `trace:` with a foothold search
  std::unique_ptr<HalWriteTask> hal_write;
  std::unique_ptr<CameraReadTask> camera;
  std::unique_ptr<EgocanTasks> egocan;
  std::unique_ptr<SteppabilityTask> steppability;
  std::unique_ptr<RegionsTask> regions;
  std::unique_ptr<TorsoSearchTask> torso;
  std::unique_ptr<FootholdSearchTask> footholds;
#ifdef QUADPIPS_HAVE_SIM
  std::unique_ptr<WorldRegionsTask> world_regions;
#endif
  std::unique_ptr<ElevationMapTask> elevation_map;
  std::unique_ptr<SwingToTask> swing_to;
  bool ran = false;
};

Stack::Stack(const cli::StackConfig& cfg) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.cfg = cfg;
  s.robot = robot::load_robot(cfg.robot_yaml);
  if (cfg.hal == "sim") {
#ifdef QUADPIPS_HAVE_SIM
    hal::SimConfig sc;
    sc.robot_yaml = cfg.robot_yaml;
    sc.world_yaml = cfg.world_yaml;
    sc.seed = cfg.seed;
    sc.camera_rate_hz = cfg.camera_rate_hz;
    sc.options.impratio = s.robot.contact_impratio;
    // The stack labels its frames with the steppability network; the simulator's ground-truth
    // labels are for tests and tools (rendering them cost 10 % of a trial).
    sc.labels = false;
    auto sim = hal::make_sim_hal(sc);
    s.sim = sim.get();
    s.hal = std::move(sim);
#endif
  }
#ifdef QUADPIPS_HAVE_GO2
  if (cfg.hal == "go2") s.hal = hal::make_go2_hal(*cfg.go2);
#endif
#ifdef QUADPIPS_HAVE_CAN
  if (cfg.hal == "can") s.hal = hal::make_can_hal(*cfg.can);
#endif
#ifdef QUADPIPS_HAVE_LOG
  if (cfg.hal == "replay") {
    auto replay = hal::make_replay_hal(cfg.replay_log);
    if (cfg.estimator == "ground_truth" && replay->recorded(hal::log::Stream::kGroundTruth) == 0) {
      throw std::runtime_error("the log " + cfg.replay_log +
                               " has no ground truth (recorded on hardware): replay it with estimator: kalman");
    }
    s.replay = replay.get();
    s.hal = std::move(replay);
  }
#endif
  if (!s.hal) {
    throw std::runtime_error("HAL backend '" + cfg.hal + "' is not built into this binary");
  }
  if (!cfg.faults.empty()) {
    s.faults = std::make_unique<hal::FaultInjectionHal>(*s.hal);
    for (const auto& f : cfg.faults) s.faults->add(f);
  }
  hal::Hal* outer = s.faults ? static_cast<hal::Hal*>(s.faults.get()) : s.hal.get();
  if (!cfg.record_path.empty()) {
#ifdef QUADPIPS_HAVE_LOG
    // Recorded at the outermost boundary: exactly what the control code saw, faults included.
    hal::RecordingOptions ro;
    ro.mode = cfg.mode == "real_time" ? hal::RecordingOptions::Mode::kThreaded : hal::RecordingOptions::Mode::kSynchronous;
    ro.meta.robot = s.robot.name;
    ro.meta.seed = cfg.seed;
    if (!cfg.file.empty()) {
      ro.meta.config_path = std::filesystem::absolute(cfg.file).string();
      std::ifstream f(cfg.file);
      std::stringstream text;
      text << f.rdbuf();
      ro.meta.config_text = text.str();
    }
    s.recorder = std::make_unique<hal::RecordingHal>(*outer, cfg.record_path, ro);
    outer = s.recorder.get();
#else
    throw std::runtime_error("record: the log backend (hal/log) is not built into this binary");
#endif
  }
  hal::Hal& io = *outer;
  s.model = std::make_unique<model::RigidBodyModel>(model::model_spec(s.robot));
  control::EstimatorConfig ec;
  ec.ground_height = 0.0;  // the terrain under the start: the leg odometry gives contact points
  s.hal_read = std::make_unique<HalReadTask>(io, *s.ch);
  s.estimator = std::make_unique<EstimatorTask>(*s.ch, s.robot, *s.model, cfg.estimator == "ground_truth", ec);
  const control::MonitorTunables mt =
      cfg.control_yaml.empty() ? control::MonitorTunables{} : control::load_monitor_tunables(cfg.control_yaml, s.robot.name);
  s.monitor = std::make_unique<MonitorTask>(*s.ch, monitor_config(s.robot, mt));
  s.monitor->stop_requested = &s.stop_requested;
  control::WbcConfig wc;
  for (std::size_t j = 0; j < msg::kJoints; ++j) {
    wc.torque_limit[j] = s.robot.limits[j].tau_max;
    wc.joint_velocity_limit[j] = 0.9 * s.robot.limits[j].dq_max;  // headroom for the tracking's overshoot
  }
  wc.joint_damping = s.robot.joint_damping;  // the drives' losses, fed forward (robot YAML)
  wc.joint_friction = s.robot.joint_friction;
  s.wbc = std::make_unique<WbcTask>(*s.ch, s.robot, *s.model, wc);
  if (cfg.walking) {
    const bool swing_to = cfg.walk_reference == "swing_to";
    // The robot's transition timing and swing height (planning.yaml), the MPC's swings too.
    planning::swing_to::SwingToConfig tc;
    control::mpc::MpcConfig mc;
    if (!cfg.control_yaml.empty()) mc = control::mpc::load_mpc_config(cfg.control_yaml, s.robot.name);
    if (swing_to) {
      tc = planning::swing_to::load_swing_to_config(cfg.planning_yaml, s.robot.name);
      mc.swing.apex_height = tc.apex;
    }
    s.mpc = std::make_unique<MpcTask>(*s.ch, *s.model, s.robot, mc, control::load_gait(cfg.gaits_yaml, cfg.gait),
                                      cfg.walk_speed, cfg.walk_on_regions, swing_to);
    s.mpc->stop_requested = &s.stop_requested;
    s.ex.bind("mpc", s.mpc.get());
    if (cfg.trace) {
      s.trace = std::make_unique<TrackingTrace>(kTraceCapacity);
      s.mpc->trace = s.trace.get();
      s.mpc->model_data = std::make_unique<model::ModelData>();
    }
    if (swing_to) {
      // One feasibility model: the TO keeps the footholds the margin the planner required.
      const double clearance = planning::FootholdSearchParams::load(cfg.planning_yaml, s.robot.name).min_clearance;
      if (clearance > 0.0) tc.region_margin = clearance;
      // Ipopt's CPU-time limit would make references depend on the machine (as the planners'
      // wall-clock budgets): deterministic runs give each transition all the time it needs.
      if (cfg.mode != "real_time") tc.max_wall_time = 1e4;
      s.swing_to = std::make_unique<SwingToTask>(*s.ch, *s.model, s.robot, cfg.swing_to_transitions, tc, cfg.walk_continuous);
      s.ex.bind("swing_to", s.swing_to.get());
    }
  }
  s.hal_write = std::make_unique<HalWriteTask>(io, *s.ch);
  perception::DepthCheckSettings dcs;
  if (!cfg.perception_yaml.empty()) {
    const config::Node perception_root = config::Node::load_file(cfg.perception_yaml);
    if (const auto d = perception_root.find("depth_check")) dcs = perception::depth_check_settings_from_yaml(*d);
  }
  dcs.min_range = s.robot.camera.min_range;  // the camera's own range (robot YAML)
  dcs.max_range = s.robot.camera.max_range;
  s.camera = std::make_unique<CameraReadTask>(io, *s.ch, *s.depth_pool, dcs);
  s.ex.bind("hal_read", s.hal_read.get());
  s.ex.bind("estimator", s.estimator.get());
  s.ex.bind("monitor", s.monitor.get());
  s.ex.bind("wbc", s.wbc.get());
  s.ex.bind("hal_write", s.hal_write.get());
  s.ex.bind("camera_read", s.camera.get());
  s.monitor->control_stats = &s.ex.report("wbc")->stats;

  // Perception and planning, where their settings are given.
  const bool deterministic = cfg.mode != "real_time";
  if (!cfg.perception_yaml.empty()) {
    const Eigen::Isometry3d bc = s.robot.camera.base_T_camera();
    const math::Pose base_T_camera{Eigen::Quaterniond(bc.linear()).normalized(), bc.translation()};
    s.egocan = std::make_unique<EgocanTasks>(*s.ch, perception::load_egocan_settings(cfg.perception_yaml),
                                             base_T_camera, *s.depth_pool);
    s.egocan->propagate.e = s.egocan->insert.e = s.egocan.get();
    s.ex.bind("egocan_propagate", &s.egocan->propagate);
    s.ex.bind("egocan_insert", &s.egocan->insert);
    if (s.mpc) {
      if (const auto st = config::Node::load_file(cfg.perception_yaml).find("swing_terrain")) {
        s.mpc->terrain.settings = perception::floor_profile_settings_from_yaml(*st);
        s.mpc->floor_pool = &s.egocan->floor_pool;
      }
    }
    if (config::Node::load_file(cfg.perception_yaml).has("steppability")) {  // labels from the network
      s.steppability = std::make_unique<SteppabilityTask>(*s.ch, *s.depth_pool,
                                                          perception::load_steppability_settings(cfg.perception_yaml));
      s.egocan->label_pool = &s.steppability->label_pool;
      s.ex.bind("steppability", s.steppability.get());
    }
    if (!cfg.regions_yaml.empty() && cfg.region_source == "perception") {
      s.regions = std::make_unique<RegionsTask>(*s.ch, s.egocan->floor_pool, perception::load_region_settings(cfg.regions_yaml),
                                               s.robot.foot_radius);
      s.ex.bind("regions", s.regions.get());
    }
  }
  if (cfg.region_source == "elevation_map") {  // EM-MPC's perception (the same depth frames)
    s.elevation_map = std::make_unique<ElevationMapTask>(*s.ch, *s.depth_pool, perception::load_elevation_map_settings(cfg.regions_yaml));
    s.ex.bind("regions", s.elevation_map.get());
  }
#ifdef QUADPIPS_HAVE_SIM
  if (cfg.region_source == "world" && s.sim != nullptr) {
    std::vector<msg::PlanarRegion> all;
    sim::terrain_regions(s.sim->simulator().world(), s.sim->simulator().terrain(), sim::TerrainRegionOptions{}, all);
    // As far as the torso search looks, and a little more (its nodes' footholds).
    const double radius = cfg.planning_yaml.empty() ? 2.0 : planning::TorsoSearchParams::load(cfg.planning_yaml, s.robot.name).local_search_radius + 0.5;
    s.world_regions = std::make_unique<WorldRegionsTask>(*s.ch, std::move(all), radius);
    s.ex.bind("regions", s.world_regions.get());
  }
#endif
  if (!cfg.planning_yaml.empty()) {
    auto tp = planning::TorsoSearchParams::load(cfg.planning_yaml, s.robot.name);
    auto fp = planning::FootholdSearchParams::load(cfg.planning_yaml, s.robot.name);
    fp.foot_radius = s.robot.foot_radius;
    if (deterministic) {  // wall-clock budgets would make plans depend on the machine
      tp.max_time_ms = 0;
      fp.max_time_ms = 0;
    }
    s.torso = std::make_unique<TorsoSearchTask>(*s.ch, tp);
    s.footholds = std::make_unique<FootholdSearchTask>(*s.ch, fp);
    s.ex.bind("torso_search", s.torso.get());
    s.ex.bind("foothold_search", s.footholds.get());
    s.footholds->on_request = s.swing_to != nullptr;
    // One feasibility model: the planner proposes only stances the swing TO's kinematics reach.
    if (s.swing_to) s.footholds->search.set_feasibility(&s.swing_to->to.kinematics());
    if (cfg.trace) {
      s.plan_trace = std::make_unique<PlanTrace>(kPlanTraceCapacity);
      s.footholds->trace = s.plan_trace.get();
    }
  }
#ifdef QUADPIPS_HAVE_SIM
  // The mission: the world's goal (a replay of a simulated run reads it from the same world).
  if (s.sim != nullptr || (cfg.hal == "replay" && !cfg.world_yaml.empty())) {
    const auto g = s.sim != nullptr ? s.sim->simulator().world().goal : sim::load_world(cfg.world_yaml).goal;
    msg::GoalCommand goal;
    goal.x = g.x;
    goal.y = g.y;
    goal.radius = g.radius;
    goal.active = true;
    s.ch->goal.write(goal, 0);
  }
#endif
  hal::Hal* h = &io;
  s.ex.set_tick_hook([this, h](Label, TimeNs t) {
    h->sync(t);
    Impl& st = *impl_;
    if (st.monitor->monitor.stopped(t)) st.ex.stop();
    st.status_t.store(t, std::memory_order_relaxed);
    st.status_action.store(static_cast<std::uint8_t>(st.monitor->monitor.action()), std::memory_order_relaxed);
#ifdef QUADPIPS_HAVE_SIM
    if (st.sim != nullptr) {
      st.status_progress.store(st.sim->judge().progress(), std::memory_order_relaxed);
      if (st.sim->judge().done()) st.ex.stop();
    }
#endif
  });
}

Stack::~Stack() = default;
void Stack::request_stop() noexcept { impl_->stop_requested.store(true, std::memory_order_relaxed); }
void Stack::stop_now() noexcept { impl_->ex.stop(); }
StackStatus Stack::status() const {
  const Impl& s = *impl_;
  StackStatus r;
  r.t = to_seconds(s.status_t.load(std::memory_order_relaxed));
  r.progress = s.status_progress.load(std::memory_order_relaxed);
  r.monitor_action = control::action_name(static_cast<msg::SafetyAction>(s.status_action.load(std::memory_order_relaxed)));
  r.stopping = s.stop_requested.load(std::memory_order_relaxed);
  return r;
}
exec::Executive& Stack::executive() { return impl_->ex; }
hal::Hal& Stack::hal() { return *impl_->hal; }
perception::LeggedEgocan* Stack::egocan() { return impl_->egocan ? &impl_->egocan->pipeline.egocan() : nullptr; }

void Stack::run() {
  Impl& s = *impl_;
  double duration = s.cfg.duration_s;
#ifdef QUADPIPS_HAVE_SIM
  if (duration <= 0.0 && s.sim != nullptr) duration = s.sim->simulator().world().time_limit + 0.01;
#endif
  const auto ticks = static_cast<std::int64_t>(duration * 1000.0 + 0.5);
  s.ex.run(s.cfg.mode == "real_time" ? exec::Mode::kRealTime : exec::Mode::kDeterministic, ticks);
  s.ran = true;
#ifdef QUADPIPS_HAVE_LOG
  if (s.recorder) s.recorded = s.recorder->stop();
#endif
}

StackReport Stack::report() const {
  const Impl& s = *impl_;
  StackReport r;
#ifdef QUADPIPS_HAVE_SIM
  if (s.sim != nullptr) {
    r.outcome = sim::outcome_name(s.sim->judge().verdict().outcome);
    r.trial_json = s.sim->trial_json();
  }
#endif
  r.monitor_triggers = s.monitor->monitor.triggers();
  r.monitor_resumes = s.monitor->monitor.resumes();
  r.monitor_action = control::action_name(s.monitor->monitor.action());
  r.operator_stop = s.monitor->monitor.stopping();
  if (r.operator_stop) {
    const auto a = s.monitor->monitor.action();
    r.operator_stop_how = a == msg::SafetyAction::kDamp         ? "held the stance, then damped"
                          : a == msg::SafetyAction::kHoldStance ? "held the stance; the run ended before it damped"
                                                                : "the run ended before the feet were down";
  }
  r.commands_overridden = s.hal_write->overridden;
  for (const auto& t : s.ex.reports()) r.slips += t.stats.slips();
  r.timing_json = s.ex.to_json();
  r.timing_table = s.ex.format_table();
  std::ostringstream o;
  // The counters of the HAL the tasks talk to (with `faults:`, the injection's: a withheld
  // snapshot is a stale read there).
  const hal::HalCounters hc = s.faults ? s.faults->counters() : s.hal->counters();
  o << "backend " << s.hal->backend() << ", robot " << s.robot.name << ", seed " << s.cfg.seed << "\n";
  o << "hal: snapshots " << hc.snapshots << ", stale reads " << hc.stale_reads << ", depth frames "
    << hc.depth_frames << ", dropped frames " << hc.dropped_frames << ", bad messages " << hc.bad_messages
    << ", commands " << hc.commands << ", rejected commands " << hc.rejected_commands << "\n";
  o << "camera task: frames published " << s.camera->seq << ", pool exhausted " << s.camera->dropped << ", bad frames dropped "
    << s.camera->health.bad_frames;
  for (std::size_t v = 1; v < perception::kDepthVerdicts; ++v) {
    const auto verdict = static_cast<perception::DepthVerdict>(v);
    if (s.camera->check.count(verdict) > 0) o << ", " << perception::verdict_name(verdict) << " " << s.camera->check.count(verdict);
  }
  o << "\n";
  const auto& mon = s.monitor->monitor;
  if (s.faults) o << "fault injection: " << s.faults->injected() << " corrupted or withheld readings\n";
  o << "wbc: failed solves " << s.wbc->failures() << (s.wbc->balancing() ? "" : " (still standing up)") << ", ticks on the MPC's reference "
    << s.wbc->tracked << "\n";
  if (s.mpc) {
    r.mpc_updates = s.mpc->updates;
    o << "mpc: updates " << s.mpc->updates << ", last cost " << s.mpc->cost << ", last violation " << s.mpc->violation
      << ", last command vx " << s.mpc->twist.vx << " m/s\n";
  }
  o << "monitor: triggers " << mon.triggers() << ", resumes " << mon.resumes() << ", commands overridden " << s.hal_write->overridden
    << (mon.stopping() ? ", stopped by the operator (" + r.operator_stop_how + ")" : "") << "\n";
  std::array<control::MonitorEvent, control::SafetyMonitor::kLogCapacity> ev{};
  const std::size_t n = mon.events(ev);
  for (std::size_t i = 0; i < n; ++i) {
    r.monitor_events.push_back({to_seconds(ev[i].t), control::cause_name(ev[i].cause), control::action_name(ev[i].action),
                                ev[i].value, ev[i].joint});
    o << "  t=" << to_seconds(ev[i].t) << " s " << control::cause_name(ev[i].cause) << " -> ";
    if (ev[i].action == msg::SafetyAction::kNone) {  // a hold that resumed; the value: its length
      o << "resumed (held " << ev[i].value << " s)\n";
      continue;
    }
    o << control::action_name(ev[i].action) << " (value " << ev[i].value;
    if (ev[i].joint >= 0) o << ", joint " << ev[i].joint;
    o << ")\n";
  }
  if (s.egocan) o << "egocan: frames inserted " << s.egocan->inserted << ", recycled before use " << s.egocan->stale << "\n";
  if (s.steppability) {
    const auto& st = s.steppability->labeller.stats();
    r.labelled_frames = st.labelled;
    o << "steppability: frames labelled " << st.labelled << ", too old " << st.too_old << ", failed " << st.failed
      << ", recycled before use " << s.steppability->stale << "; egocan: labels applied " << s.egocan->labels_applied
      << ", too old " << s.egocan->labels_too_old << "\n";
    if (!s.steppability->labeller.last_error().empty()) o << "  last error: " << s.steppability->labeller.last_error() << "\n";
  }
  if (s.regions) {
    r.regions = s.regions->regions.count;
    o << "regions: " << s.regions->regions.count << " planar regions in the last update\n";
  }
#ifdef QUADPIPS_HAVE_SIM
  if (s.world_regions) {
    o << "regions: " << s.world_regions->regions->count << " of the world's " << s.world_regions->local.size()
      << " near the robot in the last update (" << s.world_regions->left_out << " more beyond the message)\n";
  }
#endif
  if (s.elevation_map) {
    const auto& em = s.elevation_map->stats();
    r.regions = em.regions;
    o << "regions: " << em.regions << " from the elevation map in the last update (" << em.fused << " frames fused, "
      << em.stale << " recycled before use)\n";
  }
  if (s.swing_to) {
    const SwingToTask& w = *s.swing_to;
    r.references = w.references;
    r.receding_plans = w.receded;
    r.swing_to_failures = w.failed;
    r.swing_to_repeats = w.to.repeated_failures();
    const std::uint64_t solved = std::max<std::uint64_t>(1, w.solved_transitions);
    o << "swing_to: " << w.references << " references (" << w.continuations << " continuations, " << w.receded << " onto a receding plan) from " << w.solves << " plans, " << w.solved_transitions
      << " transitions converged, " << w.failed << " failed (" << r.swing_to_repeats << " as repeats, not solved again), " << w.tipping
      << " dropped for tipping, " << w.aborted << " for a monitor stand or hold; Ipopt "
      << static_cast<double>(w.iterations) / static_cast<double>(solved) << " iterations and "
      << w.solve_ms_total / static_cast<double>(solved) << " ms per transition (max " << w.solve_ms_max << " ms)\n";
    if (!w.last_failure.empty()) o << "  last failure: " << w.last_failure << "\n";
  }
  if (s.mpc && s.mpc->follow_reference) {
    o << "mpc: references taken " << s.mpc->references << ", " << s.mpc->late_references << " of them late (at most "
      << to_seconds(s.mpc->max_lateness) << " s, started on arrival)\n";
  }
  if (s.footholds) {
    r.foothold_plans = s.footholds->plans;
    r.last_plan_stances = s.footholds->last_count;
    o << "footholds: " << s.footholds->plans << " plans (" << s.footholds->skipped << " releases without a request), the last with "
      << s.footholds->last_count
      << " stances (status " << static_cast<int>(s.footholds->last_status) << "); " << s.footholds->acyclic_retries
      << " planned again acyclically, the gait's swing set stuck\n";
    const planning::FootholdSearchStats& fs = s.footholds->search.stats();
    o << "  last plan: " << planning::describe(fs.outcome) << "; " << fs.expansions << " expansions, " << fs.candidates
      << " candidate stances; rejected: swing distance " << fs.rejected_swing_distance << ", reach " << fs.rejected_reach
      << ", degenerate " << fs.rejected_degenerate << ", stability " << fs.rejected_stability << ", heading " << fs.rejected_heading << ", support " << fs.rejected_support << ", clearance " << fs.rejected_clearance << ", kinematics "
      << fs.rejected_kinematics << "; start feet on regions " << fs.start_on_regions << " of 4\n";
  }
  if (s.trace) o << "trace: " << s.trace->size() << " tracking samples, " << s.trace->dropped() << " dropped (buffer full)\n";
  if (s.plan_trace) {
    o << "plan trace: " << s.plan_trace->size() << " plans, " << s.plan_trace->dropped() << " dropped (buffer full), "
      << s.plan_trace->regions_dropped() << " regions left out (over " << PlanTrace::kRegionsPerPlan << " in a plan)\n";
  }
#ifdef QUADPIPS_HAVE_LOG
  if (s.recorder) {
    r.recorded_drops = s.recorded.total_dropped();
    o << "recording: " << s.recorder->path() << ", " << s.recorded.bytes << " bytes, dropped " << r.recorded_drops
      << ", write errors " << s.recorded.write_errors << "\n";
  }
  if (s.replay != nullptr) {
    const hal::ReplayReport rr = s.replay->report();
    r.replay_identical = rr.identical();
    r.replay_summary = rr.summary();
    o << "replay: ";
    if (rr.identical()) {
      o << "identical (" << rr.commands_written << " commands)\n";
    } else if (rr.have_first) {
      o << "diverged at t=" << to_seconds(rr.first.time) << " s, " << rr.first.field << " joint " << rr.first.joint
        << " (recorded " << rr.first.recorded << ", replayed " << rr.first.replayed << "), " << rr.mismatches
        << " mismatches\n";
    } else {
      o << "no commands compared\n";
    }
  }
#endif
  if (!r.outcome.empty()) o << "trial: " << r.outcome << "\n";
  r.summary = o.str();
  r.method = cli::method_name(s.cfg.method);
  nlohmann::ordered_json j;
  j["robot"] = s.robot.name;
  j["method"] = r.method;
  j["seed"] = s.cfg.seed;
  j["config_hash"] = cli::config_hash(s.cfg);
  j["outcome"] = r.outcome;
  j["monitor"] = {{"triggers", r.monitor_triggers}, {"resumes", r.monitor_resumes}, {"action", r.monitor_action},
                  {"commands_overridden", r.commands_overridden},
                  {"operator_stop", r.operator_stop}};
  nlohmann::ordered_json events = nlohmann::ordered_json::array();
  for (const auto& e : r.monitor_events) {
    events.push_back({{"t", e.t}, {"cause", e.cause}, {"action", e.action}, {"value", e.value}, {"joint", e.joint}});
  }
  j["monitor"]["events"] = events;
  j["slips"] = r.slips;
  j["regions"] = r.regions;
  j["foothold_plans"] = r.foothold_plans;
  j["last_plan_stances"] = r.last_plan_stances;
  j["mpc_updates"] = r.mpc_updates;
  j["labelled_frames"] = r.labelled_frames;
  j["references"] = r.references;
  j["receding_plans"] = r.receding_plans;
  j["swing_to_failures"] = r.swing_to_failures;
  j["swing_to_repeats"] = r.swing_to_repeats;
  r.report_json = j.dump(2);
  return r;
}

void Stack::write_report(const std::string& dir) const {
  std::filesystem::create_directories(dir);
  const StackReport r = report();
  if (!r.trial_json.empty()) std::ofstream(std::filesystem::path(dir) / "trial.json") << r.trial_json << "\n";
  std::ofstream(std::filesystem::path(dir) / "timing.json") << r.timing_json << "\n";
  std::ofstream(std::filesystem::path(dir) / "report.json") << r.report_json << "\n";
  std::ofstream(std::filesystem::path(dir) / "summary.txt") << r.summary << "\n" << r.timing_table;
  if (impl_->trace) impl_->trace->write_csv((std::filesystem::path(dir) / "trace.csv").string());
  if (impl_->plan_trace) {
    impl_->plan_trace->write_csv((std::filesystem::path(dir) / "plans.csv").string(),
                                 (std::filesystem::path(dir) / "torso_paths.csv").string(),
                                 (std::filesystem::path(dir) / "regions.csv").string());
    impl_->plan_trace->write_last_regions_csv((std::filesystem::path(dir) / "last_plan_regions.csv").string());
  }
}

}  // namespace quadpips::app
