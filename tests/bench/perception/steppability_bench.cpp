// Steppability inference on one core (issue 8): the shipped ONNX model through OpenCV DNN
// (DNN_BACKEND_OPENCV, DNN_TARGET_CPU, cv::setNumThreads(1)) at its input size, 160 x 120, on a
// frame rendered from the benchmark worlds (committed fixture). Goal: >= 10 Hz (<= 100 ms).
//   BM_Steppability_Infer      conditioned 160 x 120 frame -> labels (network input prep, forward, argmax)
//   BM_Steppability_InferRaw   raw 640 x 480 frame -> conditioning (decimation x4, hole filling) -> labels
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <memory>
#include <string>

#include "common/robot/robot_description.hpp"
#include "perception/steppability/scene_generator.hpp"
#include "perception/steppability/steppability.hpp"

namespace quadpips::perception {
namespace {

std::string source_dir() {
  const char* s = std::getenv("QUADPIPS_SOURCE_DIR");
  return s ? s : QUADPIPS_STEPP_SOURCE_DIR;
}

std::unique_ptr<msg::DepthImage> fixture_frame() {
  auto d = std::make_unique<msg::DepthImage>();
  auto l = std::make_unique<msg::LabelImage>();
  const std::string dir = source_dir() + "/tests/perception/steppability/data/bench/frames/";
  if (!stepp::read_frame(dir + "000000_depth.png", dir + "000000_label.png", *d, *l)) return nullptr;
  d->fx = d->fy = 95.65f;
  d->cx = 79.5f;
  d->cy = 59.5f;
  // The Go2's camera mount on a level torso facing +x.
  const robot::RobotDescription robot = robot::load_robot(source_dir() + "/config/robots/go2.yaml");
  const math::Quat q(robot.camera.base_T_camera().rotation());
  d->world_T_camera.rotation = {q.w(), q.x(), q.y(), q.z()};
  return d;
}

void BM_Steppability_Infer(benchmark::State& state) {
  SteppabilityConfig cfg;
  cfg.model_path = default_steppability_model(source_dir());
  cfg.threads = 1;
  SteppabilityNet net(cfg);
  const auto d = fixture_frame();
  if (!d) {
    state.SkipWithError("fixture frame missing");
    return;
  }
  auto out = std::make_unique<msg::LabelImage>();
  for (auto _ : state) {
    net.infer_conditioned(*d, *out);
    benchmark::DoNotOptimize(out->label.data());
  }
  state.counters["Hz"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Steppability_Infer)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_Steppability_InferRaw(benchmark::State& state) {
  SteppabilityConfig cfg;
  cfg.model_path = default_steppability_model(source_dir());
  cfg.threads = 1;
  SteppabilityNet net(cfg);
  const auto small = fixture_frame();
  if (!small) {
    state.SkipWithError("fixture frame missing");
    return;
  }
  // A 640 x 480 raw frame: the fixture upsampled x4 (nearest).
  auto raw = std::make_unique<msg::DepthImage>(*small);
  raw->width = 640;
  raw->height = 480;
  raw->fx = raw->fy = 382.6f;
  raw->cx = 319.5f;
  raw->cy = 239.5f;
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      raw->depth[static_cast<std::size_t>(v * 640 + u)] = small->depth[static_cast<std::size_t>((v / 4) * 160 + u / 4)];
    }
  }
  auto out = std::make_unique<msg::LabelImage>();
  for (auto _ : state) {
    net.infer(*raw, *out);
    benchmark::DoNotOptimize(out->label.data());
  }
  state.counters["Hz"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Steppability_InferRaw)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace
}  // namespace quadpips::perception
