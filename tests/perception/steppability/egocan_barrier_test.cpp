// Asynchronous labels in the egocan (issue 8): the Go2 walks the obstructed balance beam
// (config/worlds/go2/obstructed_balance_beam.yaml: three capsules of r = 3 cm lying across the
// beam, tops 6 cm over it, under h_swing_max); each simulated 640 x 480 frame goes through the
// shipped network (conditioning, OpenCV DNN) and into the egocan with its labels. The floor
// points on the barriers must come out passable, not steppable. The simulator's ground-truth
// labels through the same chain are the oracle.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "perception/egocan/egocan.hpp"
#include "perception/steppability/scene_generator.hpp"
#include "perception/steppability/steppability.hpp"
#include "sim_stub/world.hpp"
#include "tests/perception/steppability/stepp_test_util.hpp"

namespace quadpips::perception::stepp {
namespace {

using testing::capsule_distance;
using testing::Tally;

// Walks the beam; returns the labels of the floor-cap points on the barriers (summed over frames).
Tally walk(const robot::RobotDescription& robot, const std::string& robot_name, bool use_network) {
  const sim::World world =
      sim::load_world(testing::source_dir() + "/config/worlds/" + robot_name + "/obstructed_balance_beam.yaml");
  std::vector<const sim::WorldGeom*> barriers;
  for (const auto& g : world.geoms) {
    if (g.name.rfind("barrier", 0) == 0) barriers.push_back(&g);
  }
  EXPECT_EQ(barriers.size(), 3u);
  SceneRenderer renderer(robot, world, sim::DepthNoise{}, 3);
  SteppabilityConfig cfg;
  cfg.model_path = default_steppability_model(testing::source_dir());
  std::unique_ptr<SteppabilityNet> net;
  if (use_network) net = std::make_unique<SteppabilityNet>(cfg);
  EgocanSettings settings;
  const Eigen::Isometry3d bc = robot.camera.base_T_camera();
  const math::Pose base_T_camera{math::Quat(bc.rotation()), bc.translation()};
  EgocanPipeline pipe(settings, base_T_camera);
  auto raw = std::make_unique<msg::DepthImage>();
  auto truth = std::make_unique<msg::LabelImage>();
  auto labels = std::make_unique<msg::LabelImage>();
  Tally t;
  TimeNs time = 0;
  const double scale = robot_name == "go2" ? 1.0 : 1.0 / 0.6;  // the worlds' robot scale
  for (int k = 0; k <= 16; ++k) {
    const double x = 0.1 * scale * k;
    const math::Pose world_T_base{math::Quat::Identity(), math::Vec3(x, 0.0, robot.nominal_base_height)};
    const math::Pose world_T_camera = world_T_base * base_T_camera;
    renderer.render(world_T_camera, *raw, *truth);
    time += 200 * kNsPerMs;
    raw->t_sample = time;
    if (use_network) {
      net->infer(*raw, *labels);  // 160 x 120; the egocan samples it by nearest pixel
    } else {
      *labels = *truth;
      labels->t_sample = time;
    }
    pipe.egocan().propagate(LeggedEgocan::egocan_frame(world_T_camera), time);
    pipe.on_depth_frame(*raw, labels.get());
    const SurfaceView low = pipe.egocan().surface(Surface::kLowerCap);
    const math::Pose& E = pipe.egocan().world_T_egocan();
    for (std::size_t i = 0; i < static_cast<std::size_t>(low.width * low.height); ++i) {
      if (!low.valid(i)) continue;
      const auto& p = low.pixel[i].p;
      const Eigen::Vector3d w = E * Eigen::Vector3d(p[0], p[1], p[2]);
      if (w.z() < 0.015) continue;  // the beam's top and below
      for (const auto* b : barriers) {
        if (capsule_distance(*b, w) < b->radius + 0.01) {
          ++t.label[low.pixel[i].label];
          break;
        }
      }
    }
  }
  return t;
}

void check_barriers(const robot::RobotDescription& robot, const std::string& robot_name) {
  const Tally truth = walk(robot, robot_name, false);
  const Tally net = walk(robot, robot_name, true);
  std::printf("%s: barrier floor points, ground truth: %zu (passable %.3f, steppable %.3f); network: %zu "
              "(passable %.3f, steppable %.3f, non-passable %.3f, unknown %.3f)\n",
              robot_name.c_str(), truth.total(), truth.share(msg::Steppability::kPassable), truth.share(msg::Steppability::kSteppable),
              net.total(), net.share(msg::Steppability::kPassable), net.share(msg::Steppability::kSteppable),
              net.share(msg::Steppability::kNonPassable), net.share(msg::Steppability::kUnknown));
  // The oracle: the simulator's policy labels the barriers passable.
  ASSERT_GT(truth.total(), 200u);
  EXPECT_GT(truth.share(msg::Steppability::kPassable), 0.95);
  // The network's labels through the same chain.
  ASSERT_GT(net.total(), 200u);
  EXPECT_GT(net.share(msg::Steppability::kPassable), 0.6);
  EXPECT_LT(net.share(msg::Steppability::kSteppable), 0.25);
}

TEST(StepEgocan, ObstructedBalanceBeamBarriersArePassableNotSteppable) { check_barriers(testing::robot_go2(), "go2"); }

TEST(StepEgocan, AnymalCObstructedBalanceBeamBarriersArePassableNotSteppable) {
  check_barriers(testing::robot_anymal_c(), "anymal_c");
}

}  // namespace
}  // namespace quadpips::perception::stepp
