// perception/superpixels: health check, default-ground fill, sparse SLIC with RANSAC refits,
// segments, warm start, allocation-free updates, configuration (paper Sec. IV-D).
#include "perception/superpixels/superpixels.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <memory>
#include <random>
#include <set>
#include <string>

#include "common/config/config.hpp"
#include "common/testing/alloc_counter.hpp"
#include "perception/regions/regions.hpp"
#include "tests/perception/regions/scenes.hpp"
#include "common/testing/source_tree.hpp"

namespace quadpips::perception {
namespace {

namespace tt = quadpips::testing::terrain;
using msg::EgocanFloorImage;
namespace ff = msg::floor_flags;

constexpr int kW = 256;
const double kF = (60.0 * M_PI / 180.0) * kW / 4.0;

std::string source_dir() { return ::quadpips::testing::source_dir(); }

// An empty image in E = identity (camera at the origin), nothing observed.
std::unique_ptr<EgocanFloorImage> blank(double cam_z = 0.337) {
  auto f = std::make_unique<EgocanFloorImage>();
  f->size = kW;
  f->f_low = kF;
  // E: x right (-y world), y down (-z world), z forward (+x world); camera at height cam_z.
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(0, -1, 0);
  R.col(1) = Eigen::Vector3d(0, 0, -1);
  R.col(2) = Eigen::Vector3d(1, 0, 0);
  const Eigen::Quaterniond q(R);
  f->world_T_egocan.rotation = {q.w(), q.x(), q.y(), q.z()};
  f->world_T_egocan.translation = {0, 0, cam_z};
  return f;
}

void set_point(EgocanFloorImage& f, int u, int v, float abs_y, const Eigen::Vector3f& n,
               msg::Steppability label = msg::Steppability::kSteppable) {
  const auto i = static_cast<std::size_t>(v * kW + u);
  f.abs_y[i] = abs_y;
  f.normal[i] = {n.x(), n.y(), n.z()};
  f.label[i] = static_cast<std::uint8_t>(label);
  f.flags[i] = ff::kObserved | ff::kValid;
}

// Every pixel a measured point of the horizontal floor |y| = depth.
std::unique_ptr<EgocanFloorImage> flat_floor(float depth = 0.337f) {
  auto f = blank();
  for (int v = 0; v < kW; ++v) {
    for (int u = 0; u < kW; ++u) set_point(*f, u, v, depth, Eigen::Vector3f(0, -1, 0));
  }
  return f;
}

TEST(SuperpixelsHealthCheck, KeepsOnlyValidUprightSteppablePoints) {
  auto f = blank();
  const Eigen::Vector3f up(0, -1, 0);
  const Eigen::Vector3f tilted = Eigen::Vector3f(0.7f, -0.714f, 0).normalized();  // n . up = 0.714
  set_point(*f, 10, 10, 0.3f, up);                                  // kept
  set_point(*f, 11, 10, 0.3f, tilted);                              // unstable at 0.9, kept at 0.5
  set_point(*f, 12, 10, 0.3f, up, msg::Steppability::kPassable);    // label
  set_point(*f, 13, 10, 0.3f, up, msg::Steppability::kUnknown);     // label (unless accepted)
  set_point(*f, 14, 10, 1.3f, up);                                  // deeper than max_abs_y
  set_point(*f, 15, 10, 0.3f, Eigen::Vector3f(NAN, NAN, NAN));      // no normal
  f->flags[static_cast<std::size_t>(10 * kW + 16)] = ff::kObserved;  // observed, empty

  SuperpixelsConfig cfg;
  cfg.default_ground = false;
  Superpixels sp(cfg);
  sp.update(*f);
  const FloorPixel* s = sp.state();
  auto at = [&](int u) { return s[static_cast<std::size_t>(10 * kW + u)]; };
  EXPECT_EQ(at(10), FloorPixel::kMeasured);
  EXPECT_EQ(at(11), FloorPixel::kNoPoint);
  EXPECT_EQ(at(12), FloorPixel::kNoPoint);
  EXPECT_EQ(at(13), FloorPixel::kNoPoint);
  EXPECT_EQ(at(14), FloorPixel::kNoPoint);
  EXPECT_EQ(at(15), FloorPixel::kNoPoint);
  EXPECT_EQ(at(16), FloorPixel::kNoPoint);
  EXPECT_EQ(sp.stats().measured, 1u);
  EXPECT_EQ(sp.stats().rejected_normal, 2u);
  EXPECT_EQ(sp.stats().rejected_label, 2u);
  EXPECT_EQ(sp.stats().rejected_invalid, 2u);
  // The kept point is p = |y| r of its pixel centre.
  const Eigen::Vector3f p = sp.point(static_cast<std::size_t>(10 * kW + 10));
  EXPECT_NEAR(p.x(), 0.3 * (10.5 - 128) / kF, 1e-6);
  EXPECT_NEAR(p.y(), 0.3, 1e-7);
  EXPECT_NEAR(p.z(), 0.3 * (10.5 - 128) / kF, 1e-6);

  cfg.min_normal_up = 0.5f;  // the paper's threshold
  cfg.accept_unknown_label = true;
  Superpixels paper(cfg);
  paper.update(*f);
  EXPECT_EQ(paper.state()[static_cast<std::size_t>(10 * kW + 11)], FloorPixel::kMeasured);
  EXPECT_EQ(paper.state()[static_cast<std::size_t>(10 * kW + 13)], FloorPixel::kMeasured);
  EXPECT_EQ(paper.state()[static_cast<std::size_t>(10 * kW + 12)], FloorPixel::kNoPoint);
}

TEST(SuperpixelsPreprocessing, NeverObservedTakesTheStartFloorObservedRejectedStaysEmpty) {
  auto f = blank(0.40);
  // Left half observed but empty (a pit the camera looked at); right half never observed.
  for (int v = 0; v < kW; ++v) {
    for (int u = 0; u < kW / 2; ++u) f->flags[static_cast<std::size_t>(v * kW + u)] = ff::kObserved;
  }
  SuperpixelsConfig cfg;
  cfg.default_ground_radius = 0.0f;  // the paper: everywhere
  Superpixels sp(cfg);
  sp.set_default_ground(0.05, 0.0, 0.0);  // start floor 0.35 m below the camera
  sp.update(*f);
  for (int v = 0; v < kW; v += 17) {
    for (int u = 0; u < kW; u += 13) {
      const auto i = static_cast<std::size_t>(v * kW + u);
      if (u < kW / 2) {
        EXPECT_EQ(sp.state()[i], FloorPixel::kNoPoint);
      } else {
        ASSERT_EQ(sp.state()[i], FloorPixel::kDefaultGround);
        EXPECT_NEAR(sp.point(i).y(), 0.35, 1e-5);
        EXPECT_NEAR(sp.normal(i).y(), -1.0, 1e-6);
      }
    }
  }
  // The start floor is a world plane: with the camera 0.1 m higher, it lies 0.1 m deeper.
  f->world_T_egocan.translation[2] = 0.50;
  sp.update(*f);
  EXPECT_NEAR(sp.point(static_cast<std::size_t>(100 * kW + 200)).y(), 0.45, 1e-5);
  // Every segment lies on it.
  ASSERT_GT(sp.segment_count(), 50u);
  for (std::size_t k = 0; k < sp.segment_count(); ++k) {
    EXPECT_NEAR(sp.segment(k).p.y(), 0.45, 1e-4);
    EXPECT_EQ(sp.segment(k).measured, 0u);
  }
}

TEST(SuperpixelsPreprocessing, DefaultGroundOnlyNearTheStart) {
  auto f = blank(0.337);
  SuperpixelsConfig cfg;
  cfg.default_ground_radius = 0.3f;
  Superpixels sp(cfg);
  sp.set_default_ground(0.0, 0.0, 0.0);
  sp.update(*f);
  // A pixel straight below (world xy 0) is filled, one at x/|y| = 1.5 (0.5 m away) is not.
  EXPECT_EQ(sp.state()[static_cast<std::size_t>(128 * kW + 128)], FloorPixel::kDefaultGround);
  const int far_u = 128 + static_cast<int>(1.5 * kF);
  EXPECT_EQ(sp.state()[static_cast<std::size_t>(128 * kW + far_u)], FloorPixel::kNoPoint);
}

// The start floor from the start stance (the stack's way): the plane under the feet, over the
// whole stance whatever the camera sees. ANYmal C's camera, 0.6 m up and 0.38 m ahead of the base,
// cannot see its front feet; the Go2-sized default (0.337 m under the camera, 0.5 m around it)
// put a floor 0.26 m above ANYmal's and left its hind feet outside it.
TEST(SuperpixelsPreprocessing, StartFloorFromTheStanceCoversTheFeetAtTheirHeight) {
  msg::BaseState st;
  st.world_T_base.translation = {0.0, 0.0, 0.578};
  const double fx[4] = {0.396, 0.396, -0.396, -0.396}, fy[4] = {0.301, -0.301, 0.301, -0.301};
  for (std::size_t i = 0; i < 4; ++i) st.foot_position[i] = {fx[i], fy[i], 0.03};  // foot centres, r = 0.03
  const StartFloor sf = start_floor(st, 0.03, 0.25);
  EXPECT_NEAR(sf.height, 0.0, 1e-12);
  EXPECT_NEAR(sf.radius, std::hypot(0.396, 0.301) + 0.25, 1e-12);
  EXPECT_EQ(sf.x, 0.0);
  // An egocan 0.6 m up, 0.38 m ahead of the base: the hind feet lie 0.78 m behind it.
  auto f = blank(0.6);
  f->world_T_egocan.translation = {0.38, 0.0, 0.6};
  SuperpixelsConfig cfg;
  Superpixels sp(cfg);
  sp.set_default_ground(sf);
  ASSERT_TRUE(sp.has_default_ground());
  sp.update(*f);
  // World (x, y) -> pixel of the floor image (E: x right, z forward; the camera faces +x).
  auto pixel = [&](double wx, double wy) {
    const double ex = -wy, ez = wx - 0.38, ay = 0.6;
    return static_cast<std::size_t>(static_cast<int>(kF * ez / ay + 128) * kW + static_cast<int>(kF * ex / ay + 128));
  };
  for (std::size_t i = 0; i < 4; ++i) {
    const std::size_t px = pixel(fx[i], fy[i]);
    ASSERT_EQ(sp.state()[px], FloorPixel::kDefaultGround) << "foot " << i;
    EXPECT_NEAR(sp.point(px).y(), 0.6, 1e-4) << "the floor under the feet, not the Go2's 0.337 m";
  }
  EXPECT_EQ(sp.state()[pixel(1.3, 0.0)], FloorPixel::kNoPoint) << "beyond the stance plus the margin";
}

TEST(SuperpixelsSlic, FlatFloorGivesAGridOfKDesClustersOnThePlane) {
  auto f = flat_floor(0.337f);
  SuperpixelsConfig cfg;
  cfg.warm_start = false;
  Superpixels sp(cfg);
  sp.update(*f);
  EXPECT_NEAR(sp.grid_step(), std::sqrt(256.0 * 256.0 / 175.0), 1e-4);
  // round(256 / s)^2 = 13^2 seeds, all of which survive on a full image.
  EXPECT_EQ(sp.stats().seeds, 169u);
  EXPECT_EQ(sp.segment_count(), 169u);
  EXPECT_EQ(sp.stats().dropped_pixels, 0u);
  std::size_t support = 0;
  for (std::size_t k = 0; k < sp.segment_count(); ++k) {
    const SuperpixelCluster& s = sp.segment(k);
    support += s.support;
    EXPECT_NEAR(s.n.y(), -1.0, 1e-5);
    EXPECT_NEAR(s.p.y(), 0.337, 1e-5);
    // Compact: no segment reaches beyond its window (2s x 2s).
    EXPECT_LE(s.u_max - s.u_min, 2 * static_cast<int>(std::lround(sp.grid_step())) + 1);
    EXPECT_LE(s.v_max - s.v_min, 2 * static_cast<int>(std::lround(sp.grid_step())) + 1);
  }
  EXPECT_EQ(support, static_cast<std::size_t>(kW * kW));
}

TEST(SuperpixelsSlic, SmallerFloorImages) {
  // A 128 x 128 floor (the message holds up to 256): the grid scales with the image.
  auto f = blank();
  f->size = 128;
  f->f_low = kF / 2;
  for (int v = 0; v < 128; ++v) {
    for (int u = 0; u < 128; ++u) {
      const auto i = static_cast<std::size_t>(v * 128 + u);
      f->abs_y[i] = 0.3f;
      f->normal[i] = {0.0f, -1.0f, 0.0f};
      f->label[i] = static_cast<std::uint8_t>(msg::Steppability::kSteppable);
      f->flags[i] = ff::kObserved | ff::kValid;
    }
  }
  SuperpixelsConfig cfg;
  cfg.warm_start = false;
  Superpixels sp(cfg);
  sp.update(*f);
  EXPECT_NEAR(sp.grid_step(), 128.0 / std::sqrt(175.0), 1e-4);
  EXPECT_EQ(sp.segment_count(), 169u);
  EXPECT_EQ(sp.stats().dropped_pixels, 0u);
  EXPECT_NEAR(sp.point(static_cast<std::size_t>(5 * 128 + 7)).x(), 0.3 * (7.5 - 64) / (kF / 2), 1e-6);
}

TEST(SuperpixelsSlic, RansacIgnoresOutliers) {
  // 8 % of the pixels 3 to 6 cm off the floor (spikes that still pass the health check).
  auto f = flat_floor(0.30f);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> uni(0.0f, 1.0f);
  for (std::size_t i = 0; i < EgocanFloorImage::kPixels; ++i) {
    if (uni(rng) < 0.08f) f->abs_y[i] = 0.30f - (0.03f + 0.03f * uni(rng));
  }
  SuperpixelsConfig cfg;
  cfg.warm_start = false;
  Superpixels sp(cfg);
  sp.update(*f);
  ASSERT_GT(sp.cluster_count(), 100u);
  // A cluster mostly of floor pixels fits the floor despite the spikes among them: within 1 mm,
  // upright within 0.5 deg. (The spikes themselves may gather in clusters of their own.)
  std::vector<int> floor_px(sp.cluster_count(), 0), all_px(sp.cluster_count(), 0);
  for (std::size_t i = 0; i < EgocanFloorImage::kPixels; ++i) {
    const std::int32_t k = sp.cluster_labels()[i];
    if (k < 0) continue;
    ++all_px[static_cast<std::size_t>(k)];
    floor_px[static_cast<std::size_t>(k)] += f->abs_y[i] == 0.30f ? 1 : 0;
  }
  std::size_t floor_clusters = 0;
  for (std::size_t k = 0; k < sp.cluster_count(); ++k) {
    if (!sp.cluster_active(k) || floor_px[k] * 2 < all_px[k]) continue;
    ++floor_clusters;
    EXPECT_NEAR(sp.cluster(k).p.y(), 0.30, 1e-3) << k;
    EXPECT_GT(-sp.cluster(k).n.y(), std::cos(0.5 * M_PI / 180.0)) << k;
  }
  EXPECT_GT(floor_clusters, 150u);
  for (std::size_t k = 0; k < sp.segment_count(); ++k) EXPECT_NEAR(sp.segment(k).p.y(), 0.30, 1e-3);
  // The spikes are left out of the segments (region_inlier 0.02 m).
  std::size_t spikes_in_segments = 0;
  for (std::size_t i = 0; i < EgocanFloorImage::kPixels; ++i) {
    if (f->abs_y[i] < 0.28f && sp.segment_labels()[i] >= 0) ++spikes_in_segments;
  }
  EXPECT_EQ(spikes_in_segments, 0u);
}

TEST(SuperpixelsSlic, SegmentsNeverStraddleAStepOrAGap) {
  // Stairs scene from the start: every measured pixel's true support surface is known.
  const tt::Scene scene = tt::stairs();
  const math::Pose base = tt::base_at(scene, 0.3, 0.0, 0.2);
  const auto path = tt::approach(scene, base, 1.5, 0.1);
  std::vector<math::Pose> cams;
  for (const auto& b : path) cams.push_back(tt::go2_camera(b));
  auto f = std::make_unique<EgocanFloorImage>();
  tt::render_floor(scene, cams.back(), cams, tt::FloorOptions{}, *f);
  SuperpixelsConfig cfg;
  cfg.warm_start = false;
  Superpixels sp(cfg);
  sp.set_default_ground(0.0, 0.0, 0.0);
  sp.update(*f);
  ASSERT_GT(sp.segment_count(), 100u);
  const math::Pose E = sp.world_T_egocan();
  std::vector<std::set<int>> surfaces(sp.segment_count());
  for (std::size_t i = 0; i < EgocanFloorImage::kPixels; ++i) {
    const std::int16_t s = sp.segment_labels()[i];
    if (s < 0) continue;
    const Eigen::Vector3d q = E * sp.point(i).cast<double>();
    int solid = -1;
    scene.top_height(q.x(), q.y(), &solid);
    surfaces[static_cast<std::size_t>(s)].insert(solid);
  }
  for (std::size_t k = 0; k < surfaces.size(); ++k) EXPECT_EQ(surfaces[k].size(), 1u) << "segment " << k;
}

TEST(SuperpixelsSlic, DeterministicForTheSameInput) {
  auto f = flat_floor(0.33f);
  for (std::size_t i = 0; i < EgocanFloorImage::kPixels; i += 7) f->abs_y[i] += 0.004f;
  SuperpixelsConfig cfg;
  cfg.warm_start = false;
  Superpixels a(cfg), b(cfg);
  a.update(*f);
  b.update(*f);
  b.update(*f);  // history does not matter in cold mode
  ASSERT_EQ(a.segment_count(), b.segment_count());
  for (std::size_t i = 0; i < EgocanFloorImage::kPixels; ++i) {
    ASSERT_EQ(a.segment_labels()[i], b.segment_labels()[i]);
  }
  for (std::size_t k = 0; k < a.segment_count(); ++k) {
    EXPECT_EQ(a.segment(k).n, b.segment(k).n);
    EXPECT_EQ(a.segment(k).p, b.segment(k).p);
  }
}

TEST(SuperpixelsSlic, PixelDistanceTermMakesCompactGridCells) {
  // d_c alone (w_c > 0, the others 0): pixels go to the nearest centre in the image.
  auto f = flat_floor(0.337f);
  SuperpixelsConfig cfg;
  cfg.warm_start = false;
  cfg.w_n = cfg.w_p = cfg.w_w = 0.0f;
  cfg.w_c = 10.0f;
  cfg.n_iter = 1;
  Superpixels sp(cfg);
  sp.update(*f);
  // Pixels went to the nearest seed in the image: every cluster is one grid cell (s x s), give
  // or take the half pixel by which refinement rounds a seed onto a pixel centre.
  const double cell = 256.0 / 13.0;
  ASSERT_EQ(sp.stats().seeds, 169u);
  for (std::size_t k = 0; k < sp.cluster_count(); ++k) {
    ASSERT_TRUE(sp.cluster_active(k));
    EXPECT_NEAR(static_cast<double>(sp.cluster(k).support), cell * cell, 2.0 * cell + 2.0) << k;
  }
  // Each cluster's pixels are within one cell's extent of its centroid.
  const std::int32_t* lab = sp.cluster_labels();
  for (int v = 0; v < kW; ++v) {
    for (int u = 0; u < kW; ++u) {
      const SuperpixelCluster& c = sp.cluster(static_cast<std::size_t>(lab[v * kW + u]));
      EXPECT_LE(std::fabs(u + 0.5 - static_cast<double>(c.u)), 0.5 * cell + 1.0);
      EXPECT_LE(std::fabs(v + 0.5 - static_cast<double>(c.v)), 0.5 * cell + 1.0);
    }
  }
}

TEST(SuperpixelsWarmStart, CarriesClustersAcrossAMove) {
  const tt::Scene scene = tt::sparse_stepping_stones();
  math::Pose base = tt::base_at(scene, 0.3, 0.0, 0.0);
  auto path = tt::approach(scene, base, 1.5, 0.1);
  std::vector<math::Pose> cams;
  for (const auto& b : path) cams.push_back(tt::go2_camera(b));
  auto f0 = std::make_unique<EgocanFloorImage>();
  tt::render_floor(scene, cams.back(), cams, tt::FloorOptions{}, *f0);
  // 4 cm further on.
  base = tt::base_at(scene, 0.34, 0.0, 0.0);
  cams.push_back(tt::go2_camera(base));
  auto f1 = std::make_unique<EgocanFloorImage>();
  tt::render_floor(scene, cams.back(), cams, tt::FloorOptions{}, *f1);

  SuperpixelsConfig cfg;
  cfg.warm_start = true;
  Superpixels sp(cfg);
  sp.set_default_ground(0.0, 0.28, 0.0);
  sp.update(*f0);
  EXPECT_EQ(sp.stats().warm_seeds, 0u);
  const std::size_t first = sp.stats().seeds;
  sp.update(*f1);
  // Most centres carried over (a few leave the image or land on empty pixels).
  EXPECT_GT(sp.stats().warm_seeds, first * 8 / 10);
  // The carried planes still fit: every segment pixel within region_inlier of its plane.
  for (std::size_t i = 0; i < EgocanFloorImage::kPixels; ++i) {
    const std::int16_t s = sp.segment_labels()[i];
    if (s < 0) continue;
    const SuperpixelCluster& g = sp.segment(static_cast<std::size_t>(s));
    EXPECT_LE(std::fabs(g.n.dot(sp.point(i) - g.p)), 0.0201f);
  }
  // reset() forgets it.
  sp.reset();
  sp.update(*f1);
  EXPECT_EQ(sp.stats().warm_seeds, 0u);
}

TEST(SuperpixelsRealTime, UpdatesAllocateNothing) {
  const tt::Scene scene = tt::ramped_stepping_stones();
  const math::Pose base = tt::base_at(scene, 0.7, 0.0, 0.1);
  const auto path = tt::approach(scene, base, 1.0, 0.1);
  std::vector<math::Pose> cams;
  for (const auto& b : path) cams.push_back(tt::go2_camera(b));
  auto f = std::make_unique<EgocanFloorImage>();
  tt::render_floor(scene, cams.back(), cams, tt::FloorOptions{}, *f);
  for (const bool warm : {false, true}) {
    SuperpixelsConfig cfg;
    cfg.warm_start = warm;
    Superpixels sp(cfg);
    ConvexRegions cr(RegionsConfig{});
    auto out = std::make_unique<msg::PlanarRegions>();
    quadpips::testing::AllocationCounter count;
    for (int k = 0; k < 3; ++k) {
      sp.update(*f);
      cr.convexify(sp, *out);
    }
    EXPECT_EQ(count.count(), 0u) << (warm ? "warm" : "cold");
    EXPECT_GT(out->count, 50u);
  }
}

TEST(SuperpixelsConfig, ReadsTheRegionsFileAndRejectsBadKeys) {
  const RegionSettings s = load_region_settings(source_dir() + "/config/regions.yaml");
  const SuperpixelsConfig d;
  EXPECT_EQ(s.superpixels.k_des, d.k_des);
  EXPECT_EQ(s.superpixels.n_iter, d.n_iter);
  EXPECT_FLOAT_EQ(s.superpixels.w_p, d.w_p);
  EXPECT_FLOAT_EQ(s.superpixels.min_normal_up, d.min_normal_up);
  EXPECT_FLOAT_EQ(s.superpixels.ransac_inlier, d.ransac_inlier);
  EXPECT_EQ(s.superpixels.warm_start, d.warm_start);
  EXPECT_FLOAT_EQ(s.regions.inset, RegionsConfig{}.inset);

  auto parse = [](const std::string& text) {
    return superpixels_config_from_yaml(config::Node::load_string(text, "test.yaml").at("superpixels"));
  };
  EXPECT_EQ(parse("superpixels:\n  k_des: 150\n").k_des, 150);
  try {
    parse("superpixels:\n  k_dez: 150\n");
    FAIL() << "unknown key accepted";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("k_dez"), std::string::npos) << e.what();
  }
  try {
    parse("superpixels:\n  min_normal_up: 1.5\n");
    FAIL() << "out of range accepted";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("min_normal_up"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("test.yaml:2"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace quadpips::perception
