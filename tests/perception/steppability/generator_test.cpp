// Synthetic steppability data (issue 8, item 1): determinism of the written data set, the label
// policy per primitive class (against an oracle computed from each primitive's own parameters),
// the corruption's contract, and the scene layouts.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "common/robot/robot_description.hpp"
#include "perception/steppability/scene_generator.hpp"
#include "perception/steppability/steppability.hpp"
#include "tests/perception/steppability/stepp_test_util.hpp"

namespace quadpips::perception::stepp {
namespace {

using msg::Steppability;
using testing::robot_go2;

std::string slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

TEST(StepGenerator, SameSeedSameFilesOtherSeedOtherFiles) {
  const robot::RobotDescription& robot = robot_go2();
  GeneratorOptions opt;
  opt.seed = 7;
  opt.scenes = 4;
  opt.frames_per_scene = 2;
  const auto root = std::filesystem::temp_directory_path() / ("stepp_gen_test_" + std::to_string(::getpid()));
  std::filesystem::remove_all(root);
  EXPECT_EQ(generate_dataset(robot, opt, (root / "a").string()), 8);
  EXPECT_EQ(generate_dataset(robot, opt, (root / "b").string()), 8);
  opt.seed = 8;
  EXPECT_EQ(generate_dataset(robot, opt, (root / "c").string()), 8);
  std::size_t files = 0, differ_c = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root / "a")) {
    if (!e.is_regular_file()) continue;
    const auto rel = std::filesystem::relative(e.path(), root / "a");
    ASSERT_TRUE(std::filesystem::exists(root / "b" / rel)) << rel;
    EXPECT_EQ(slurp(e.path()), slurp(root / "b" / rel)) << rel << " differs between two runs of seed 7";
    differ_c += slurp(e.path()) != slurp(root / "c" / rel) ? 1u : 0u;
    ++files;
  }
  EXPECT_EQ(files, 8u * 2u + 1u);  // depth + label per frame, the manifest
  EXPECT_GT(differ_c, 8u) << "seed 8 should give other frames";
  // The written frames are the model's input size, depth in mm, labels 0..3.
  auto d = std::make_unique<msg::DepthImage>();
  auto l = std::make_unique<msg::LabelImage>();
  ASSERT_TRUE(read_frame((root / "a/frames/000000_depth.png").string(), (root / "a/frames/000000_label.png").string(), *d, *l));
  EXPECT_EQ(d->width, 160);
  EXPECT_EQ(d->height, 120);
  for (int i = 0; i < d->width * d->height; ++i) {
    const auto k = static_cast<std::size_t>(i);
    ASSERT_LE(l->label[k], 3);
    if (!(d->depth[k] == d->depth[k])) {
      EXPECT_EQ(l->label[k], 0) << "an invalid depth pixel must be unknown";
    }
  }
  std::filesystem::remove_all(root);
}

// Renders `geoms` on flat ground in front of the nominal camera and returns the labels of the
// pixels that see them (their depth differs from the empty scene's).
std::array<std::size_t, 4> object_labels(const std::vector<sim::WorldGeom>& geoms) {
  const robot::RobotDescription& robot = robot_go2();
  sim::World empty;
  empty.name = empty.file = "empty";
  sim::World w = empty;
  for (const sim::WorldGeom& g : geoms) {
    w.geoms.push_back(g);
    w.geoms.back().name = "object" + std::to_string(w.geoms.size());
  }
  sim::DepthNoise off;
  off.enabled = false;
  SceneRenderer r0(robot, empty, off, 1), r1(robot, w, off, 1);
  const Eigen::Isometry3d bc = robot.camera.base_T_camera();
  const math::Pose world_T_camera =
      math::Pose{math::Quat::Identity(), math::Vec3(0, 0, robot.nominal_base_height)} *
      math::Pose{math::Quat(bc.rotation()), bc.translation()};
  auto d0 = std::make_unique<msg::DepthImage>(), d1 = std::make_unique<msg::DepthImage>();
  auto l0 = std::make_unique<msg::LabelImage>(), l1 = std::make_unique<msg::LabelImage>();
  r0.render(world_T_camera, *d0, *l0);
  r1.render(world_T_camera, *d1, *l1);
  std::array<std::size_t, 4> hist{};
  for (std::size_t i = 0; i < static_cast<std::size_t>(d1->width * d1->height); ++i) {
    const float a = d0->depth[i], b = d1->depth[i];
    const bool differs = (b == b) && (!(a == a) || std::abs(a - b) > 1e-4f);
    if (differs) ++hist[l1->label[i]];
  }
  return hist;
}

std::array<std::size_t, 4> object_labels(const sim::WorldGeom& g) { return object_labels(std::vector<sim::WorldGeom>{g}); }

