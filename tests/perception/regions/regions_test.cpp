// perception/regions: the convex polygon toolkit against brute-force oracles, convex regions from
// superpixels, and the figures against the exact (analytic) scenes: purity, spanning and
// coverage of the superpixel regions beside the elevation-map baseline's, and warm-start jitter.
#include "perception/regions/regions.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "common/config/config.hpp"
#include "common/msg/region_geometry.hpp"
#include "perception/elevation_map/elevation_map.hpp"
#include "tests/perception/regions/scenes.hpp"
#include "tests/perception/regions/viz.hpp"

namespace quadpips::perception {
namespace {

namespace tt = quadpips::testing::terrain;

double cross2(const Vec2& o, const Vec2& a, const Vec2& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

bool convex_ccw(const msg::PlanarRegion& r) {
  const std::size_t n = r.n_vertices;
  for (std::size_t i = 0; i < n; ++i) {
    const auto& a = r.boundary[i];
    const auto& b = r.boundary[(i + 1) % n];
    const auto& c = r.boundary[(i + 2) % n];
    if (cross2(Vec2(a[0], a[1]), Vec2(b[0], b[1]), Vec2(c[0], c[1])) <= 0) return false;
  }
  return true;
}

// ---------------------------------------------------------------- toolkit

TEST(RegionsToolkit, ConvexHullMatchesBruteForce) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    const std::size_t n = 3 + static_cast<std::size_t>(trial) * 4;
    std::vector<Vec2> pts(n), copy(n), hull(n + 1);
    for (auto& p : pts) p = Vec2(g(rng), 0.3 * g(rng));
    copy = pts;
    const std::size_t h = convex_hull(copy.data(), n, hull.data());
    ASSERT_GE(h, 3u);
    // Every point inside or on the hull; the hull is CCW and convex.
    for (const auto& p : pts) EXPECT_TRUE(point_in_convex(hull.data(), h, p, 1e-12));
    for (std::size_t i = 0; i < h; ++i) EXPECT_GT(cross2(hull[i], hull[(i + 1) % h], hull[(i + 2) % h]), 0.0);
    // Brute force: i -> j is a hull edge iff every other point lies strictly to its left; the
    // hull vertices are those edges' tails.
    std::size_t extreme = 0;
    for (std::size_t i = 0; i < n; ++i) {
      bool tail = false;
      for (std::size_t j = 0; j < n && !tail; ++j) {
        if (j == i) continue;
        bool left = true;
        for (std::size_t k = 0; k < n && left; ++k) left = k == i || k == j || cross2(pts[i], pts[j], pts[k]) > 0;
        tail = left;
      }
      extreme += tail ? 1u : 0u;
    }
    EXPECT_EQ(h, extreme) << "trial " << trial;
  }
}

TEST(RegionsToolkit, ClipAreaCentroidSimplify) {
  // Unit square clipped by x + y <= 1: the lower-left triangle.
  const std::vector<Vec2> sq = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  std::vector<Vec2> out(8);
  const std::size_t n = clip_half_plane(sq.data(), 4, Vec2(1, 1), 1.0, out.data());
  EXPECT_NEAR(polygon_area(out.data(), n), 0.5, 1e-12);
  const Vec2 c = polygon_centroid(out.data(), n);
  EXPECT_NEAR(c.x(), 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(c.y(), 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(polygon_area(sq.data(), 4), 1.0, 1e-12);
  // A 64-gon simplified to 24 vertices stays inside the original (inner approximation) and
  // loses little area.
  std::vector<Vec2> circle(64);
  for (std::size_t i = 0; i < 64; ++i) {
    const double a = 2.0 * M_PI * static_cast<double>(i) / 64.0;
    circle[i] = Vec2(std::cos(a), std::sin(a));
  }
  std::vector<Vec2> simple = circle;
  const std::size_t m = simplify_convex(simple.data(), 64, 24, 0.0);
  EXPECT_EQ(m, 24u);
  for (std::size_t i = 0; i < m; ++i) EXPECT_TRUE(point_in_convex(circle.data(), 64, simple[i], 1e-12));
  EXPECT_GT(polygon_area(simple.data(), m), 0.97 * polygon_area(circle.data(), 64));
}

TEST(RegionsToolkit, WriteRegionFramesThePlane) {
  const Eigen::Vector3d n = Eigen::Vector3d(0.1, -0.2, 1.0).normalized();
  const PlaneBasis b = plane_basis(Eigen::Vector3d(1, 2, 3), n);
  EXPECT_NEAR(b.e1.dot(n), 0.0, 1e-12);
  EXPECT_NEAR(b.e1.dot(n.cross(Eigen::Vector3d::UnitX())), 0.0, 1e-12);  // world x projected
  EXPECT_GT(b.e1.x(), 0.9);
  EXPECT_NEAR(b.e1.cross(b.e2).dot(n), 1.0, 1e-12);
  const std::vector<Vec2> poly = {{0, 0}, {0.4, 0}, {0.4, 0.2}, {0, 0.2}};
  msg::PlanarRegion r;
  ASSERT_TRUE(write_region(b, poly.data(), 4, 7, 99, r));
  EXPECT_EQ(r.id, 7u);
  EXPECT_EQ(r.support, 99u);
  EXPECT_NEAR(r.area, 0.08, 1e-12);
  EXPECT_TRUE(convex_ccw(r));
  // The origin moved to the centroid; the boundary is centred on it.
  const math::Pose T = tt::region_pose(r);
  const Eigen::Vector3d centre = b.origin + 0.2 * b.e1 + 0.1 * b.e2;
  EXPECT_NEAR((T.translation - centre).norm(), 0.0, 1e-12);
  EXPECT_NEAR((T.rotation * Eigen::Vector3d::UnitZ() - n).norm(), 0.0, 1e-12);
  EXPECT_NEAR(r.boundary[0][0], -0.2, 1e-12);
  EXPECT_NEAR(r.boundary[0][1], -0.1, 1e-12);
  // Degenerate polygons are refused.
  EXPECT_FALSE(write_region(b, poly.data(), 2, 0, 0, r));
}

// ---------------------------------------------------------------- regions from superpixels

struct View {
  math::Pose base;
  std::vector<math::Pose> cams;  // the approach; the last is the current camera
};

View view(const tt::Scene& s, double x, double y, double yaw) {
  View v;
  v.base = tt::base_at(s, x, y, yaw);
  for (const auto& b : tt::approach(s, v.base, 1.5, 0.1)) v.cams.push_back(tt::go2_camera(b));
  return v;
}

TEST(ConvexRegions, FlatFloorRegionsTileThePlane) {
  const tt::Scene scene = tt::stairs();
  const View v = view(scene, -1.0, 0.0, 0.0);  // flat ground all around
  auto floor = std::make_unique<msg::EgocanFloorImage>();
  tt::render_floor(scene, v.cams.back(), v.cams, tt::FloorOptions{}, *floor);
  Superpixels sp(SuperpixelsConfig{});
  sp.set_default_ground(0.0, v.cams.back().translation.x(), 0.0);
  sp.update(*floor);
  ConvexRegions cr(RegionsConfig{});
  auto out = std::make_unique<msg::PlanarRegions>();
  cr.convexify(sp, *out);
  ASSERT_EQ(out->count, sp.segment_count());
  double area = 0;
  for (std::size_t k = 0; k < out->count; ++k) {
    const msg::PlanarRegion& r = out->regions[k];
    EXPECT_LE(r.n_vertices, msg::kMaxRegionVertices);
    EXPECT_TRUE(convex_ccw(r)) << k;
    EXPECT_NEAR(r.normal[2], 1.0, 1e-6);
    EXPECT_NEAR(r.world_T_region.translation[2], 0.0, 1e-4);
    EXPECT_EQ(r.label, msg::Steppability::kSteppable);
    area += r.area;
  }
  // The floor image covers a square of side w |y| / f on the floor; the regions tile it up to
  // the half pixel the outer hull edges keep from the image border.
  const double side = 256.0 * 0.337 / floor->f_low;
  EXPECT_NEAR(area, side * side, 0.02 * side * side);
  EXPECT_GT(cr.stats().edges_internal, cr.stats().edges_real);
}

// One isolated 0.15 m stone at x = 0.5 seen from above, nothing else valid, tiled by several
// superpixels: the camera 0.337 m above and behind it, the stone in the middle of the view.
std::unique_ptr<Superpixels> superpixels_of_one_stone() {
  tt::Scene scene;
  scene.add_box(Eigen::Vector3d(0.5, 0.0, -0.5), Eigen::Vector3d(0.075, 0.075, 0.5));
  scene.build();
  const math::Pose cam = tt::go2_camera(math::Pose{math::Quat::Identity(), Eigen::Vector3d(-0.117, 0.0, 0.287)});
  auto floor = std::make_unique<msg::EgocanFloorImage>();
  tt::render_floor(scene, cam, {cam}, tt::FloorOptions{}, *floor);
  SuperpixelsConfig scfg;
  scfg.default_ground = false;
  scfg.k_des = 250;  // several superpixels on the stone
  auto sp = std::make_unique<Superpixels>(scfg);
  sp->update(*floor);
  return sp;
}

TEST(ConvexRegions, InsetKeepsRealEdgesAwayAndInternalEdgesShared) {
  const std::unique_ptr<Superpixels> stone = superpixels_of_one_stone();
  const Superpixels& sp = *stone;
  ASSERT_GE(sp.segment_count(), 3u);
  for (const float inset : {0.0f, 0.03f}) {
    RegionsConfig rcfg;
    rcfg.inset = inset;
    ConvexRegions cr(rcfg);
    auto out = std::make_unique<msg::PlanarRegions>();
    cr.convexify(sp, *out);
    ASSERT_GE(out->count, 3u);
    double area = 0;
    for (std::size_t k = 0; k < out->count; ++k) {
      const msg::PlanarRegion& r = out->regions[k];
      area += r.area;
      const math::Pose T = tt::region_pose(r);
      for (std::size_t q = 0; q < r.n_vertices; ++q) {
        const Eigen::Vector3d p = T * Eigen::Vector3d(r.boundary[q][0], r.boundary[q][1], 0.0);
        // Distance from the vertex to the stone's nearest edge, inward positive.
        const double to_edge = std::min(0.075 - std::fabs(p.x() - 0.5), 0.075 - std::fabs(p.y()));
        EXPECT_GE(to_edge, static_cast<double>(inset) - 0.002) << "inset " << inset;
      }
    }
    if (inset == 0.0f) {
      EXPECT_GT(area, 0.90 * 0.15 * 0.15);  // the regions tile the stone
    } else {
      // The real edges moved in, the internal ones did not: the union is the stone less a 3 cm
      // rim, not every superpixel shrunk on every side.
      EXPECT_NEAR(area, 0.09 * 0.09, 0.2 * 0.09 * 0.09);
    }
  }
}

TEST(ConvexRegions, EdgeClearanceCountsTheRealEdgesOnly) {
  // A region's edge clearance on the stone is its origin's distance to the stone's rim, however
  // near its internal edges lie.
  const std::unique_ptr<Superpixels> stone = superpixels_of_one_stone();
  const Superpixels& sp = *stone;
  ConvexRegions cr(RegionsConfig{});
  auto out = std::make_unique<msg::PlanarRegions>();
  cr.convexify(sp, *out);
  ASSERT_GE(out->count, 3u);
  std::size_t beyond_own_boundary = 0;
  for (std::size_t k = 0; k < out->count; ++k) {
    const msg::PlanarRegion& r = out->regions[k];
    const Eigen::Vector3d o = tt::region_pose(r).translation;
    const double to_rim = std::min(0.075 - std::fabs(o.x() - 0.5), 0.075 - std::fabs(o.y()));
    EXPECT_NEAR(r.edge_clearance, to_rim, 0.006) << k;
    EXPECT_NEAR(msg::real_edge_clearance(r), r.edge_clearance, 0.0) << k;
    if (r.edge_clearance > msg::region_clearance(r, 0.0, 0.0) + 0.01) ++beyond_own_boundary;
  }
  EXPECT_GT(beyond_own_boundary, 0u);  // some region's internal edges are nearer than the rim
  // A region without the field (exact world regions) falls back to its boundary's clearance.
  msg::PlanarRegion r = out->regions[0];
  r.edge_clearance = -1.0;
  EXPECT_DOUBLE_EQ(msg::real_edge_clearance(r), msg::region_clearance(r, 0.0, 0.0));
}

// The superpixels of a scene seen once by the Go2's camera from a base at the origin, with
// vertical faces as points (the egocan keeps a riser's points; their normals reject them).
std::unique_ptr<Superpixels> superpixels_from_the_origin(const tt::Scene& scene) {
  const math::Pose cam = tt::go2_camera(math::Pose{math::Quat::Identity(), Eigen::Vector3d(0.0, 0.0, 0.287)});
  auto floor = std::make_unique<msg::EgocanFloorImage>();
  tt::FloorOptions fo;
  fo.side_faces_valid = true;
  tt::render_floor(scene, cam, {cam}, fo, *floor);
  SuperpixelsConfig scfg;
  scfg.default_ground = false;
  auto sp = std::make_unique<Superpixels>(scfg);
  sp->update(*floor);
  return sp;
}

TEST(ConvexRegions, WallEdgesMoveInByTheFootRadiusDropEdgesDoNot) {
  // A 0.1 m step up at x = 0.45 facing the camera: the floor's edge there is a wall, the step's
  // top edge above it a drop.
  constexpr double kRiser = 0.45, kFoot = 0.03;
  tt::Scene scene;
  scene.add_box(Eigen::Vector3d(-0.5, 0.0, -0.05), Eigen::Vector3d(0.95, 1.5, 0.05));
  scene.add_box(Eigen::Vector3d(kRiser + 0.5, 0.0, 0.05), Eigen::Vector3d(0.5, 1.5, 0.05));
  scene.build();
  const std::unique_ptr<Superpixels> sp = superpixels_from_the_origin(scene);
  // The farthest reach toward the riser of the floor's regions and of the step's.
  struct Reach {
    double floor = -INFINITY, step = INFINITY;
    std::size_t walls = 0;
  };
  auto reach = [&](float wall_inset) {
    RegionsConfig rcfg;
    rcfg.wall_inset = wall_inset;
    ConvexRegions cr(with_foot_radius(rcfg, kFoot));
    auto out = std::make_unique<msg::PlanarRegions>();
    cr.convexify(*sp, *out);
    Reach r;
    r.walls = cr.stats().edges_wall;
    for (std::size_t k = 0; k < out->count; ++k) {
      const msg::PlanarRegion& g = out->regions[k];
      const math::Pose T = tt::region_pose(g);
      const bool on_step = T.translation.z() > 0.05;
      for (std::size_t q = 0; q < g.n_vertices; ++q) {
        const Eigen::Vector3d p = T * Eigen::Vector3d(g.boundary[q][0], g.boundary[q][1], 0.0);
        if (std::fabs(p.y()) > 0.3) continue;  // the riser's middle, away from the view's sides
        if (on_step) {
          r.step = std::min(r.step, p.x());
        } else {
          r.floor = std::max(r.floor, p.x());
        }
      }
    }
    return r;
  };
  const Reach off = reach(0.0f), on = reach(1.0f);
  ASSERT_TRUE(std::isfinite(off.floor) && std::isfinite(off.step));
  ASSERT_TRUE(std::isfinite(on.floor) && std::isfinite(on.step));
  EXPECT_EQ(off.walls, 0u);
  EXPECT_GT(on.walls, 0u);
  // Without the wall test the floor's regions reach to within a centimetre of the riser; with it
  // they stop a foot radius short of it, and the step's drop edge stays where it was.
  EXPECT_GT(off.floor, kRiser - 0.01);
  EXPECT_LT(on.floor, kRiser - kFoot + 0.003);
  EXPECT_GT(on.floor, kRiser - kFoot - 0.02);
  EXPECT_NEAR(on.step, off.step, 1e-9);
  EXPECT_LT(on.step, kRiser + 0.01);
}

TEST(ConvexRegions, NoWallsOnAFlatFloorOrAtARampsFoot) {
  // A 20 deg ramp rising from x = 0.45: the floor's edge there is a crease, not a wall.
  tt::Scene scene;
  scene.add_box(Eigen::Vector3d(-0.5, 0.0, -0.05), Eigen::Vector3d(0.95, 1.5, 0.05));
  const double a = 20.0 * 0.017453292519943295;
  scene.add_box(Eigen::Vector3d(0.45 + 0.5 * std::cos(a) + 0.05 * std::sin(a), 0.0, 0.5 * std::sin(a) - 0.05 * std::cos(a)),
                Eigen::Vector3d(0.5, 1.5, 0.05), 0.0, -a);
  scene.build();
  const std::unique_ptr<Superpixels> sp = superpixels_from_the_origin(scene);
  RegionsConfig rcfg;
  rcfg.wall_inset = 1.0f;
  ConvexRegions cr(with_foot_radius(rcfg, 0.03));
  auto out = std::make_unique<msg::PlanarRegions>();
  cr.convexify(*sp, *out);
  ASSERT_GT(out->count, 0u);
  EXPECT_GT(cr.stats().edges_real, 0u);
  EXPECT_EQ(cr.stats().edges_wall, 0u);
  // Without the slope test the ramp, rising above the floor's plane beyond its edge, is a wall.
  rcfg.wall_slope_deg = 0.0f;
  ConvexRegions steep(with_foot_radius(rcfg, 0.03));
  steep.convexify(*sp, *out);
  EXPECT_GT(steep.stats().edges_wall, 0u);
}

// ---------------------------------------------------------------- the figures

struct SceneFigures {
  std::string scene;
  tt::Quality sp, em;  // aggregated over the views
};

// Aggregates per-view qualities (area-weighted purity, summed counts, pooled coverage).
void pool(tt::Quality& acc, const tt::Quality& q, double& area_acc) {
  double area = 0;
  for (const auto& s : q.scores) area += s.area;
  acc.purity = (acc.purity * area_acc + q.purity * area) / std::max(1e-12, area_acc + area);
  area_acc += area;
  acc.regions += q.regions;
  acc.scored += q.scored;
  acc.min_purity = std::min(acc.min_purity, q.min_purity);
  acc.spanning += q.spanning;
  const double covered = acc.coverage * static_cast<double>(acc.truth_samples) +
                         q.coverage * static_cast<double>(q.truth_samples);
  acc.truth_samples += q.truth_samples;
  acc.coverage = acc.truth_samples > 0 ? covered / static_cast<double>(acc.truth_samples) : 0.0;
  acc.scores.insert(acc.scores.end(), q.scores.begin(), q.scores.end());
}

SceneFigures figures(const tt::Scene& scene, const std::vector<std::array<double, 3>>& poses) {
  SceneFigures f;
  f.scene = scene.name;
  const tt::EvalOptions eo;
  const RegionSettings settings{};
  auto floor = std::make_unique<msg::EgocanFloorImage>();
  auto regions = std::make_unique<msg::PlanarRegions>();
  auto em_regions = std::make_unique<msg::PlanarRegions>();
  auto depth = std::make_unique<msg::DepthImage>();
  // The elevation map takes the same frames: the 640 x 480 stream at its default stride 2 is
  // the 320 x 240 stream at stride 1.
  ElevationMapConfig ecfg;
  ecfg.pixel_stride = 1;
  const tt::Camera em_cam = tt::Camera{}.scaled(2);
  double sp_area = 0, em_area = 0;
  for (std::size_t p = 0; p < poses.size(); ++p) {
    const View v = view(scene, poses[p][0], poses[p][1], poses[p][2]);
    const tt::FloorOptions fo;
    tt::render_floor(scene, v.cams.back(), v.cams, fo, *floor);
    Superpixels sp(settings.superpixels);
    sp.set_default_ground(0.0, tt::go2_camera(tt::base_at(scene, 0, 0, 0)).translation.x(), 0.0);
    ConvexRegions cr(settings.regions);
    sp.update(*floor);
    cr.convexify(sp, *regions);
    ElevationMap em(ecfg);
    EMPlaneSegmenter seg(EMPlanesConfig{});
    for (const auto& c : v.cams) {
      tt::render_depth(scene, c, em_cam, *depth);
      em.update(*depth);
    }
    seg.segment(em, *em_regions);
    const auto truth = tt::truth_samples(scene, v.base, v.cams.back(), v.cams, fo, settings.superpixels.max_abs_y, eo);
    pool(f.sp, tt::evaluate(scene, *regions, v.base, truth, eo), sp_area);
    pool(f.em, tt::evaluate(scene, *em_regions, v.base, truth, eo), em_area);
    const std::string stem = tt::artifact_dir() + "/" + scene.name + "_view" + std::to_string(p);
    tt::write_superpixels_png(stem + "_superpixels.png", sp, *regions);
    tt::write_elevation_png(stem + "_elevation_map.png", em, seg, *em_regions);
  }
  return f;
}

void report(const SceneFigures& f) {
  char buf[512];
  for (int k = 0; k < 2; ++k) {
    const tt::Quality& q = k == 0 ? f.sp : f.em;
    std::snprintf(buf, sizeof buf, "| %s | %s | %zu | %.2f %% | %.2f %% | %zu | %.1f %% |\n", f.scene.c_str(),
                  k == 0 ? "superpixels" : "elevation map", q.scored, 100.0 * q.purity, 100.0 * q.min_purity,
                  q.spanning, 100.0 * q.coverage);
    std::printf("%s", buf);
    std::ofstream(tt::artifact_dir() + "/quality.md", std::ios::app) << buf;
  }
}

// A 9 deg ramp between flat ground and a flat landing (two shallow creases, a corner of the
// ramped stepping stones): a segment's 2 cm plane tolerance reaches 13 cm past such a crease. With
// the crease cut every region stays on one surface; the figures without it are printed beside.
TEST(ConvexRegions, CreaseCutKeepsEachRegionOnOneSurface) {
  tt::Scene scene;
  scene.name = "crease";
  const double theta = 9.0 * M_PI / 180.0, x0 = 0.45, x1 = 1.05;
  const double rise = (x1 - x0) * std::tan(theta);
  scene.add_box(Eigen::Vector3d(0.5 * (x0 - 3.0), 0.0, -0.05), Eigen::Vector3d(0.5 * (x0 + 3.0), 1.0, 0.05), 0.0, 0.0,
                msg::Steppability::kSteppable, "ground");
  const Eigen::Vector3d top_mid(0.5 * (x0 + x1), 0.0, 0.5 * rise);
  const Eigen::Vector3d n_top(-std::sin(theta), 0.0, std::cos(theta));
  scene.add_box(top_mid - 0.05 * n_top, Eigen::Vector3d(0.5 * (x1 - x0) / std::cos(theta), 1.0, 0.05), 0.0, -theta,
                msg::Steppability::kSteppable, "ramp");
  scene.add_box(Eigen::Vector3d(x1 + 1.0, 0.0, rise - 0.05), Eigen::Vector3d(1.0, 1.0, 0.05), 0.0, 0.0,
                msg::Steppability::kSteppable, "landing");
  scene.build();
  const tt::EvalOptions eo;
  auto floor = std::make_unique<msg::EgocanFloorImage>();
  auto regions = std::make_unique<msg::PlanarRegions>();
  tt::Quality on, off;
  on.min_purity = off.min_purity = 1.0;
  std::size_t cuts = 0;
  for (const double x : {0.0, 0.35, 0.7, 1.0}) {
    const View v = view(scene, x, 0.0, 0.0);
    tt::FloorOptions fo;
    fo.abs_y_sigma = 0.001;
    fo.normal_sigma_deg = 2.0;
    tt::render_floor(scene, v.cams.back(), v.cams, fo, *floor);
    Superpixels sp(SuperpixelsConfig{});
    sp.set_default_ground(0.0, tt::go2_camera(tt::base_at(scene, 0, 0, 0)).translation.x(), 0.0);
    sp.update(*floor);
    for (const bool crease : {true, false}) {
      RegionsConfig rc;
      rc.crease_deg = crease ? 4.0f : 0.0f;
      ConvexRegions cr(rc);
      cr.convexify(sp, *regions);
      const tt::Quality q = tt::evaluate(scene, *regions, v.base, {}, eo);
      tt::Quality& acc = crease ? on : off;
      acc.min_purity = std::min(acc.min_purity, q.min_purity);
      acc.spanning += q.spanning;
      acc.scored += q.scored;
      if (crease) cuts += cr.stats().crease_clips;
    }
  }
  std::printf("crease: %zu regions, min purity %.2f %%, spanning %zu with the cut (%zu cuts); without: min purity %.2f %%, "
              "spanning %zu\n", on.scored, 100.0 * on.min_purity, on.spanning, cuts, 100.0 * off.min_purity, off.spanning);
  EXPECT_LT(off.min_purity, 0.98);  // the scene does exercise the crease
  EXPECT_GT(cuts, 0u);
  EXPECT_GE(on.min_purity, 0.98);
  EXPECT_EQ(on.spanning, 0u);
  EXPECT_GT(on.scored, 100u);
}

// Three views per scene: at the start, part way and far in (the approach walked to each).
TEST(RegionQuality, Stairs) {
  const SceneFigures f = figures(tt::stairs(), {{0.0, 0.0, 0.0}, {1.2, 0.0, 0.0}, {0.3, 0.2, 0.35}});
  report(f);
  EXPECT_GE(f.sp.min_purity, 0.98);  // every region
  EXPECT_GE(f.sp.purity, 0.98);
  EXPECT_EQ(f.sp.spanning, 0u);      // no region spans two steps
  EXPECT_GE(f.sp.coverage, 0.80);
  EXPECT_GT(f.em.scored, 0u);
}

TEST(RegionQuality, RampedSteppingStones) {
  const SceneFigures f = figures(tt::ramped_stepping_stones(), {{0.0, 0.0, 0.0}, {0.7, 0.05, 0.1}, {1.3, 0.0, 0.0}});
  report(f);
  EXPECT_GE(f.sp.min_purity, 0.98);
  EXPECT_GE(f.sp.purity, 0.98);
  EXPECT_EQ(f.sp.spanning, 0u);  // no region spans two stones
  EXPECT_GE(f.sp.coverage, 0.80);
  EXPECT_GT(f.em.scored, 0u);
}

TEST(RegionQuality, SparseSteppingStones) {
  const SceneFigures f = figures(tt::sparse_stepping_stones(), {{0.2, 0.0, 0.0}, {1.0, 0.1, 0.0}, {1.6, -0.2, 0.3}});
  report(f);
  EXPECT_GE(f.sp.min_purity, 0.98);
  EXPECT_GE(f.sp.purity, 0.98);
  EXPECT_EQ(f.sp.spanning, 0u);
  EXPECT_GE(f.sp.coverage, 0.80);
  EXPECT_GT(f.em.scored, 0u);
}

// ---------------------------------------------------------------- warm start

// Standing still on a static scene: 16 updates of a noisy floor image (|y| sigma 2 mm, normal
// sigma 2 deg, 3 % of points dropped) with the camera swaying (3 mm, 0.3 deg); jitter is the mean
// centroid motion between consecutive updates of regions matched by nearest centroid (< 5 cm).
struct Jitter {
  double mean_mm = 0;
  std::size_t matched = 0;
  double purity = 0;
};

// The noisy frames of one standing-still sequence (rendered once, replayed cold and warm).
std::vector<std::unique_ptr<msg::EgocanFloorImage>> standing_frames(const tt::Scene& scene, const View& v) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<std::unique_ptr<msg::EgocanFloorImage>> frames;
  for (int f = 0; f < 16; ++f) {
    math::Pose b = v.base;
    b.translation += 0.003 * Eigen::Vector3d(g(rng), g(rng), g(rng));
    b.rotation = math::quat_from_rpy(0.005 * g(rng), 0.005 * g(rng), 0.005 * g(rng));
    tt::FloorOptions fo;
    fo.abs_y_sigma = 0.002;
    fo.normal_sigma_deg = 2.0;
    fo.dropout = 0.03;
    fo.seed = static_cast<std::uint64_t>(100 + f);
    frames.push_back(std::make_unique<msg::EgocanFloorImage>());
    tt::render_floor(scene, tt::go2_camera(b), v.cams, fo, *frames.back(), f * 50'000'000);
  }
  return frames;
}

Jitter jitter(const tt::Scene& scene, const View& v, const std::vector<std::unique_ptr<msg::EgocanFloorImage>>& frames,
              bool warm) {
  SuperpixelsConfig cfg;
  cfg.warm_start = warm;
  Superpixels sp(cfg);
  sp.set_default_ground(0.0, v.cams.back().translation.x(), 0.0);
  ConvexRegions cr(RegionsConfig{});
  auto prev = std::make_unique<msg::PlanarRegions>();
  auto cur = std::make_unique<msg::PlanarRegions>();
  Jitter j;
  double sum = 0;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    sp.update(*frames[f]);
    cr.convexify(sp, *cur);
    if (f > 0) {
      for (std::size_t i = 0; i < cur->count; ++i) {
        const auto& a = cur->regions[i].world_T_region.translation;
        double best = 1e9;
        for (std::size_t k = 0; k < prev->count; ++k) {
          const auto& c = prev->regions[k].world_T_region.translation;
          best = std::min(best, std::hypot(a[0] - c[0], a[1] - c[1], a[2] - c[2]));
        }
        if (best < 0.05) {
          sum += best;
          ++j.matched;
        }
      }
    }
    std::swap(prev, cur);
  }
  j.mean_mm = 1000.0 * sum / static_cast<double>(std::max<std::size_t>(1, j.matched));
  const tt::EvalOptions eo;
  j.purity = tt::evaluate(scene, *prev, v.base, {}, eo).purity;
  return j;
}

TEST(WarmStart, HalvesRegionJitterStandingStill) {
  for (const tt::Scene& scene : {tt::stairs(), tt::sparse_stepping_stones()}) {
    const View v = view(scene, 0.0, 0.0, 0.0);
    const auto frames = standing_frames(scene, v);
    const Jitter cold = jitter(scene, v, frames, false);
    const Jitter warm = jitter(scene, v, frames, true);
    std::printf("%s: region jitter cold %.2f mm (%zu matched), warm %.2f mm (%zu matched); purity %.2f %% / %.2f %%\n",
                scene.name.c_str(), cold.mean_mm, cold.matched, warm.mean_mm, warm.matched, 100.0 * cold.purity,
                100.0 * warm.purity);
    std::ofstream(tt::artifact_dir() + "/jitter.md", std::ios::app)
        << "| " << scene.name << " | " << cold.mean_mm << " | " << warm.mean_mm << " |\n";
    EXPECT_LE(warm.mean_mm, 0.5 * cold.mean_mm) << scene.name;
    EXPECT_GT(warm.matched, 1500u);
    // Carrying clusters over does not cost purity on noisy data.
    EXPECT_GE(warm.purity, 0.98);
    EXPECT_GE(cold.purity, 0.98);
  }
}

// Walking 1.5 m onto the terrain at 10 cm per update (a brisk 2 m/s at 20 Hz) with warm start:
// the carried clusters stay pure and do not pile up.
TEST(WarmStart, StaysPureWhileWalking) {
  for (const tt::Scene& scene : {tt::stairs(), tt::ramped_stepping_stones()}) {
    SuperpixelsConfig cfg;
    cfg.warm_start = true;
    Superpixels sp(cfg);
    sp.set_default_ground(0.0, 0.28, 0.0);
    ConvexRegions cr(RegionsConfig{});
    auto floor = std::make_unique<msg::EgocanFloorImage>();
    auto out = std::make_unique<msg::PlanarRegions>();
    std::vector<math::Pose> cams;
    std::size_t most = 0;
    for (int k = 0; k <= 15; ++k) {
      const math::Pose base = tt::base_at(scene, -0.3 + 0.1 * k, 0.0, 0.0);
      cams.push_back(tt::go2_camera(base));
      if (cams.size() > 16) cams.erase(cams.begin());
      tt::render_floor(scene, cams.back(), cams, tt::FloorOptions{}, *floor, k * 50'000'000);
      sp.update(*floor);
      cr.convexify(sp, *out);
      most = std::max(most, sp.stats().seeds);
      if (k % 5 != 0) continue;
      const tt::Quality q = tt::evaluate(scene, *out, base, {}, tt::EvalOptions{});
      EXPECT_GE(q.min_purity, 0.98) << scene.name << " step " << k;
      EXPECT_EQ(q.spanning, 0u) << scene.name << " step " << k;
    }
    EXPECT_LE(most, 250u) << scene.name;  // the grid has 169; carried ones are capped at that
  }
}

TEST(RegionsConfig, ParsesAndRejects) {
  auto parse = [](const std::string& text) {
    return regions_config_from_yaml(config::Node::load_string(text, "r.yaml").at("regions"));
  };
  const RegionsConfig c = parse("regions:\n  inset: 0.032\n  max_vertices: 12\n  crease_deg: 6\n");
  EXPECT_FLOAT_EQ(c.inset, 0.032f);
  EXPECT_EQ(c.max_vertices, 12);
  EXPECT_FLOAT_EQ(c.crease_deg, 6.0f);
  EXPECT_THROW(parse("regions:\n  crease_deg: -1\n"), config::ConfigError);
  EXPECT_THROW(parse("regions:\n  max_vertices: 30\n"), config::ConfigError);
  EXPECT_THROW(parse("regions:\n  insert: 0.03\n"), config::ConfigError);
  EXPECT_THROW(config::Node::load_string("superpixels: {}\nregion: {}\n", "r.yaml").expect_only(
                   {"superpixels", "regions", "elevation_map", "em_planes"}),
               config::ConfigError);
}

}  // namespace
}  // namespace quadpips::perception
