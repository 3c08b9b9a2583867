// Asynchronous labels (issue 8 item 3): the steppability task's call (SteppabilityLabeller) and
// the obstructed balance beam through the asynchronous path, as the stack runs it: every 30 Hz
// frame inserted into the egocan without labels, inference at 5 Hz on the newest frame, its labels
// applied 200 ms later (six frames on: the executive publishes a task's output at the end of its
// period, logical execution time) with that frame's own pose. The barriers must come out
// passable, not steppable, and the beam's top steppable. The simulator's ground-truth labels
// through the same asynchronous path are the oracle.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>

#include "common/config/config.hpp"
#include "common/testing/alloc_counter.hpp"
#include "perception/egocan/egocan.hpp"
#include "perception/steppability/labeller.hpp"
#include "perception/steppability/scene_generator.hpp"
#include "perception/steppability/steppability.hpp"
#include "sim_stub/world.hpp"
#include "tests/perception/steppability/stepp_test_util.hpp"

namespace quadpips::perception::stepp {
namespace {

StepLabellerSettings labeller_settings() {
  StepLabellerSettings s;
  s.net.model_path = default_steppability_model(testing::source_dir());
  s.max_age_s = 0.5;
  return s;
}

using testing::capsule_distance;
using testing::Tally;

struct Walk {
  Tally barrier, beam;                // at each application (5 Hz)
  Tally barrier_30hz, beam_30hz;      // after every insert (30 Hz)
  std::size_t applied = 0, rejected = 0;
  std::uint64_t allocations = 0;      // in insert + apply after the first application
};

// The labelled frame of the ground truth, as the network's task would hand it over.
void truth_frame(StepDepthConditioner& cond, const msg::DepthImage& raw, const msg::LabelImage& truth,
                 msg::DepthImage& tmp, msg::LabelImage& small, msg::StepLabelFrame& out) {
  cond.condition(raw, tmp);
  downsample_labels(truth, tmp.width, tmp.height, small);
  out.t_sample = tmp.t_sample;
  out.width = tmp.width;
  out.height = tmp.height;
  out.fx = tmp.fx;
  out.fy = tmp.fy;
  out.cx = tmp.cx;
  out.cy = tmp.cy;
  out.world_T_camera = tmp.world_T_camera;
  const auto n = static_cast<std::ptrdiff_t>(tmp.width) * tmp.height;
  std::copy(tmp.depth.begin(), tmp.depth.begin() + n, out.depth.begin());
  // Where conditioning left a pixel invalid the network says unknown; so does the truth here.
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    out.label[k] = tmp.depth[k] == tmp.depth[k] ? small.label[k] : std::uint8_t{0};
  }
}

// Walks the beam at 0.5 m/s; two egocans see the same frames: one takes the network's labels, one
// the ground truth's, both through the asynchronous path.
std::array<Walk, 2> walk() {
  const robot::RobotDescription& robot = testing::robot_go2();
  const sim::World world =
      sim::load_world(testing::source_dir() + "/config/worlds/go2/obstructed_balance_beam.yaml");
  std::vector<const sim::WorldGeom*> barriers;
  for (const auto& g : world.geoms) {
    if (g.name.rfind("barrier", 0) == 0) barriers.push_back(&g);
  }
  EXPECT_EQ(barriers.size(), 3u);
  SceneRenderer renderer(robot, world, sim::DepthNoise{}, 3);
  SteppabilityLabeller labeller(labeller_settings());
  StepDepthConditioner cond(160, 120);
  const Eigen::Isometry3d bc = robot.camera.base_T_camera();
  const math::Pose base_T_camera{math::Quat(bc.rotation()), bc.translation()};
  EgocanSettings settings;
  EgocanPipeline net_pipe(settings, base_T_camera), truth_pipe(settings, base_T_camera);
  auto raw = std::make_unique<msg::DepthImage>();
  auto truth = std::make_unique<msg::LabelImage>();
  auto tmp = std::make_unique<msg::DepthImage>();
  auto small = std::make_unique<msg::LabelImage>();
  auto net_frame = std::make_unique<msg::StepLabelFrame>();
  auto truth_lab = std::make_unique<msg::StepLabelFrame>();
  std::array<Walk, 2> out;
  int pending_at = -1;  // frame index at which the labels in flight are handed to the egocan
  constexpr int kFrames = 97;            // 3.2 s at 30 Hz: 1.6 m
  constexpr int kInferEvery = 6;         // 5 Hz
  constexpr int kLatencyFrames = 6;      // 200 ms from the frame to its labels in the egocan
  constexpr int kPropagatePerFrame = 6;  // 200 Hz
  const TimeNs dt = kNsPerSec / 30;
  auto tally = [&](EgocanPipeline& pipe, Tally& barrier, Tally& beam) {
    const SurfaceView low = pipe.egocan().surface(Surface::kLowerCap);
    const math::Pose& E = pipe.egocan().world_T_egocan();
    for (std::size_t i = 0; i < static_cast<std::size_t>(low.width * low.height); ++i) {
      if (!low.valid(i)) continue;
      const auto& p = low.pixel[i].p;
      const Eigen::Vector3d w = E * Eigen::Vector3d(p[0], p[1], p[2]);
      double d_barrier = 1e9;
      const sim::WorldGeom* nearest = nullptr;
      for (const auto* b : barriers) {
        const double d = capsule_distance(*b, w);
        if (d < d_barrier) {
          d_barrier = d;
          nearest = b;
        }
      }
      if (w.z() >= 0.015 && d_barrier < nearest->radius + 0.01) {
        barrier.add(low.pixel[i].label);
      } else if (std::fabs(w.z()) < 0.01 && std::fabs(w.y()) < 0.12 && w.x() > 0.65 && w.x() < 1.75 &&
                 d_barrier > nearest->radius + 0.05) {
        beam.add(low.pixel[i].label);
      }
    }
  };
  TimeNs t = 0;
  // Heap counted on the egocan side only (propagate, insert, apply) once warm (after the first
  // application): the renderer and the inference, the other task, allocate.
  quadpips::testing::AllocationCounter counter;
  bool warm = false;
  for (int k = 0; k < kFrames; ++k) {
    std::uint64_t before = counter.count();
    // Propagation by the base motion at 200 Hz up to the frame's time.
    for (int j = 1; j <= kPropagatePerFrame; ++j) {
      const double x = 0.5 * (static_cast<double>(t) + static_cast<double>(j * dt) / kPropagatePerFrame) / 1e9;
      const math::Pose wb{math::Quat::Identity(), math::Vec3(x, 0.0, robot.nominal_base_height)};
      const math::Pose E = LeggedEgocan::egocan_frame(wb * base_T_camera);
      const TimeNs tj = t + j * dt / kPropagatePerFrame;
      net_pipe.egocan().propagate(E, tj);
      truth_pipe.egocan().propagate(E, tj);
    }
    t += dt;
    const math::Pose world_T_base{math::Quat::Identity(),
                                  math::Vec3(0.5 * static_cast<double>(t) / 1e9, 0.0, robot.nominal_base_height)};
    renderer.render(world_T_base * base_T_camera, *raw, *truth);
    raw->t_sample = t;
    if (warm) out[0].allocations += counter.count() - before;
    before = counter.count();
    // The egocan task: every frame, unlabelled.
    net_pipe.on_depth_frame(*raw);
    truth_pipe.on_depth_frame(*raw);
    if (k == pending_at) {
      const bool a = net_pipe.on_step_labels(*net_frame);
      const bool b = truth_pipe.on_step_labels(*truth_lab);
      out[0].applied += a ? 1u : 0u;
      out[0].rejected += a ? 0u : 1u;
      out[1].applied += b ? 1u : 0u;
      out[1].rejected += b ? 0u : 1u;
    }
    if (warm) out[0].allocations += counter.count() - before;
    warm = warm || k == pending_at;
    if (k == pending_at) {
      tally(net_pipe, out[0].barrier, out[0].beam);
      tally(truth_pipe, out[1].barrier, out[1].beam);
    }
    tally(net_pipe, out[0].barrier_30hz, out[0].beam_30hz);
    tally(truth_pipe, out[1].barrier_30hz, out[1].beam_30hz);
    // The steppability task: the newest frame, every 200 ms.
    if (k % kInferEvery == 0) {
      const LabelStatus s = labeller.step(*raw, t + 10 * kNsPerMs, *net_frame);
      EXPECT_EQ(s, LabelStatus::kLabelled) << to_string(s) << ": " << labeller.last_error();
      truth_frame(cond, *raw, *truth, *tmp, *small, *truth_lab);
      pending_at = k + kLatencyFrames;
    }
  }
  return out;
}

TEST(StepAsync, ObstructedBalanceBeamThroughTheAsynchronousPath) {
  const std::array<Walk, 2> w = walk();
  const Walk& net = w[0];
  const Walk& truth = w[1];
  for (int k = 0; k < 2; ++k) {
    const Walk& x = w[static_cast<std::size_t>(k)];
    std::printf("%s: %zu applications (%zu rejected); at the applications (5 Hz): barrier floor points %zu "
                "(passable %.3f, steppable %.3f, non-passable %.3f, unknown %.3f), beam top %zu (steppable "
                "%.3f, unknown %.3f); after every frame (30 Hz): barrier unknown %.3f, passable of known %.3f, "
                "beam top unknown %.3f, steppable of known %.3f\n",
                k == 0 ? "network" : "ground truth", x.applied, x.rejected, x.barrier.total(),
                x.barrier.share(msg::Steppability::kPassable), x.barrier.share(msg::Steppability::kSteppable),
                x.barrier.share(msg::Steppability::kNonPassable), x.barrier.share(msg::Steppability::kUnknown),
                x.beam.total(), x.beam.share(msg::Steppability::kSteppable),
                x.beam.share(msg::Steppability::kUnknown), x.barrier_30hz.share(msg::Steppability::kUnknown),
                x.barrier_30hz.known_share(msg::Steppability::kPassable),
                x.beam_30hz.share(msg::Steppability::kUnknown),
                x.beam_30hz.known_share(msg::Steppability::kSteppable));
  }
  EXPECT_EQ(net.applied, 16u);
  EXPECT_EQ(net.rejected, 0u);
  EXPECT_EQ(net.allocations, 0u);
  // The oracle through the asynchronous path.
  ASSERT_GT(truth.barrier.total(), 200u);
  EXPECT_GT(truth.barrier.share(msg::Steppability::kPassable), 0.9);
  EXPECT_GT(truth.beam.share(msg::Steppability::kSteppable), 0.9);
  // The network.
  ASSERT_GT(net.barrier.total(), 200u);
  EXPECT_GT(net.barrier.share(msg::Steppability::kPassable), 0.6);
  EXPECT_LT(net.barrier.share(msg::Steppability::kSteppable), 0.25);
  ASSERT_GT(net.beam.total(), 2000u);
  EXPECT_GT(net.beam.share(msg::Steppability::kSteppable), 0.8);
  // Between applications the labels persist on the same surfaces: of the known labels, the same.
  EXPECT_GT(net.barrier_30hz.known_share(msg::Steppability::kPassable), 0.6);
  EXPECT_GT(net.beam_30hz.known_share(msg::Steppability::kSteppable), 0.8);
}

TEST(StepAsync, LabellerReportsOldEmptyAndFailedFramesAndWritesNothing) {
  SteppabilityLabeller labeller(labeller_settings());
  auto raw = std::make_unique<msg::DepthImage>();
  auto out = std::make_unique<msg::StepLabelFrame>();
  out->t_sample = -7;
  EXPECT_EQ(labeller.step(*raw, 0, *out), LabelStatus::kNoFrame);
  raw->width = 640;
  raw->height = 480;
  raw->fx = raw->fy = 382.6f;
  raw->cx = 319.5f;
  raw->cy = 239.5f;
  raw->world_T_camera.rotation = {1, 0, 0, 0};
  std::fill(raw->depth.begin(), raw->depth.begin() + 640 * 480, 1.0f);
  raw->t_sample = kNsPerSec;
  EXPECT_EQ(labeller.step(*raw, kNsPerSec + 600 * kNsPerMs, *out), LabelStatus::kTooOld);
  raw->width = 100;  // not the model input times a power of two
  raw->height = 100;
  EXPECT_EQ(labeller.step(*raw, kNsPerSec, *out), LabelStatus::kFailed);
  EXPECT_NE(labeller.last_error().find("100x100"), std::string::npos) << labeller.last_error();
  EXPECT_EQ(out->t_sample, -7);  // nothing written
  raw->width = 640;
  raw->height = 480;
  EXPECT_EQ(labeller.step(*raw, kNsPerSec + 400 * kNsPerMs, *out), LabelStatus::kLabelled);
  EXPECT_EQ(out->t_sample, kNsPerSec);
  EXPECT_EQ(out->width, 160);
  EXPECT_EQ(out->height, 120);
  EXPECT_FLOAT_EQ(out->fx, 382.6f / 4);
  EXPECT_EQ(labeller.stats().labelled, 1u);
  EXPECT_EQ(labeller.stats().too_old, 1u);
  EXPECT_EQ(labeller.stats().failed, 1u);
  EXPECT_EQ(labeller.stats().no_frame, 1u);
}

TEST(StepAsync, SettingsFromPerceptionYaml) {
  const StepLabellerSettings s = load_steppability_settings(testing::source_dir() + "/config/perception.yaml");
  EXPECT_TRUE(std::ifstream(s.net.model_path).good()) << s.net.model_path;
  EXPECT_EQ(s.net.input_width, 160);
  EXPECT_EQ(s.net.input_height, 120);
  EXPECT_EQ(s.net.threads, 1);
  EXPECT_DOUBLE_EQ(s.max_age_s, 0.5);
  auto expect_error = [](const std::string& text, const std::string& needle) {
    try {
      steppability_settings_from_yaml(config::Node::load_string(text, "perception.yaml"));
      ADD_FAILURE() << "accepted: " << text;
    } catch (const config::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_error("input_width: 160\n", "key 'model'");
  expect_error("model: m.onnx\ninput_width: 400\n", "perception.yaml:2: key 'input_width'");
  expect_error("model: m.onnx\nmax_age: 1\n", "key 'max_age'");
}

}  // namespace
}  // namespace quadpips::perception::stepp