double top_height(const sim::WorldGeom& g) {
  switch (g.shape) {
    case sim::Shape::kSphere: return g.pos.z() + g.radius;
    case sim::Shape::kCylinder:
    case sim::Shape::kCapsule: return g.pos.z() + g.radius;  // lying
    default: return g.pos.z() + g.size.z() / 2;
  }
}

TEST(StepGenerator, LabelPolicyPerPrimitiveClass) {
  for (int ci = 0; ci < kPrimitiveClasses; ++ci) {
    const auto c = static_cast<PrimitiveClass>(ci);
    int seen = 0;
    for (std::uint64_t s = 0; s < 10; ++s) {
      sim::Rng rng(100 + s, 9);
      const sim::WorldGeom g = make_primitive(c, rng, 0.75, 0.0, 0.0);
      const auto h = object_labels(g);
      const std::size_t n = h[1] + h[2] + h[3];
      if (n < 20) continue;  // out of view
      ++seen;
      const double top = top_height(g);
      const std::string what = std::string(primitive_name(c)) + " sample " + std::to_string(s) + " (top " +
                               std::to_string(top) + " m): steppable " + std::to_string(h[1]) + ", passable " +
                               std::to_string(h[2]) + ", non-passable " + std::to_string(h[3]);
      switch (c) {
        case PrimitiveClass::kSphere:
        case PrimitiveClass::kSemisphere:
        case PrimitiveClass::kPole:
        case PrimitiveClass::kPipe:
        case PrimitiveClass::kTube: {
          // Round shapes: one label by their top height over the ground.
          const Steppability want = top <= sim::kSwingHeightMax ? Steppability::kPassable : Steppability::kNonPassable;
          EXPECT_EQ(h[static_cast<std::size_t>(want)], n) << what;
          if (c == PrimitiveClass::kPole) {
            EXPECT_LE(g.radius, 0.05) << what;
          }
          if (c == PrimitiveClass::kPipe) {
            EXPECT_GE(g.radius, 0.06) << what;
          }
          if (c == PrimitiveClass::kSemisphere) {
            EXPECT_NEAR(g.pos.z(), 0.0, 1e-12) << what;
          }
          break;
        }
        case PrimitiveClass::kCuboid:
        case PrimitiveClass::kCylinder: {
          // Steppable top (in view from the 0.34 m camera when lower than 0.2 m); vertical faces
          // passable or not by the step height vs h_swing_max.
          if (top < 0.2) {
            EXPECT_GT(h[1], 0u) << what;
          }
          const bool tilted = g.rpy.x() != 0.0 || g.rpy.y() != 0.0;
          if (!tilted) {
            const double rise = g.size.z();
            if (rise <= sim::kSwingHeightMax - 0.01) {
              EXPECT_EQ(h[3], 0u) << what;
            }
            if (rise > sim::kSwingHeightMax + 0.01) {
              EXPECT_EQ(h[2], 0u) << what;
            }
          }
          break;
        }
        case PrimitiveClass::kRamp:
          if (top < 0.2) {
            EXPECT_GT(h[1], 0u) << what;
          }
          if (g.size.z() <= sim::kSwingHeightMax - 0.01) {
            EXPECT_EQ(h[3], 0u) << what;
          }
          break;
        case PrimitiveClass::kFloor:
          EXPECT_EQ(h[1], n) << what << ": the floor is steppable";
          break;
      }
    }
    EXPECT_GE(seen, 4) << primitive_name(c) << ": too few samples in view to test the policy";
  }
}

