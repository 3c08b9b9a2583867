// Whole-body controller and state estimator of the Go2 at its nominal stance (robot files found
// through QUADPIPS_SOURCE_DIR or from the repository root). Goal: hierarchical WBC < 0.3 ms.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include "common/robot/robot_description.hpp"
#include "control/estimator/estimator.hpp"
#include "control/model/robot_model.hpp"
#include "control/wbc/wbc.hpp"
#include "common/testing/source_tree.hpp"

namespace quadpips::control {
namespace {

std::string robot_yaml() { return ::quadpips::testing::source_path("config/robots/go2.yaml"); }

struct Standing {
  robot::RobotDescription robot;
  std::unique_ptr<model::RigidBodyModel> model;
  model::ConfigVector q = model::ConfigVector::Zero();
  model::VelocityVector v = model::VelocityVector::Zero();
  WbcReference ref;
  explicit Standing(const std::string& yaml) : robot(robot::load_robot(yaml)) {
    model = std::make_unique<model::RigidBodyModel>(model::model_spec(robot));
    q(2) = robot.nominal_base_height;
    q(3) = 1.0;
    for (int j = 0; j < 12; ++j) q(7 + j) = robot.nominal_joints[static_cast<std::size_t>(j)];
    v(1) = 0.05;  // a little motion, so the tasks are not trivially satisfied
    v(5) = 0.1;
    ref.base_position = Eigen::Vector3d(0.01, 0, robot.nominal_base_height);
    for (auto& f : ref.contact_force) f = Eigen::Vector3d(0, 0, model->total_mass() * 9.81 / 4);
  }
};

void run_wbc(benchmark::State& state, bool hierarchical, bool trot) {
  if (!std::filesystem::exists(robot_yaml())) {
    state.SkipWithError("config/robots/go2.yaml not found: set QUADPIPS_SOURCE_DIR or run from the repository root");
    return;
  }
  Standing s(robot_yaml());
  WbcConfig cfg;
  for (std::size_t j = 0; j < msg::kJoints; ++j) cfg.torque_limit[j] = s.robot.limits[j].tau_max;
  cfg.hierarchical = hierarchical;
  WholeBodyController wbc(*s.model, cfg);
  if (trot) {  // two feet swinging: the swing-foot tasks are in
    s.ref.contact = {false, true, true, false};
    model::ModelData d;
    s.model->compute_all(s.q, s.v, d);
    s.ref.foot_position[0] = d.foot_position[0] + Eigen::Vector3d(0.02, 0, 0.05);
    s.ref.foot_position[3] = d.foot_position[3] + Eigen::Vector3d(0.02, 0, 0.05);
  }
  int iterations = 0;
  for (auto _ : state) {
    const WbcOutput& out = wbc.step(s.q, s.v, s.ref);
    benchmark::DoNotOptimize(out.tau);
    iterations = out.qp_iterations;
  }
  state.counters["qp_iterations"] = iterations;
}

void BM_WBC_Hierarchical(benchmark::State& state) { run_wbc(state, true, false); }
void BM_WBC_Hierarchical_Trot(benchmark::State& state) { run_wbc(state, true, true); }
void BM_WBC_Weighted(benchmark::State& state) { run_wbc(state, false, false); }
BENCHMARK(BM_WBC_Hierarchical)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_WBC_Hierarchical_Trot)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_WBC_Weighted)->Unit(benchmark::kMicrosecond);

void BM_Estimator_Step(benchmark::State& state) {
  StateEstimator est{EstimatorConfig{}};
  EstimatorInput in;
  in.imu.accel = {0, 0, 9.81};
  in.contact = {true, false, false, true};
  const double sx[4] = {0.19, 0.19, -0.19, -0.19}, sy[4] = {0.14, -0.14, 0.14, -0.14};
  for (std::size_t i = 0; i < 4; ++i) in.foot_in_base[i] = Eigen::Vector3d(sx[i], sy[i], -0.27);
  est.reset(Eigen::Vector3d(0, 0, 0.29), in);
  msg::BaseState out;
  for (auto _ : state) {
    est.step(in, out);
    benchmark::DoNotOptimize(out.world_T_base);
  }
}
BENCHMARK(BM_Estimator_Step)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace quadpips::control
