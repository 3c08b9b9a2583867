// perception/depth_check: rendered frames of the Go2's camera over flat ground (with the noise
// model, a live stream) pass; each corruption of the list is caught with its reason; the
// shipped settings parse; check() allocates nothing.
#include "perception/depth_check/depth_check.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>

#include "common/testing/alloc_counter.hpp"
#include "common/testing/source_tree.hpp"
#include "tests/perception/normals/depth_scene.hpp"

namespace quadpips::perception {
namespace {

struct Stream {
  quadpips::testing::DepthScene scene;
  quadpips::testing::CameraModel cam;
  quadpips::testing::NoiseModel noise;
  std::unique_ptr<msg::DepthImage> frame = std::make_unique<msg::DepthImage>();
  Stream() {
    scene.add_ground();
    noise.enabled = true;
  }
  // The next live frame: the robot 1 cm further on, fresh sensor noise.
  const msg::DepthImage& next() {
    ++noise.seed;
    const double x = 0.01 * noise.seed;
    quadpips::testing::render_depth(scene, quadpips::testing::go2_world_T_camera(x, 0.0, 0.0), cam, *frame, nullptr, &noise);
    return *frame;
  }
};

TEST(DepthCheck, ALiveStreamPasses) {
  Stream s;
  DepthCheck check(DepthCheckSettings{});
  for (int i = 0; i < 50; ++i) ASSERT_EQ(check.check(s.next()), DepthVerdict::kOk) << "frame " << i;
  EXPECT_GT(check.last_valid_fraction(), 0.5) << "the ground fills most of a Go2 camera's view";
  EXPECT_EQ(check.count(DepthVerdict::kOk), 50u);
}

TEST(DepthCheck, EachCorruptionIsCaughtWithItsReason) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  {  // the fault injection's corrupt_depth: every 7th pixel NaN or -3 m
    Stream s;
    DepthCheck check(DepthCheckSettings{});
    ASSERT_EQ(check.check(s.next()), DepthVerdict::kOk);
    msg::DepthImage& f = *s.frame;
    s.next();
    for (std::size_t i = 0; i < 640u * 480u; i += 7) f.depth[i] = (i / 7) % 2 ? nan : -3.0f;
    EXPECT_EQ(check.check(f), DepthVerdict::kOutOfRange);
  }
  {  // infinities
    Stream s;
    DepthCheck check(DepthCheckSettings{});
    msg::DepthImage& f = *s.frame;
    s.next();
    for (std::size_t i = 0; i < 640u * 480u; i += 13) f.depth[i] = std::numeric_limits<float>::infinity();
    EXPECT_EQ(check.check(f), DepthVerdict::kOutOfRange);
  }
  {  // all NaN
    Stream s;
    DepthCheck check(DepthCheckSettings{});
    msg::DepthImage& f = *s.frame;
    s.next();
    f.depth.fill(nan);
    EXPECT_EQ(check.check(f), DepthVerdict::kTooFewValid);
  }
  {  // a sudden loss: after good frames, 70 % of the pixels gone (a lens half covered)
    Stream s;
    DepthCheck check(DepthCheckSettings{});
    for (int i = 0; i < 10; ++i) ASSERT_EQ(check.check(s.next()), DepthVerdict::kOk);
    s.next();
    msg::DepthImage& f = *s.frame;
    for (std::size_t i = 0; i < 640u * 480u * 8 / 10; ++i) f.depth[i] = nan;
    EXPECT_EQ(check.check(f), DepthVerdict::kSuddenLoss);
  }
  {  // frozen: the same frame again and again
    Stream s;
    DepthCheck check(DepthCheckSettings{});
    const msg::DepthImage& f = s.next();
    for (int i = 0; i < 10; ++i) EXPECT_EQ(check.check(f), DepthVerdict::kOk) << "repeat " << i;
    EXPECT_EQ(check.check(f), DepthVerdict::kFrozen) << "the 10th identical repeat";
    EXPECT_EQ(check.check(s.next()), DepthVerdict::kOk) << "live again";
  }
  {  // a bad header
    Stream s;
    DepthCheck check(DepthCheckSettings{});
    msg::DepthImage& f = *s.frame;
    s.next();
    f.width = 0;
    EXPECT_EQ(check.check(f), DepthVerdict::kBadHeader);
    s.next();
    f.world_T_camera.translation[1] = nan;
    EXPECT_EQ(check.check(f), DepthVerdict::kBadHeader);
  }
}

TEST(DepthCheck, ShippedSettingsParseAndBadKeysAreNamed) {
  const config::Node root = config::Node::load_file(quadpips::testing::source_path("config/perception.yaml"));
  const DepthCheckSettings s = depth_check_settings_from_yaml(root.at("depth_check"));
  EXPECT_EQ(s.stride, 7u);
  EXPECT_EQ(s.frozen_frames, 10u);
  try {
    (void)depth_check_settings_from_yaml(config::Node::load_string("min_valid_fraction: 2\n", "inline.yaml"));
    FAIL() << "accepted 2";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("min_valid_fraction"), std::string::npos) << e.what();
  }
  try {  // the valid range is the camera's (robot YAML): a key here would be silently overridden
    (void)depth_check_settings_from_yaml(config::Node::load_string("max_range: 5\n", "inline.yaml"));
    FAIL() << "accepted max_range";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("max_range"), std::string::npos) << e.what();
  }
}

TEST(DepthCheck, CheckDoesNotAllocate) {
  Stream s;
  DepthCheck check(DepthCheckSettings{});
  s.next();
  quadpips::testing::AllocationCounter c;
  for (int i = 0; i < 20; ++i) (void)check.check(*s.frame);
  EXPECT_EQ(c.count(), 0u);
}

}  // namespace
}  // namespace quadpips::perception
