#pragma once
// A closed loop on the MuJoCo simulation for the Control I tests (stand-up, push recovery, the
// estimator in the sim): per 1 ms tick the sensors and the ground truth are read, the leg
// odometry and the Kalman estimator step, and the controller runs on the ground truth or on the
// estimate:
//   - the stand-up (joint space, then the hierarchical WBC holding the stance), or
//   - from `trot_at` on, the centroidal MPC (100 Hz) trotting in place, the WBC tracking it.
// The WBC compensates the drives' damping and friction (the robot YAML's sim values).
#include <cmath>
#include <cstdlib>
#include <memory>
#include <string>

#include "common/math/se3.hpp"
#include "common/robot/robot_description.hpp"
#include "control/estimator/estimator.hpp"
#include "control/gait/gait.hpp"
#include "control/model/model.hpp"
#include "control/model/robot_model.hpp"
#include "control/mpc/mpc.hpp"
#include "control/standup/standup.hpp"
#include "control/wbc/wbc.hpp"
#include "sim_stub/simulator.hpp"
#include "common/testing/source_tree.hpp"

namespace quadpips::control::testing {

inline std::string source_path(const std::string& rel) { return ::quadpips::testing::source_path(rel); }

inline Eigen::Vector3d vec3(const msg::Vec3f& v) { return Eigen::Vector3d(v[0], v[1], v[2]); }

struct SimRigOptions {
  std::string robot = "go2";
  std::string world = "flat";
  std::uint64_t seed = 1;
  bool noise = true;                 // sensor noise (the estimator's inputs)
  bool lying = false;                // start lying, legs folded (the stand-up from lying)
  bool control_on_estimator = false; // the controller sees the estimate instead of the truth
  double trot_at = -1.0;             // s after the hand-over to start trotting in place; < 0: stand
  // The stiffer friction of the sim's contacts: at MuJoCo's default 1 an ANYmal C foot creeps
  // 2.7 cm under a 0.3 m/s lateral push while standing; at 5 under 1 cm (SimOptions::impratio).
  double impratio = 5.0;
};

class SimRig {
 public:
  explicit SimRig(const SimRigOptions& o) : opt(o) {
    robot = robot::load_robot(source_path("config/robots/" + o.robot + ".yaml"));
    model = std::make_unique<model::RigidBodyModel>(model::model_spec(robot));
    sim::SimOptions so;
    so.noise = o.noise;
    so.seed = o.seed;
    so.impratio = o.impratio;
    sim = std::make_unique<sim::Simulator>(robot, sim::load_world(source_path("config/worlds/" + o.robot + "/" + o.world + ".yaml")),
                                           so);
    if (o.lying) sim->reset_to_joints(o.seed, folded_posture(robot));
    WbcConfig wc;
    for (std::size_t j = 0; j < msg::kJoints; ++j) wc.torque_limit[j] = robot.limits[j].tau_max;
    wc.joint_damping = robot.joint_damping;
    wc.joint_friction = robot.joint_friction;
    wbc = std::make_unique<WholeBodyController>(*model, wc);
    standup = std::make_unique<StandUp>(*model, robot, StandUpConfig{}, *wbc);
    EstimatorConfig ec;
    ec.ground_height = sim->world().ground.z;  // the odometry's points are contact points
    estimator = std::make_unique<StateEstimator>(ec);
    odometry = std::make_unique<LegOdometry>(*model, robot.foot_radius);
    contact.fill(true);
  }

  double t() const { return to_seconds(sim->time()); }
  double nominal_height() const { return sim->world().ground.z + robot.nominal_base_height; }
  bool trotting() const { return gait != nullptr; }
  const msg::BaseState& control_state() const { return opt.control_on_estimator ? estimate : truth; }
  double estimator_height_error() const {
    return estimate.world_T_base.translation[2] - gt.world_T_base.translation[2];
  }

  // One control period: sense, estimate, control, physics.
  void tick() {
    sim->read_sensors(snap);
    sim->ground_truth(gt);
    in.t_sample = snap.t_sample;
    in.dt = 1e-3;
    in.imu = snap.imu;
    in.q = snap.q;
    in.dq = snap.dq;
    in.contact = contact;
    odometry->compute(in);
    StateEstimator::from_ground_truth(gt, in, truth);
    if (ticks == 0) estimator->reset(vec3(gt.world_T_base.translation), in);
    estimator->step(in, estimate);
    const msg::BaseState& s = control_state();
    if (!standup->balancing()) {
      standup->step(s, cmd);
      if (standup->balancing()) {
        handover = t();
        sim->arm_judge();
      }
    } else if (opt.trot_at >= 0.0 && t() >= handover + opt.trot_at) {
      if (!gait) {
        gait = std::make_unique<GaitSchedule>(load_gait(source_path("config/gaits.yaml"), "trot"), t());
        mpc = std::make_unique<mpc::CentroidalMpc>(*model, robot, mpc::MpcConfig{});
      }
      if (mpc_ticks++ % 10 == 0) mpc->step(s, *gait);
      mpc->wbc_reference(t(), ref);
      state_to_model(s, q, v);
      if (wbc->step(q, v, ref).status == WbcStatus::kFailed) ++wbc_failures;
      wbc->command(ref, cmd);
      contact = ref.contact;  // the plan's contacts for the next estimator step
    } else {
      standup->step(s, cmd);
    }
    sim->set_command(cmd);
    sim->step();
    ++ticks;
  }

  std::uint64_t failures() const { return wbc_failures + standup->wbc_failures(); }

  SimRigOptions opt;
  robot::RobotDescription robot;
  std::unique_ptr<model::RigidBodyModel> model;
  std::unique_ptr<sim::Simulator> sim;
  std::unique_ptr<WholeBodyController> wbc;
  std::unique_ptr<StandUp> standup;
  std::unique_ptr<StateEstimator> estimator;
  std::unique_ptr<LegOdometry> odometry;
  std::unique_ptr<GaitSchedule> gait;
  std::unique_ptr<mpc::CentroidalMpc> mpc;
  msg::SensorSnapshot snap{};
  msg::GroundTruth gt{};
  msg::BaseState truth{}, estimate{};
  EstimatorInput in{};
  msg::JointCommand cmd{};
  WbcReference ref{};
  model::ConfigVector q = model::ConfigVector::Zero();
  model::VelocityVector v = model::VelocityVector::Zero();
  std::array<bool, msg::kLegs> contact{};
  double handover = -1.0;  // s, when the WBC took over
  long ticks = 0, mpc_ticks = 0;
  std::uint64_t wbc_failures = 0;
};

}  // namespace quadpips::control::testing
