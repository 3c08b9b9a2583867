#pragma once
// Shared set-up of the MPC tests and benchmarks: a robot (description + rigid-body model), the
// nominal standing state, and a trot instance of the OCP.
#include <cstdlib>
#include <memory>
#include <string>

#include "common/robot/robot_description.hpp"
#include "control/gait/gait.hpp"
#include "control/model/model.hpp"
#include "control/model/robot_model.hpp"
#include "control/mpc/mpc.hpp"
#include "common/testing/source_tree.hpp"

namespace quadpips::control::mpc::testing {

inline std::string source_path(const std::string& rel) { return ::quadpips::testing::source_path(rel); }

struct RobotSetup {
  robot::RobotDescription robot;
  std::unique_ptr<model::RigidBodyModel> model;

  explicit RobotSetup(const std::string& name) {
    robot = robot::load_robot(source_path("config/robots/" + name + ".yaml"));
    model = std::make_unique<model::RigidBodyModel>(model::model_spec(robot));
  }

  // Standing at the nominal posture and height, at rest, at time t.
  msg::BaseState standing(double t = 0.0) const {
    msg::BaseState s;
    s.t_sample = from_seconds(t);
    s.world_T_base.translation = {0.0, 0.0, robot.nominal_base_height};
    s.q = robot.nominal_joints;
    s.valid = true;
    return s;
  }
};

// A hand-made reference knot at time t: the base at `pos` moving at `vcom` (world), the nominal
// joints, the weight shared by the feet in `contact` (the reference tests' shape of a knot).
inline msg::ReferenceKnot nominal_knot(const RobotSetup& rs, double t, const Eigen::Vector3d& pos,
                                       const Eigen::Vector3d& vcom, const ContactFlags& contact) {
  msg::ReferenceKnot k;
  k.t = t;
  for (int i = 0; i < 3; ++i) {
    k.x[static_cast<std::size_t>(kIdxVcom + i)] = vcom(i);
    k.x[static_cast<std::size_t>(kIdxPos + i)] = pos(i);
  }
  for (std::size_t j = 0; j < msg::kJoints; ++j) k.x[static_cast<std::size_t>(kIdxJoints) + j] = rs.robot.nominal_joints[j];
  k.contact = contact;
  int stance = 0;
  for (bool c : contact) stance += c ? 1 : 0;
  for (std::size_t i = 0; i < msg::kLegs; ++i) {
    if (contact[i]) k.u[3 * i + 2] = rs.model->total_mass() * 9.81 / stance;
  }
  return k;
}

inline Gait trot_gait() { return load_gait(source_path("config/gaits.yaml"), "trot"); }

// The trot instance of the oracle check and the benchmarks: standing, commanded forward at
// `vx`, trotting from t = 0 (the horizon holds lift-offs, swings and touchdowns of every leg).
struct TrotInstance {
  RobotSetup setup;
  GaitSchedule gait;
  std::unique_ptr<CentroidalMpc> mpc;
  msg::BaseState state;

  TrotInstance(const std::string& name, double vx, const MpcConfig& cfg = MpcConfig{})
      : setup(name), gait(trot_gait(), 0.0) {
    mpc = std::make_unique<CentroidalMpc>(*setup.model, setup.robot, cfg);
    msg::TwistCommand cmd;
    cmd.vx = vx;
    mpc->set_command(cmd);
    state = setup.standing(0.0);
    mpc->prepare(state, gait);
  }
};

}  // namespace quadpips::control::mpc::testing
