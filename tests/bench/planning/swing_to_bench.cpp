// Swing trajectory optimisation (Go2, static walk over stepping stones, 0.5 s / 50 knots per
// transition, Ipopt + MUMPS, exact Hessians): one transition and a four-transition plan, set-up
// (IK, splines) included. Goal: four transitions in < 140 ms on one core (the planner's 7 Hz).
// Needs config/robots: run from the source tree or set QUADPIPS_SOURCE_DIR.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

#include "planning/swing_to/swing_to.hpp"
#include "tests/control/mpc/mpc_fixture.hpp"
#include "tests/planning/swing_to/plans.hpp"

namespace quadpips::planning::swing_to {
namespace {

void run(benchmark::State& state, std::size_t transitions) {
  const std::string robot_file = control::mpc::testing::source_path("config/robots/go2.yaml");
  if (!std::filesystem::exists(robot_file)) {
    state.SkipWithError("config/robots/go2.yaml not found (run from the source tree or set QUADPIPS_SOURCE_DIR)");
    return;
  }
  control::mpc::testing::RobotSetup setup("go2");
  const control::mpc::SrbdModel srbd = control::mpc::SrbdModel::build(*setup.model, setup.robot);
  SwingTrajectoryOptimizer to(srbd, SwingToConfig{});
  const testing::PlanScene sc = testing::static_walk(srbd, true, 0.08, 5);
  auto r = std::make_unique<TransitionResult>();
  double iterations = 0, solves = 0, failures = 0;
  for (auto _ : state) {
    for (std::size_t i = 0; i < transitions; ++i) {
      const std::size_t t = transitions == 1 ? 1 : i;
      if (!to.solve(sc.plan, t, *sc.regions, *r)) failures += 1;
      iterations += r->iterations;
      solves += 1;
    }
    benchmark::DoNotOptimize(r->cost);
  }
  state.counters["ipopt_iterations"] = benchmark::Counter(iterations / std::max(1.0, solves) * static_cast<double>(transitions));
  state.counters["ipopt_iterations_per_transition"] = iterations / std::max(1.0, solves);
  state.counters["failures"] = failures;
  state.counters["transitions"] = static_cast<double>(transitions);
}

void BM_SwingTO_OneTransition(benchmark::State& state) { run(state, 1); }
void BM_SwingTO_FourTransitions(benchmark::State& state) { run(state, 4); }
BENCHMARK(BM_SwingTO_OneTransition)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SwingTO_FourTransitions)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace quadpips::planning::swing_to