TEST(StepGenerator, HandPickedPolicyCases) {
  auto round = [](sim::Shape s, double r, double z, double length = 0.0) {
    sim::WorldGeom g;
    g.shape = s;
    g.radius = r;
    g.length = length;
    g.size = Eigen::Vector3d(2 * r, 2 * r, s == sim::Shape::kSphere ? 2 * r : length);
    g.pos = Eigen::Vector3d(0.7, 0, z);
    if (s != sim::Shape::kSphere) g.rpy = Eigen::Vector3d(0, M_PI / 2, M_PI / 2);
    return g;
  };
  // A 3 cm pole lying on the floor: passable; a 12 cm pipe: top 0.24 m, non-passable.
  auto h = object_labels(round(sim::Shape::kCylinder, 0.03, 0.03, 1.0));
  EXPECT_GT(h[2], 20u);
  EXPECT_EQ(h[1] + h[3], 0u);
  h = object_labels(round(sim::Shape::kCylinder, 0.12, 0.12, 1.0));
  EXPECT_GT(h[3], 20u);
  EXPECT_EQ(h[1] + h[2], 0u);
  // A semisphere of 0.14 m passable, of 0.3 m not.
  h = object_labels(round(sim::Shape::kSphere, 0.14, 0.0));
  EXPECT_EQ(h[1] + h[3], 0u);
  h = object_labels(round(sim::Shape::kSphere, 0.3, 0.0));
  EXPECT_EQ(h[1] + h[2], 0u);
  // Clutter: the 0.3 m semisphere with a 0.2 m box hidden inside it still rises 0.3 m over the
  // floor beside it (the terrain under its centre, the box top, would make it passable).
  sim::WorldGeom inner;
  inner.shape = sim::Shape::kBox;
  inner.size = Eigen::Vector3d(0.2, 0.2, 0.2);
  inner.pos = Eigen::Vector3d(0.7, 0, 0.1);
  h = object_labels({inner, round(sim::Shape::kSphere, 0.3, 0.0)});
  EXPECT_GT(h[3], 20u);
  EXPECT_EQ(h[1] + h[2], 0u);
  // A 5 cm ball on a wide 0.17 m box: 0.10 m over the box top around it, passable; the box's
  // 0.17 m sides are not.
  sim::WorldGeom table = inner;
  table.size = Eigen::Vector3d(0.8, 0.8, 0.17);
  table.pos = Eigen::Vector3d(0.9, 0, 0.085);
  sim::WorldGeom ball = round(sim::Shape::kSphere, 0.05, 0.22);
  ball.pos.x() = 0.65;
  h = object_labels({table, ball});
  EXPECT_GT(h[2], 20u) << "the ball";
  EXPECT_GT(h[3], 20u) << "the box sides";
  // Stairs of 7 cm rises, 0.28 m at the top: every riser is a 7 cm step, passable, however high
  // it stands (a probe off a riser's end once read the floor beside the stair).
  std::vector<sim::WorldGeom> stairs;
  for (int i = 0; i < 4; ++i) {
    sim::WorldGeom step = inner;
    step.size = Eigen::Vector3d(0.25, 3.0, 0.07 * (i + 1));
    const double d = 0.6 + 0.25 * i, yaw = 0.3;  // yawed: the rounding at the ends is not exact
    step.pos = Eigen::Vector3d(d * std::cos(yaw), d * std::sin(yaw), step.size.z() / 2);
    step.rpy = Eigen::Vector3d(0, 0, yaw);
    stairs.push_back(step);
  }
  h = object_labels(stairs);
  EXPECT_GT(h[2], 200u) << "risers";
  EXPECT_EQ(h[3], 0u) << "risers";
}

TEST(StepGenerator, CorruptionVoidsAreUnknownAndInteriorsUntouched) {
  const robot::RobotDescription& robot = robot_go2();
  const sim::World w = make_scene(3, 0);
  sim::DepthNoise off;
  off.enabled = false;
  SceneRenderer r(robot, w, off, 1);
  sim::Rng rng(5, 1);
  const auto path = camera_path(robot, w, rng, 1);
  auto d = std::make_unique<msg::DepthImage>();
  auto l = std::make_unique<msg::LabelImage>();
  r.render(path[0], *d, *l);
  auto d0 = std::make_unique<msg::DepthImage>(*d);
  CorruptionOptions opt;
  opt.voids_max = 6;
  std::size_t changed = 0, voided = 0;
  for (int k = 0; k < 3; ++k) {
    *d = *d0;
    r.render(path[0], *d, *l);
    sim::Rng crng(11 + static_cast<std::uint64_t>(k), 2);
    corrupt(*d, *l, crng, opt);
    for (std::size_t i = 0; i < static_cast<std::size_t>(d->width * d->height); ++i) {
      if (!(d->depth[i] == d->depth[i])) {
        EXPECT_EQ(l->label[i], 0);
        voided += (d0->depth[i] == d0->depth[i]) ? 1u : 0u;
      } else if (d->depth[i] != d0->depth[i]) {
        ++changed;
      }
    }
  }
  EXPECT_GT(voided, 0u);
  EXPECT_GT(changed, 0u);
  // Boundary corruption stays near boundaries: most of the frame is untouched.
  EXPECT_LT(changed, static_cast<std::size_t>(3 * d->width * d->height / 2));
}

TEST(StepGenerator, LayoutsAndIndoorScenesOccur) {
  std::set<int> layouts;
  int indoor = 0, pits = 0;
  for (int i = 0; i < 60; ++i) {
    SceneInfo info;
    const sim::World w = make_scene(1, i, &info);
    layouts.insert(static_cast<int>(info.layout));
    indoor += info.indoor ? 1 : 0;
    pits += w.ground.role == sim::Role::kHazard ? 1 : 0;
    EXPECT_FALSE(w.geoms.empty()) << "scene " << i;
  }
  EXPECT_EQ(layouts.size(), 5u);
  EXPECT_GT(indoor, 3);
  EXPECT_GT(pits, 3);
}

}  // namespace
}  // namespace quadpips::perception::stepp
