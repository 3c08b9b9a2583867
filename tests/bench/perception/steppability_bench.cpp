// Steppability inference on one core (issue 8): the shipped ONNX model through OpenCV DNN
// (DNN_BACKEND_OPENCV, DNN_TARGET_CPU, cv::setNumThreads(1)) at its input size, 160 x 120, on a
// frame rendered from the benchmark worlds (committed fixture). Goal: >= 10 Hz (<= 100 ms).
//   BM_Steppability_Infer      conditioned 160 x 120 frame -> labels (network input prep, forward, argmax)
//   BM_Steppability_InferRaw   raw 640 x 480 frame -> conditioning (decimation x4, hole filling) -> labels
//   BM_Steppability_ApplyLabels the egocan task's share: a labelled 160 x 120 frame applied to the
//                               egocan with its own pose (every stored point projected into it)
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <memory>
#include <string>

#include "common/robot/robot_description.hpp"
#include "perception/egocan/egocan.hpp"
#include "perception/steppability/scene_generator.hpp"
#include "perception/steppability/steppability.hpp"
#include "common/testing/source_tree.hpp"

namespace quadpips::perception {
namespace {

std::string source_dir() { return ::quadpips::testing::source_dir(); }

std::unique_ptr<msg::DepthImage> fixture_frame(msg::LabelImage* labels = nullptr) {
  auto d = std::make_unique<msg::DepthImage>();
  auto own = std::make_unique<msg::LabelImage>();
  msg::LabelImage* l = labels ? labels : own.get();
  const std::string dir = source_dir() + "/tests/perception/steppability/data/bench/frames/";
  if (!stepp::read_frame(dir + "000000_depth.png", dir + "000000_label.png", *d, *l)) return nullptr;
  d->fx = d->fy = 95.65f;
  d->cx = 79.5f;
  d->cy = 59.5f;
  // The Go2's camera mount on a level torso facing +x.
  const robot::RobotDescription robot = robot::load_robot(source_dir() + "/config/robots/go2.yaml");
  const math::Quat q(robot.camera.base_T_camera().rotation());
  d->world_T_camera.rotation = {q.w(), q.x(), q.y(), q.z()};
  d->world_T_camera.translation = {0.0, 0.0, robot.nominal_base_height};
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

void BM_Steppability_ApplyLabels(benchmark::State& state) {
  auto labels = std::make_unique<msg::LabelImage>();
  const auto d = fixture_frame(labels.get());
  if (!d) {
    state.SkipWithError("fixture frame missing");
    return;
  }
  auto frame = std::make_unique<msg::StepLabelFrame>();
  frame->width = d->width;
  frame->height = d->height;
  frame->fx = d->fx;
  frame->fy = d->fy;
  frame->cx = d->cx;
  frame->cy = d->cy;
  frame->world_T_camera = d->world_T_camera;
  const auto n = static_cast<std::ptrdiff_t>(d->width) * d->height;
  std::copy(d->depth.begin(), d->depth.begin() + n, frame->depth.begin());
  std::copy(labels->label.begin(), labels->label.begin() + n, frame->label.begin());
  LeggedEgocan ego(EgocanConfig{});
  const math::Pose cam = msg::to_pose(d->world_T_camera);
  ego.insert(*d, nullptr, nullptr, cam);
  // The robot moved 5 cm on since the labelled frame.
  ego.propagate(LeggedEgocan::egocan_frame(math::Pose{cam.rotation, cam.translation + math::Vec3(0.05, 0, 0)}), 1);
  std::size_t labelled = 0;
  for (auto _ : state) {
    labelled = ego.apply_labels(*frame);
    benchmark::DoNotOptimize(labelled);
  }
  state.counters["points"] = static_cast<double>(labelled);
}
BENCHMARK(BM_Steppability_ApplyLabels)->Unit(benchmark::kMicrosecond)->MinTime(1.0);

}  // namespace
}  // namespace quadpips::perception
