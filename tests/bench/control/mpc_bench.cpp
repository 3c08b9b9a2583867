// Centroidal NMPC on the trot instance of the oracle check (tests/control/mpc): one SQP iteration
// (linearisation, projection, Riccati recursion, line search), the SQP to convergence, one full
// MPC update (footholds, references, warm start, one iteration), and Ipopt solving the same
// discretised problem to convergence (BM_Ipopt_SameOCP / BM_MPC_SQPIteration is the figure). Robot: 0 = Go2, 1 = ANYmal C. Config files are found through QUADPIPS_SOURCE_DIR
// or from the repository root.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <memory>
#include <string>

#include "tests/control/mpc/mpc_fixture.hpp"
#include "tests/control/mpc/mpc_ipopt.hpp"

namespace quadpips::control::mpc {
namespace {

const char* robot_name(std::int64_t i) { return i == 0 ? "go2" : "anymal_c"; }

std::unique_ptr<testing::TrotInstance> instance(benchmark::State& state) {
  if (!std::filesystem::exists(testing::source_path("config/gaits.yaml"))) {
    state.SkipWithError("config/gaits.yaml not found: set QUADPIPS_SOURCE_DIR or run from the repository root");
    return nullptr;
  }
  const std::string name = robot_name(state.range(0));
  state.SetLabel(name);
  return std::make_unique<testing::TrotInstance>(name, name == "go2" ? 0.5 : 0.6);
}

void BM_MPC_SQPIteration(benchmark::State& state) {
  auto inst = instance(state);
  if (!inst) return;
  const CentroidalOcp& ocp = inst->mpc->ocp();
  SqpSolver sqp(ocp, SqpSettings{});
  std::vector<StateVector> x0(static_cast<std::size_t>(ocp.knots() + 1));
  std::vector<InputVector> u0(static_cast<std::size_t>(ocp.knots()));
  for (int k = 0; k <= ocp.knots(); ++k) x0[static_cast<std::size_t>(k)] = ocp.data()[static_cast<std::size_t>(k)].x_ref;
  for (int k = 0; k < ocp.knots(); ++k) u0[static_cast<std::size_t>(k)] = ocp.data()[static_cast<std::size_t>(k)].u_ref;
  // Warm start: two iterations in, as in steady operation.
  x0[0] = inst->mpc->measured_state();
  sqp.x() = x0;
  sqp.u() = u0;
  sqp.solve(inst->mpc->measured_state(), 2);
  x0 = sqp.x();
  u0 = sqp.u();
  for (auto _ : state) {
    state.PauseTiming();
    sqp.x() = x0;
    sqp.u() = u0;
    state.ResumeTiming();
    benchmark::DoNotOptimize(sqp.solve(inst->mpc->measured_state(), 1).cost);
  }
  state.counters["knots"] = ocp.knots();
}
BENCHMARK(BM_MPC_SQPIteration)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// The same instance solved to convergence from the reference (for the ratio to Ipopt's solve).
void BM_MPC_SQPConverged(benchmark::State& state) {
  auto inst = instance(state);
  if (!inst) return;
  const CentroidalOcp& ocp = inst->mpc->ocp();
  SqpSolver sqp(ocp, SqpSettings{});
  int iterations = 0;
  for (auto _ : state) {
    state.PauseTiming();
    for (int k = 0; k <= ocp.knots(); ++k) sqp.x()[static_cast<std::size_t>(k)] = ocp.data()[static_cast<std::size_t>(k)].x_ref;
    for (int k = 0; k < ocp.knots(); ++k) sqp.u()[static_cast<std::size_t>(k)] = ocp.data()[static_cast<std::size_t>(k)].u_ref;
    sqp.x()[0] = inst->mpc->measured_state();
    state.ResumeTiming();
    iterations = sqp.solve(inst->mpc->measured_state(), 200).iterations;
  }
  state.counters["sqp_iterations"] = iterations;
}
BENCHMARK(BM_MPC_SQPConverged)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_MPC_Step(benchmark::State& state) {
  auto inst = instance(state);
  if (!inst) return;
  msg::BaseState st = inst->state;
  double t = 0.0;
  for (auto _ : state) {
    st.t_sample = from_seconds(t);
    benchmark::DoNotOptimize(inst->mpc->step(st, inst->gait).count);
    t += 0.01;
    if (t > 0.6) t = 0.0;  // stay near the instance's state
  }
}
BENCHMARK(BM_MPC_Step)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_Ipopt_SameOCP(benchmark::State& state) {
  auto inst = instance(state);
  if (!inst) return;
  const CentroidalOcp& ocp = inst->mpc->ocp();
  std::vector<StateVector> x0(static_cast<std::size_t>(ocp.knots() + 1));
  std::vector<InputVector> u0(static_cast<std::size_t>(ocp.knots()));
  for (int k = 0; k <= ocp.knots(); ++k) x0[static_cast<std::size_t>(k)] = ocp.data()[static_cast<std::size_t>(k)].x_ref;
  for (int k = 0; k < ocp.knots(); ++k) u0[static_cast<std::size_t>(k)] = ocp.data()[static_cast<std::size_t>(k)].u_ref;
  x0[0] = inst->mpc->measured_state();
  int iterations = 0;
  for (auto _ : state) {
    const oracle::IpoptOcpResult r = oracle::solve_ocp_with_ipopt(ocp, inst->mpc->measured_state(), x0, u0);
    iterations = r.iterations;
    benchmark::DoNotOptimize(r.cost);
  }
  state.counters["ipopt_iterations"] = iterations;
}
BENCHMARK(BM_Ipopt_SameOCP)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace quadpips::control::mpc
