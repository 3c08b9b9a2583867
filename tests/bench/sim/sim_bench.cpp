// Simulation speed (issue 3). Goals: physics at least 20x real time, one 640x480 depth frame
// under 20 ms on one core. Data files are read from $QUADPIPS_SOURCE_DIR (default: the working
// directory, i.e. run from the repository root).
//   BM_Sim_Step1ms/<robot>[_<world>]  one 1 ms control period of physics, the robot standing (on
//                                     flat ground: the benchmark case); x_real_time = simulated s
//                                     per wall s
//   BM_Sim_Depth640x480/<robot>_<world>  one depth frame with noise, from the robot's camera at the
//                                     start (flat: the benchmark case; the others for scale)
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <memory>
#include <string>

#include "sim_stub/simulator.hpp"
#include "common/testing/source_tree.hpp"

namespace quadpips::sim {
namespace {

std::string data_dir() { return ::quadpips::testing::source_dir(); }

std::unique_ptr<Simulator> make(const std::string& robot, const std::string& world) {
  return Simulator::from_files(data_dir() + "/config/robots/" + robot + ".yaml",
                               data_dir() + "/config/worlds/" + robot + "/" + world + ".yaml", SimOptions{});
}

void BM_Sim_Step1ms(benchmark::State& state, const char* robot, const char* world) {
  auto sim = make(robot, world);
  sim->set_command(sim->standing_command());
  for (auto _ : state) {
    sim->step();
    benchmark::DoNotOptimize(sim->data()->qpos[2]);
  }
  state.counters["x_real_time"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * 1e-3, benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(BM_Sim_Step1ms, go2, "go2", "flat")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Sim_Step1ms, anymal_c, "anymal_c", "flat")->Unit(benchmark::kMicrosecond);
// For scale: standing among many geoms (collision broad phase, contacts on tilted boxes).
BENCHMARK_CAPTURE(BM_Sim_Step1ms, anymal_c_rubble, "anymal_c", "rubble")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Sim_Step1ms, go2_sparse_stepping_stones, "go2", "sparse_stepping_stones")
    ->Unit(benchmark::kMicrosecond);

void BM_Sim_Depth640x480(benchmark::State& state, const char* robot, const char* world) {
  auto sim = make(robot, world);
  auto depth = std::make_unique<msg::DepthImage>();
  for (auto _ : state) {
    sim->render_depth(*depth, nullptr);
    benchmark::DoNotOptimize(depth->depth[0]);
  }
  state.SetItemsProcessed(state.iterations() * depth->width * depth->height);
}
BENCHMARK_CAPTURE(BM_Sim_Depth640x480, go2_flat, "go2", "flat")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Sim_Depth640x480, anymal_c_flat, "anymal_c", "flat")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Sim_Depth640x480, anymal_c_rubble, "anymal_c", "rubble")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Sim_Depth640x480, go2_sparse_stepping_stones, "go2", "sparse_stepping_stones")
    ->Unit(benchmark::kMillisecond);

// The label image alongside (what the steppability work asks of the simulation).
void BM_Sim_DepthAndLabels640x480(benchmark::State& state, const char* robot, const char* world) {
  auto sim = make(robot, world);
  auto depth = std::make_unique<msg::DepthImage>();
  auto labels = std::make_unique<msg::LabelImage>();
  for (auto _ : state) {
    sim->render_depth(*depth, labels.get());
    benchmark::DoNotOptimize(labels->label[0]);
  }
}
BENCHMARK_CAPTURE(BM_Sim_DepthAndLabels640x480, anymal_c_rubble, "anymal_c", "rubble")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace quadpips::sim
