// An egocan behaviour the simulator's frames called for (the regions' simulator test): a fresher
// point without a normal keeps the normal its pixel had for the same surface. The floor's last
// look at any point is the camera image's bottom rows, where the normal window leaves the image
// (NaN normals); before, every floor point behind the robot lost its normal there and the
// superpixels' health check dropped it.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include "perception/egocan/egocan.hpp"
#include "tests/perception/normals/depth_scene.hpp"

namespace quadpips::perception {
namespace {

struct FloorCount {
  std::size_t valid = 0, with_normal = 0;
  double max_abs_y_error = 0;
};

FloorCount count(const msg::EgocanFloorImage& img, double true_abs_y) {
  FloorCount c;
  for (std::size_t i = 0; i < static_cast<std::size_t>(img.size * img.size); ++i) {
    if (!(img.flags[i] & msg::floor_flags::kValid)) continue;
    ++c.valid;
    c.with_normal += img.normal[i][0] == img.normal[i][0] ? 1u : 0u;
    c.max_abs_y_error = std::max(c.max_abs_y_error, std::fabs(static_cast<double>(img.abs_y[i]) - true_abs_y));
  }
  return c;
}

TEST(EgocanFixes, FresherPointWithoutNormalKeepsTheSameSurfacesNormal) {
  testing::DepthScene ground;
  ground.add_ground(0.0);
  testing::DepthScene raised;  // the floor 5 cm higher: another surface for the same pixels
  raised.add_ground(0.05);
  const math::Pose cam = testing::go2_world_T_camera(0.0, 0.0, 0.0);
  auto depth = std::make_unique<msg::DepthImage>();
  auto normals = std::make_unique<NormalImage>();
  auto none = std::make_unique<NormalImage>();
  auto img = std::make_unique<msg::EgocanFloorImage>();
  NormalEstimator est(NormalsConfig{});
  testing::render_depth(ground, cam, testing::CameraModel{}, *depth);
  est.compute(*depth, *normals);
  none->width = normals->width;
  none->height = normals->height;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (auto& n : none->n) n = {nan, nan, nan};

  LeggedEgocan ego(EgocanConfig{});
  ego.insert(*depth, normals.get(), nullptr, cam);
  ego.publish_floor(*img);
  const FloorCount first = count(*img, cam.translation.z());
  ASSERT_GT(first.with_normal, 10000u);
  // The same surface again, without normals: every normal stays.
  ego.insert(*depth, none.get(), nullptr, cam);
  ego.publish_floor(*img);
  const FloorCount again = count(*img, cam.translation.z());
  EXPECT_EQ(again.valid, first.valid);
  EXPECT_EQ(again.with_normal, first.with_normal);
  // Another surface (|y| 15 % less) without normals: its points carry none.
  testing::render_depth(raised, cam, testing::CameraModel{}, *depth);
  ego.insert(*depth, none.get(), nullptr, cam);
  ego.publish_floor(*img);
  const FloorCount other = count(*img, cam.translation.z() - 0.05);
  EXPECT_GT(other.valid, 10000u);
  EXPECT_LT(other.with_normal, other.valid / 50);  // at most stray pixels
}

}  // namespace
}  // namespace quadpips::perception
