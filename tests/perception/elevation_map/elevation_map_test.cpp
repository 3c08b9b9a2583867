// perception/elevation_map: the EM-MPC baseline. Height fusion against hand-computed Kalman
// updates, the robot-centric shift, inpainting and median filtering, plane segmentation of a step,
// allocation-free updates, configuration.
#include "perception/elevation_map/elevation_map.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <string>

#include "common/config/config.hpp"
#include "common/testing/alloc_counter.hpp"
#include "tests/perception/regions/scenes.hpp"
#include "common/testing/source_tree.hpp"

namespace quadpips::perception {
namespace {

namespace tt = quadpips::testing::terrain;

std::string source_dir() { return ::quadpips::testing::source_dir(); }

// A camera looking straight down from (x, y, z) with a width x 1 image (fx = fy = 1, principal
// point at pixel 0): pixel 0 looks along world -z, pixel u is offset (u / fx) towards world -y.
std::unique_ptr<msg::DepthImage> down_frame(double x, double y, double z, int width = 1) {
  auto d = std::make_unique<msg::DepthImage>();
  d->width = width;
  d->height = 1;
  d->fx = d->fy = 1.0f;
  d->cx = d->cy = 0.0f;
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(0, -1, 0);
  R.col(1) = Eigen::Vector3d(-1, 0, 0);
  R.col(2) = Eigen::Vector3d(0, 0, -1);
  const Eigen::Quaterniond q(R);
  d->world_T_camera.rotation = {q.w(), q.x(), q.y(), q.z()};
  d->world_T_camera.translation = {x, y, z};
  for (auto& v : d->depth) v = std::numeric_limits<float>::quiet_NaN();
  return d;
}

double sigma(const ElevationMapConfig& c, double d) { return c.noise_a * d * d + c.noise_b; }

TEST(ElevationMap, FusesConsistentHeightsByVariance) {
  ElevationMapConfig cfg;
  cfg.pixel_stride = 1;
  ElevationMap map(cfg);
  auto f = down_frame(0.02, 0.02, 1.0);
  f->depth[0] = 1.0f;  // z = 0
  map.update(*f);
  int i = 0, j = 0;
  ASSERT_TRUE(map.cell_of(0.02, 0.02, i, j));
  const std::size_t c = static_cast<std::size_t>(j * map.size() + i);
  const double v1 = std::pow(sigma(cfg, 1.0), 2);
  EXPECT_NEAR(map.height()[c], 0.0, 1e-6);
  EXPECT_NEAR(map.variance()[c], v1, 1e-9);
  // A second, consistent measurement (0.94 sigma away) fuses: variance-weighted mean.
  f->depth[0] = 1.002f;
  map.update(*f);
  const double z2 = 1.0 - static_cast<double>(1.002f), v2 = std::pow(sigma(cfg, static_cast<double>(1.002f)), 2);
  EXPECT_NEAR(map.height()[c], (v2 * 0.0 + v1 * z2) / (v1 + v2), 2e-6);
  EXPECT_NEAR(map.variance()[c], v1 * v2 / (v1 + v2), 1e-9);
  // A much lower measurement from a later frame leaves the height, loosens the variance.
  const float h = map.height()[c];
  const float var = map.variance()[c];
  f->depth[0] = 1.10f;
  map.update(*f);
  EXPECT_EQ(map.height()[c], h);
  EXPECT_NEAR(map.variance()[c], static_cast<double>(var) + cfg.multi_height_variance, 1e-9);
}

TEST(ElevationMap, WithinOneFrameTheHigherSurfaceWins) {
  ElevationMapConfig cfg;
  cfg.pixel_stride = 1;
  ElevationMap map(cfg);
  // Two pixels 0.01 m apart in world y (u = 0, 1 with fx = 100 at 1 m), the same cell.
  auto f = down_frame(0.02, 0.015, 1.0, 2);
  f->fx = f->fy = 100.0f;
  f->depth[0] = 1.0f;   // z = 0
  f->depth[1] = 0.9f;   // z = 0.1, a higher surface
  map.update(*f);
  int i = 0, j = 0;
  ASSERT_TRUE(map.cell_of(0.02, 0.01, i, j));
  EXPECT_NEAR(map.height()[static_cast<std::size_t>(j * map.size() + i)], 0.1, 1e-6);
}

TEST(ElevationMap, FollowsTheCameraInWholeCells) {
  ElevationMapConfig cfg;
  cfg.pixel_stride = 1;
  ElevationMap map(cfg);
  auto f = down_frame(0.02, 0.02, 1.0);
  f->depth[0] = 0.8f;  // z = 0.2 at (0.02, 0.02)
  map.update(*f);
  // Move 0.4 m (10 cells) along x with an empty frame: the cell keeps its world place.
  auto g = down_frame(0.42, 0.02, 1.0);
  map.update(*g);
  int i = 0, j = 0;
  ASSERT_TRUE(map.cell_of(0.02, 0.02, i, j));
  EXPECT_NEAR(map.height()[static_cast<std::size_t>(j * map.size() + i)], 0.2, 1e-6);
  EXPECT_NEAR(map.cell_x(i), 0.02, 1e-9);
  EXPECT_EQ(map.known_cells(), 1u);
  // Far enough that the cell leaves the map: forgotten.
  auto h = down_frame(5.0, 0.02, 1.0);
  map.update(*h);
  EXPECT_EQ(map.known_cells(), 0u);
}

// The approach frames of the Go2 camera over a scene, fused (320 x 240 at stride 1, i.e. the
// 640 x 480 stream at the default stride 2).
void fuse(const tt::Scene& scene, const math::Pose& base, ElevationMap& map, double length = 1.5) {
  auto depth = std::make_unique<msg::DepthImage>();
  for (const auto& b : tt::approach(scene, base, length, 0.1)) {
    tt::render_depth(scene, tt::go2_camera(b), tt::Camera{}.scaled(2), *depth);
    map.update(*depth);
  }
}

TEST(ElevationMap, FlatGroundIsExact) {
  tt::Scene scene;
  scene.add_box(Eigen::Vector3d(0, 0, -0.05), Eigen::Vector3d(5, 5, 0.05));
  scene.build();
  ElevationMapConfig cfg;
  cfg.pixel_stride = 1;
  ElevationMap map(cfg);
  fuse(scene, tt::base_at(scene, 0, 0, 0), map);
  EXPECT_GT(map.known_cells(), 1000u);
  const std::size_t n = static_cast<std::size_t>(map.size() * map.size());
  for (std::size_t c = 0; c < n; ++c) {
    if (std::isfinite(map.height()[c])) {
      EXPECT_NEAR(map.height()[c], 0.0, 1e-5);
    }
  }
}

TEST(EMPlanes, InpaintsHolesAndMediansSpikes) {
  tt::Scene scene;
  scene.add_box(Eigen::Vector3d(0, 0, -0.05), Eigen::Vector3d(5, 5, 0.05));
  scene.build();
  ElevationMapConfig cfg;
  cfg.pixel_stride = 1;
  ElevationMap map(cfg);
  auto depth = std::make_unique<msg::DepthImage>();
  const math::Pose cam = tt::go2_camera(tt::base_at(scene, 0, 0, 0));
  const tt::Camera k = tt::Camera{}.scaled(2);
  tt::render_depth(scene, cam, k, *depth);
  const Eigen::Matrix3d R = cam.rotation.toRotationMatrix();
  auto ray = [&](int u, int v) { return Eigen::Vector3d(R * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0)); };
  // A hole: a block of invalid pixels around the optical centre; a spike: one pixel 6 cm high.
  for (int v = 90; v < 150; ++v) {
    for (int u = 130; u < 190; ++u) depth->depth[static_cast<std::size_t>(v * depth->width + u)] = NAN;
  }
  const std::size_t spike = static_cast<std::size_t>(60 * depth->width + 160);
  depth->depth[spike] -= static_cast<float>(0.06 / -ray(160, 60).z());
  map.update(*depth);
  EMPlaneSegmenter seg(EMPlanesConfig{});
  auto out = std::make_unique<msg::PlanarRegions>();
  seg.segment(map, *out);
  // Centre of the hole: the ray through (160, 120) meets the floor there.
  const Eigen::Vector3d r = ray(160, 120);
  const Eigen::Vector3d hole = cam.translation + r * (-cam.translation.z() / r.z());
  int i = 0, j = 0;
  ASSERT_TRUE(map.cell_of(hole.x(), hole.y(), i, j));
  const std::size_t c = static_cast<std::size_t>(j * map.size() + i);
  EXPECT_FALSE(std::isfinite(map.height()[c]));
  EXPECT_NEAR(seg.filtered()[c], 0.0, 1e-4);
  EXPECT_GT(seg.stats().inpainted, 0u);
  // The spike's cell is high in the map, flat after the median.
  std::size_t high = 0, high_after = 0;
  const std::size_t n = static_cast<std::size_t>(map.size() * map.size());
  for (std::size_t q = 0; q < n; ++q) {
    high += map.height()[q] > 0.01f ? 1u : 0u;
    high_after += seg.filtered()[q] > 0.01f ? 1u : 0u;
  }
  EXPECT_EQ(high, 1u);
  EXPECT_EQ(high_after, 0u);
}

TEST(EMPlanes, SegmentsAStepIntoTwoPlanes) {
  tt::Scene scene;
  scene.add_box(Eigen::Vector3d(0, 0, -0.05), Eigen::Vector3d(5, 5, 0.05), 0, 0, msg::Steppability::kSteppable, "ground");
  scene.add_box(Eigen::Vector3d(1.3, 0, 0.06), Eigen::Vector3d(0.5, 1.0, 0.06), 0, 0, msg::Steppability::kSteppable, "box");
  scene.build();
  ElevationMapConfig cfg;
  cfg.pixel_stride = 1;
  ElevationMap map(cfg);
  const math::Pose base = tt::base_at(scene, 0.2, 0, 0);
  fuse(scene, base, map);
  EMPlaneSegmenter seg(EMPlanesConfig{});
  auto out = std::make_unique<msg::PlanarRegions>();
  seg.segment(map, *out);
  ASSERT_GT(out->count, 2u);
  bool low = false, high = false;
  double area = 0, level_area = 0;
  for (std::size_t k = 0; k < out->count; ++k) {
    const msg::PlanarRegion& r = out->regions[k];
    // Mostly level; inpainting the occluded strip behind the box makes a slope of its own.
    area += r.area;
    level_area += r.normal[2] > std::cos(5.0 * M_PI / 180.0) ? r.area : 0.0;
    EXPECT_LE(r.n_vertices, 8u);  // octagons
    const double z = r.world_T_region.translation[2];
    low = low || std::fabs(z) < 0.005;
    high = high || std::fabs(z - 0.12) < 0.005;
    // Convex and counter-clockwise.
    for (std::size_t q = 0; q < r.n_vertices; ++q) {
      const auto& a = r.boundary[q];
      const auto& b = r.boundary[(q + 1) % r.n_vertices];
      const auto& cc = r.boundary[(q + 2) % r.n_vertices];
      EXPECT_GT((b[0] - a[0]) * (cc[1] - a[1]) - (b[1] - a[1]) * (cc[0] - a[0]), 0.0);
    }
  }
  EXPECT_TRUE(low);
  EXPECT_TRUE(high);
  EXPECT_GT(level_area, 0.8 * area);
  // Against the scene: the regions near the robot lie on the floor or the box top.
  const tt::Quality q = tt::evaluate(scene, *out, base, {}, tt::EvalOptions{});
  EXPECT_GT(q.scored, 0u);
  EXPECT_GE(q.purity, 0.9);
}

TEST(ElevationMapRealTime, UpdateAndSegmentAllocateNothing) {
  const tt::Scene scene = tt::stairs();
  ElevationMap map(ElevationMapConfig{});
  EMPlaneSegmenter seg(EMPlanesConfig{});
  auto depth = std::make_unique<msg::DepthImage>();
  auto out = std::make_unique<msg::PlanarRegions>();
  tt::render_depth(scene, tt::go2_camera(tt::base_at(scene, 0.0, 0, 0)), tt::Camera{}, *depth);
  quadpips::testing::AllocationCounter count;
  for (int k = 0; k < 3; ++k) {
    depth->world_T_camera.translation[0] += 0.05;  // the map shifts
    map.update(*depth);
    seg.segment(map, *out);
  }
  EXPECT_EQ(count.count(), 0u);
  EXPECT_GT(out->count, 0u);
}

TEST(ElevationMapConfig, ReadsTheRegionsFileAndRejectsBadKeys) {
  const ElevationMapSettings s = load_elevation_map_settings(source_dir() + "/config/regions.yaml");
  EXPECT_DOUBLE_EQ(s.map.resolution, ElevationMapConfig{}.resolution);
  EXPECT_EQ(s.map.size, ElevationMapConfig{}.size);
  EXPECT_EQ(s.map.pixel_stride, ElevationMapConfig{}.pixel_stride);
  EXPECT_EQ(s.planes.median, EMPlanesConfig{}.median);
  EXPECT_DOUBLE_EQ(s.planes.max_rms, EMPlanesConfig{}.max_rms);
  EXPECT_DOUBLE_EQ(s.planes.ransac_distance, EMPlanesConfig{}.ransac_distance);
  EXPECT_EQ(s.planes.inpaint_layers, EMPlanesConfig{}.inpaint_layers);
  auto planes = [](const std::string& text) {
    return em_planes_config_from_yaml(config::Node::load_string(text, "e.yaml").at("em_planes"));
  };
  EXPECT_EQ(planes("em_planes:\n  median: 5\n").median, 5);
  EXPECT_THROW(planes("em_planes:\n  median: 4\n"), config::ConfigError);   // even
  EXPECT_THROW(planes("em_planes:\n  medain: 3\n"), config::ConfigError);   // unknown
  auto map_cfg = [](const std::string& text) {
    return elevation_map_config_from_yaml(config::Node::load_string(text, "e.yaml").at("elevation_map"));
  };
  EXPECT_THROW(map_cfg("elevation_map:\n  min_range: 2.0\n  max_range: 1.0\n"), config::ConfigError);
  try {
    map_cfg("elevation_map:\n  resolution: 2.0\n");
    FAIL();
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("resolution"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace quadpips::perception
