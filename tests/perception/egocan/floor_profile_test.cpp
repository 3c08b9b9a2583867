// The terrain under a swing from the egocan floor image (perception/egocan/floor_profile): on a
// rendered scene (ground and a barrier across the way) the highest point between two footholds
// is the barrier's top where the line crosses it and the ground beside it; stray pixels, walls
// above max_rise and an empty image; the settings' errors; no allocation.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>

#include "common/config/config.hpp"
#include "common/msg/pose.hpp"
#include "common/testing/alloc_counter.hpp"
#include "perception/egocan/egocan.hpp"
#include "perception/egocan/floor_profile.hpp"
#include "tests/perception/normals/depth_scene.hpp"

namespace quadpips::perception {
namespace {

constexpr double kR = 0.022;       // a Go2 foot's radius: the queries take foot centres
constexpr double kTop = 0.08;      // the barrier's top (m)
constexpr double kTol = 0.012;     // a floor pixel's quantisation at these depths, plus the top edge

// Ground and a barrier 4 cm deep, 30 cm wide across x = 0.55 m, as the Go2 camera sees them from
// the origin (its floor cap holds the ground from x = 0.36 m to 0.86 m and the barrier's top),
// published as the floor message.
struct BarrierFloor {
  std::unique_ptr<msg::EgocanFloorImage> img = std::make_unique<msg::EgocanFloorImage>();
  BarrierFloor() {
    testing::DepthScene s;
    s.add_ground(0.0);
    s.add_box(math::Pose{math::Quat::Identity(), Eigen::Vector3d(0.55, 0.0, 0.5 * kTop)},
              Eigen::Vector3d(0.02, 0.15, 0.5 * kTop));
    const math::Pose cam = testing::go2_world_T_camera(0, 0, 0);
    auto depth = std::make_unique<msg::DepthImage>();
    testing::render_depth(s, cam, testing::CameraModel{}, *depth);
    LeggedEgocan ego(EgocanConfig{});
    ego.insert(*depth, nullptr, nullptr, cam);
    ego.publish_floor(*img);
  }
};

Eigen::Vector3d foot(double x, double y) { return {x, y, kR}; }

TEST(FloorProfile, HighestPointIsTheBarrierWhereTheSwingCrossesIt) {
  const BarrierFloor f;
  const FloorProfileSettings s;
  EXPECT_NEAR(highest_floor_between(*f.img, foot(0.42, 0.0), foot(0.68, 0.0), s), kTop, kTol);
  // Crossing it at an angle, and backwards.
  EXPECT_NEAR(highest_floor_between(*f.img, foot(0.68, 0.1), foot(0.42, -0.05), s), kTop, kTol);
  // Beside it (the corridor clears its end at y = 0.15), and short of it: the ground.
  EXPECT_NEAR(highest_floor_between(*f.img, foot(0.42, 0.28), foot(0.68, 0.28), s), 0.0, kTol);
  EXPECT_NEAR(highest_floor_between(*f.img, foot(0.38, 0.0), foot(0.45, 0.0), s), 0.0, kTol);
  // Touching down 3 cm short of it: within a corridor of the touchdown, but past the swing's end
  // (as the next stair's riser just past a tread's touchdown).
  EXPECT_NEAR(highest_floor_between(*f.img, foot(0.40, 0.0), foot(0.50, 0.0), s), 0.0, kTol);
  // A wider corridor reaches the barrier from beside it.
  FloorProfileSettings wide = s;
  wide.corridor = 0.15;
  EXPECT_NEAR(highest_floor_between(*f.img, foot(0.42, 0.28), foot(0.68, 0.28), wide), kTop, kTol);
}

TEST(FloorProfile, StrayPixelsAndWallsDoNotLiftTheSwing) {
  BarrierFloor f;
  const FloorProfileSettings s;  // min_points 3
  // Two stray pixels: points 10 cm over the ground short of the barrier.
  const math::Pose E_T_world = msg::to_pose(f.img->world_T_egocan).inverse();
  const int S = f.img->size;
  for (const double x : {0.40, 0.42}) {
    const Eigen::Vector3d pe = E_T_world * Eigen::Vector3d(x, 0.0, 0.1);
    const int u = static_cast<int>(f.img->f_low * pe.x() / pe.y() + 0.5 * S);
    const int v = static_cast<int>(f.img->f_low * pe.z() / pe.y() + 0.5 * S);
    const auto i = static_cast<std::size_t>(v) * static_cast<std::size_t>(S) + static_cast<std::size_t>(u);
    ASSERT_TRUE(f.img->flags[i] & msg::floor_flags::kValid);
    f.img->abs_y[i] = static_cast<float>(pe.y());
  }
  EXPECT_NEAR(highest_floor_between(*f.img, foot(0.38, 0.0), foot(0.45, 0.0), s), 0.0, kTol);
  FloorProfileSettings one = s;
  one.min_points = 1;
  EXPECT_NEAR(highest_floor_between(*f.img, foot(0.38, 0.0), foot(0.45, 0.0), one), 0.1, 1e-3);
  // Above max_rise (over the higher foot centre) the barrier is a wall: its top is ignored.
  FloorProfileSettings low = s;
  low.max_rise = 0.03;
  const double below = highest_floor_between(*f.img, foot(0.42, 0.0), foot(0.68, 0.0), low);
  EXPECT_LE(below, kR + low.max_rise);
  EXPECT_LT(below, kTop - 0.02);
}

TEST(FloorProfile, EmptyOrMissingImageIsUnknown) {
  auto img = std::make_unique<msg::EgocanFloorImage>();
  const FloorProfileSettings s;
  EXPECT_EQ(highest_floor_between(*img, foot(0.1, 0), foot(0.4, 0), s), -std::numeric_limits<double>::infinity());
  const BarrierFloor f;
  // Far outside the cap.
  EXPECT_EQ(highest_floor_between(*f.img, foot(20.0, 0), foot(20.3, 0), s), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(highest_floor_between(*f.img, foot(NAN, 0), foot(0.3, 0), s), -std::numeric_limits<double>::infinity());
}

TEST(FloorProfile, QueryDoesNotAllocate) {
  const BarrierFloor f;
  const FloorProfileSettings s;
  testing::AllocationCounter count;
  double z = 0;
  for (int k = 0; k < 100; ++k) z += highest_floor_between(*f.img, foot(0.42, 0.002 * k), foot(0.68, 0.0), s);
  EXPECT_EQ(count.count(), 0u);
  EXPECT_TRUE(std::isfinite(z));
}

TEST(FloorProfile, SettingsFromYamlNameTheBadKey) {
  const auto ok = config::Node::load_string("corridor: 0.05\nmax_rise: 0.25\nmin_points: 2\n", "perception.yaml");
  const FloorProfileSettings s = floor_profile_settings_from_yaml(ok);
  EXPECT_DOUBLE_EQ(s.corridor, 0.05);
  EXPECT_DOUBLE_EQ(s.max_rise, 0.25);
  EXPECT_EQ(s.min_points, 2);
  for (const char* bad : {"corridor: -1\n", "min_points: 9\n", "max_raise: 0.2\n"}) {
    try {
      floor_profile_settings_from_yaml(config::Node::load_string(bad, "perception.yaml"));
      ADD_FAILURE() << bad;
    } catch (const config::ConfigError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("perception.yaml"), std::string::npos) << what;
      EXPECT_NE(what.find(std::string(bad).substr(0, std::string(bad).find(':'))), std::string::npos) << what;
    }
  }
}

}  // namespace
}  // namespace quadpips::perception
