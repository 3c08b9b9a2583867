// Rigid-body model of the Go2 (config/robots/go2.urdf, found through QUADPIPS_SOURCE_DIR or
// from the repository root). CRBA and RNEA include the kinematics pass they need.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <random>
#include <string>

#include "control/model/model.hpp"
#include "common/testing/source_tree.hpp"

namespace quadpips::control::model {
namespace {

std::optional<RigidBodyModel> go2(benchmark::State& state) {
  const std::string path = ::quadpips::testing::source_path("config/robots/go2.urdf");
  if (!std::filesystem::exists(path)) {
    state.SkipWithError("config/robots/go2.urdf not found: set QUADPIPS_SOURCE_DIR or run from the repository root");
    return std::nullopt;
  }
  ModelSpec spec;
  spec.urdf = path;
  spec.joints = {"LF_HAA", "LF_HFE", "LF_KFE", "RF_HAA", "RF_HFE", "RF_KFE",
                 "LH_HAA", "LH_HFE", "LH_KFE", "RH_HAA", "RH_HFE", "RH_KFE"};
  spec.feet = {"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"};
  spec.camera_link = "base";
  return RigidBodyModel(spec);
}

struct State {
  ConfigVector q;
  VelocityVector v, vdot;
  std::unique_ptr<ModelData> d = std::make_unique<ModelData>();
  State() {
    std::mt19937 rng(1);
    std::normal_distribution<double> n(0.0, 1.0);
    for (int i = 0; i < kNq; ++i) q(i) = n(rng);
    q.segment<4>(3).normalize();
    for (int i = 0; i < kNv; ++i) {
      v(i) = n(rng);
      vdot(i) = n(rng);
    }
  }
};

void BM_Model_Kinematics(benchmark::State& state) {
  const std::optional<RigidBodyModel> model = go2(state);
  if (!model) return;
  State s;
  for (auto _ : state) {
    model->update_kinematics(s.q, s.v, *s.d);
    benchmark::DoNotOptimize(s.d->com);
  }
}
BENCHMARK(BM_Model_Kinematics);

void BM_Model_CRBA(benchmark::State& state) {
  const std::optional<RigidBodyModel> model = go2(state);
  if (!model) return;
  State s;
  for (auto _ : state) {
    model->update_kinematics(s.q, s.v, *s.d);
    model->compute_mass_matrix(*s.d);
    benchmark::DoNotOptimize(s.d->mass_matrix);
  }
}
BENCHMARK(BM_Model_CRBA);

void BM_Model_RNEA(benchmark::State& state) {
  const std::optional<RigidBodyModel> model = go2(state);
  if (!model) return;
  State s;
  VelocityVector tau;
  for (auto _ : state) {
    model->update_kinematics(s.q, s.v, *s.d);
    model->inverse_dynamics(s.vdot, *s.d, tau);
    benchmark::DoNotOptimize(tau);
  }
}
BENCHMARK(BM_Model_RNEA);

// Everything the WBC needs per tick: kinematics, M, A, h, A-dot v, foot J and J-dot v.
void BM_Model_ComputeAll(benchmark::State& state) {
  const std::optional<RigidBodyModel> model = go2(state);
  if (!model) return;
  State s;
  for (auto _ : state) {
    model->compute_all(s.q, s.v, *s.d);
    benchmark::DoNotOptimize(s.d->foot_jacobian);
  }
}
BENCHMARK(BM_Model_ComputeAll);

}  // namespace
}  // namespace quadpips::control::model
