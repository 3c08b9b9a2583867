// Legged egocan (issue "Legged egocan", items 3 and 5): frame, projections, insertion geometry
// against an analytic scene, propagation over a 1 m / 30 deg motion, nearest / newest wins,
// upper cap, labels, observed flags, the published floor, configuration, zero allocations.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "common/config/config.hpp"
#include "common/robot/robot_description.hpp"
#include "common/testing/alloc_counter.hpp"
#include "perception/egocan/egocan.hpp"
#include "tests/perception/normals/depth_scene.hpp"
#include "common/testing/source_tree.hpp"

namespace quadpips::perception {
namespace {

using testing::CameraModel;
using testing::DepthScene;

std::string source_dir() { return ::quadpips::testing::source_dir(); }

// Ground, a 12 cm step box, a 10 deg ramp and a low tilted slab, all in view of the Go2 camera
// standing at the origin.
DepthScene test_scene() {
  DepthScene s;
  s.add_ground(0.0);
  s.add_box(math::Pose{math::Quat::Identity(), Eigen::Vector3d(0.5, 0.15, 0.06)}, Eigen::Vector3d(0.08, 0.08, 0.06));
  s.add_box(math::Pose{math::quat_from_rpy(0.0, -0.175, 0.0), Eigen::Vector3d(0.6, -0.2, 0.0)},
            Eigen::Vector3d(0.2, 0.1, 0.05));
  s.add_box(math::Pose{math::quat_from_rpy(0.15, 0.0, 0.4), Eigen::Vector3d(0.42, -0.02, 0.0)},
            Eigen::Vector3d(0.06, 0.06, 0.03));
  return s;
}

// Low obstacles placed where the Go2 camera sees them at the start (in the floor cap) and where
// they still are in the floor cap after the 1 m / 30 deg arc of PropagatedFloorStaysOnTheTrueSurface.
DepthScene propagation_scene() {
  DepthScene s;
  s.add_ground(0.0);
  s.add_box(math::Pose{math::Quat::Identity(), Eigen::Vector3d(0.72, 0.22, 0.025)}, Eigen::Vector3d(0.07, 0.08, 0.025));
  s.add_box(math::Pose{math::quat_from_rpy(0.0, -0.175, 0.0), Eigen::Vector3d(0.76, 0.02, 0.0)},
            Eigen::Vector3d(0.09, 0.07, 0.03));
  s.add_box(math::Pose{math::quat_from_rpy(0.12, 0.0, 0.5), Eigen::Vector3d(0.62, 0.33, 0.0)},
            Eigen::Vector3d(0.05, 0.05, 0.03));
  return s;
}

struct Frame {
  std::unique_ptr<msg::DepthImage> depth = std::make_unique<msg::DepthImage>();
  std::unique_ptr<NormalImage> normals = std::make_unique<NormalImage>();
  std::unique_ptr<NormalImage> truth = std::make_unique<NormalImage>();
};

// Renders a noise-free frame and its normals (our estimator, radius 2).
void make_frame(const DepthScene& s, const math::Pose& world_T_camera, Frame& f) {
  testing::render_depth(s, world_T_camera, CameraModel{}, *f.depth, f.truth.get());
  NormalEstimator est(NormalsConfig{});
  est.compute(*f.depth, *f.normals);
}

struct FloorCheck {
  std::size_t valid = 0;
  std::size_t raised = 0;  // valid pixels more than 1 cm above the ground
  double max_dist = 0, p99_dist = 0;
  double median_normal_deg = 0;
};

// Reconstructs every valid floor pixel from the published message alone (pixel centre, |y|,
// f_low, world_T_egocan) and measures its distance to the true surface and its normal's error.
FloorCheck check_floor(const msg::EgocanFloorImage& img, const DepthScene& s) {
  FloorCheck r;
  const math::Pose world_T_E = msg::to_pose(img.world_T_egocan);
  const double c = 0.5 * img.size;
  std::vector<double> dist, ang;
  for (int v = 0; v < img.size; ++v) {
    for (int u = 0; u < img.size; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(img.size) + static_cast<std::size_t>(u);
      if (!(img.flags[i] & msg::floor_flags::kValid)) {
        EXPECT_TRUE(std::isnan(img.abs_y[i]));
        continue;
      }
      EXPECT_TRUE(img.flags[i] & msg::floor_flags::kObserved);
      const double y = img.abs_y[i];
      const Eigen::Vector3d pE((u + 0.5 - c) / img.f_low * y, y, (v + 0.5 - c) / img.f_low * y);
      const Eigen::Vector3d pw = world_T_E * pE;
      dist.push_back(s.distance(pw));
      r.raised += pw.z() > 0.01 ? 1u : 0u;
      // True normal: cast from the camera centre (E's origin) through the point.
      double t = 0;
      Eigen::Vector3d nw;
      if (std::isfinite(img.normal[i][0]) &&
          s.raycast(world_T_E.translation, (pw - world_T_E.translation).normalized(), t, nw)) {
        const Eigen::Vector3d nE = world_T_E.rotation.conjugate() * nw;
        const Eigen::Vector3d est(img.normal[i][0], img.normal[i][1], img.normal[i][2]);
        ang.push_back(testing::angle_deg(est, nE));
      }
    }
  }
  r.valid = dist.size();
  r.max_dist = dist.empty() ? 0 : *std::max_element(dist.begin(), dist.end());
  r.p99_dist = testing::percentile(dist, 0.99);
  r.median_normal_deg = testing::median(ang);
  return r;
}

TEST(Egocan, FrameIsGravityAlignedAtTheCamera) {
  const math::Pose cam = testing::go2_world_T_camera(1.0, 2.0, 0.7, 0.3, 0.1, -0.05);
  const math::Pose E = LeggedEgocan::egocan_frame(cam);
  EXPECT_NEAR((E.translation - cam.translation).norm(), 0.0, 1e-12);
  EXPECT_NEAR((E.rotation * Eigen::Vector3d::UnitY() - Eigen::Vector3d(0, 0, -1)).norm(), 0.0, 1e-9);  // y down
  const Eigen::Vector3d zE = E.rotation * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(zE.z(), 0.0, 1e-9);
  const Eigen::Vector3d fwd = cam.rotation * Eigen::Vector3d::UnitZ();
  // z is horizontal and perpendicular to the camera's x axis: the base's yaw up to roll * pitch.
  EXPECT_NEAR(zE.dot(cam.rotation * Eigen::Vector3d::UnitX()), 0.0, 1e-9);
  EXPECT_GT(zE.dot(fwd), 0.0);
  EXPECT_NEAR(std::atan2(zE.y(), zE.x()), 0.7, 0.01);
  // Without roll: the optical axis' heading.
  const math::Pose cam0 = testing::go2_world_T_camera(1.0, 2.0, 0.7, 0.3, 0.0, 0.1);
  const Eigen::Vector3d z0 = LeggedEgocan::egocan_frame(cam0).rotation * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d f0 = cam0.rotation * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(std::atan2(z0.y(), z0.x()), std::atan2(f0.y(), f0.x()), 1e-9);
  // Straight down (image up = world forward): the heading comes from the image's up direction.
  math::Mat3 Rd;
  Rd.col(0) = -Eigen::Vector3d::UnitY();
  Rd.col(1) = -Eigen::Vector3d::UnitX();
  Rd.col(2) = -Eigen::Vector3d::UnitZ();
  const math::Pose Ed = LeggedEgocan::egocan_frame(math::Pose{math::Quat(Rd), Eigen::Vector3d::Zero()});
  EXPECT_NEAR((Ed.rotation * Eigen::Vector3d::UnitY() - Eigen::Vector3d(0, 0, -1)).norm(), 0.0, 1e-9);
  EXPECT_NEAR((Ed.rotation * Eigen::Vector3d::UnitZ() - Eigen::Vector3d(1, 0, 0)).norm(), 0.0, 1e-9);
}

TEST(Egocan, ProjectionsFollowTheErrata) {
  LeggedEgocan ego(EgocanConfig{});
  LeggedEgocan::Projection pr;
  // Straight ahead: theta = atan2(z, x) = pi/2 -> u = 256/(2 pi) * pi/2 + 128 = 192, v = h/2.
  ASSERT_TRUE(ego.project(Eigen::Vector3f(0.0f, 0.0f, 2.0f), pr));
  EXPECT_EQ(pr.surface, Surface::kCylinder);
  EXPECT_NEAR(pr.fu, 192.0f, 1e-3f);
  EXPECT_NEAR(pr.fv, 60.0f, 1e-4f);
  EXPECT_FLOAT_EQ(pr.key, 2.0f);  // range rho = sqrt(x^2 + z^2), not sqrt(x^2 + y^2)
  // 20 deg below the horizon, 2 m away: row from y / rho (elevation), not from y.
  ASSERT_TRUE(ego.project(Eigen::Vector3f(0.0f, 2.0f * std::tan(0.349f), 2.0f), pr));
  EXPECT_EQ(pr.surface, Surface::kCylinder);
  EXPECT_NEAR(pr.fv, 60.0f + 60.0f / std::tan(static_cast<float>(M_PI / 6)) * std::tan(0.349f), 1e-3f);
  // 40 deg below: outside the +-30 deg band -> lower cap at (f x/|y| + 128, f z/|y| + 128).
  const float f_low = static_cast<float>(M_PI / 3 * 256 / 4);
  ASSERT_TRUE(ego.project(Eigen::Vector3f(0.1f, 0.5f, 0.4f), pr));
  EXPECT_EQ(pr.surface, Surface::kLowerCap);
  EXPECT_NEAR(pr.fu, f_low * 0.2f + 128.0f, 1e-3f);
  EXPECT_NEAR(pr.fv, f_low * 0.8f + 128.0f, 1e-3f);
  EXPECT_FLOAT_EQ(pr.key, 0.5f);
  ASSERT_TRUE(ego.project(Eigen::Vector3f(0.1f, -0.5f, -0.4f), pr));
  EXPECT_EQ(pr.surface, Surface::kUpperCap);
  EXPECT_NEAR(pr.fv, -f_low * 0.8f + 128.0f, 1e-3f);
  // The fast atan2 against std::atan2, all around the cylinder, and unproject o project = id.
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> U(-3.0f, 3.0f);
  for (int k = 0; k < 20000; ++k) {
    const Eigen::Vector3f p(U(rng), U(rng), U(rng));
    if (!ego.project(p, pr)) continue;
    if (pr.surface == Surface::kCylinder) {
      double exact = 256.0 / (2 * M_PI) * std::atan2(static_cast<double>(p.z()), static_cast<double>(p.x())) + 128.0;
      if (exact < 0) exact += 256.0;
      ASSERT_NEAR(static_cast<double>(pr.fu), exact, 2e-4) << p.transpose();
      ASSERT_EQ(pr.u, std::min(255, static_cast<int>(pr.fu)));
      ASSERT_GE(pr.v, 0);
      ASSERT_LT(pr.v, 120);
    }
    const Eigen::Vector3f q = ego.unproject(pr.surface, pr.fu, pr.fv, pr.key);
    ASSERT_LT((q - p).norm(), 2e-5f * (1.0f + p.norm())) << p.transpose();
  }
  // Everything just below the band lands on the cap (its inscribed circle reaches cot 30 deg).
  for (int k = 0; k < 360; ++k) {
    const float a = static_cast<float>(k) * static_cast<float>(M_PI / 180);
    const Eigen::Vector3f p(std::cos(a), std::tan(static_cast<float>(M_PI / 6)) * 1.0001f + 1e-4f, std::sin(a));
    ASSERT_TRUE(ego.project(p, pr)) << k;
    EXPECT_EQ(pr.surface, Surface::kLowerCap) << k;
  }
}

TEST(Egocan, InsertedFloorLiesOnTheTrueSurface) {
  const DepthScene s = test_scene();
  Frame f;
  const math::Pose cam = testing::go2_world_T_camera(0, 0, 0);
  make_frame(s, cam, f);
  LeggedEgocan ego(EgocanConfig{});
  ego.insert(*f.depth, f.normals.get(), nullptr, cam);
  auto img = std::make_unique<msg::EgocanFloorImage>();
  ego.publish_floor(*img);
  EXPECT_EQ(img->size, 256);
  EXPECT_NEAR(img->f_low, M_PI / 3 * 256 / 4, 1e-12);
  const FloorCheck c = check_floor(*img, s);
  std::printf("[egocan] after insertion: %zu floor pixels, distance to surface max %.2f mm, p99 %.2f mm, "
              "normal median error %.3f deg\n", c.valid, 1e3 * c.max_dist, 1e3 * c.p99_dist, c.median_normal_deg);
  EXPECT_GT(c.valid, 10000u);
  EXPECT_LT(c.max_dist, 0.01);
  EXPECT_LT(c.median_normal_deg, 1.0);
  // Nearest wins: each pixel keeps what the camera sees first along the pixel's ray (the box top,
  // not the floor under it): compare with a ray cast at the pixel centre.
  const math::Pose world_T_E = ego.world_T_egocan();
  std::size_t agree = 0, n = 0;
  for (int v = 0; v < 256; ++v) {
    for (int u = 0; u < 256; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * 256u + static_cast<std::size_t>(u);
      if (!(img->flags[i] & msg::floor_flags::kValid)) continue;
      const Eigen::Vector3d dir = world_T_E.rotate(Eigen::Vector3d((u + 0.5 - 128) / img->f_low, 1.0, (v + 0.5 - 128) / img->f_low));
      double t = 0;
      Eigen::Vector3d nw;
      ASSERT_TRUE(s.raycast(world_T_E.translation, dir, t, nw));
      if (nw.z() < 0.5) continue;  // vertical faces: |y| changes by mm across one pixel
      ++n;
      agree += std::fabs(t - static_cast<double>(img->abs_y[i])) < 0.005 ? 1u : 0u;  // dir has unit y: t is |y|
    }
  }
  EXPECT_GT(n, 8000u);
  // Edge pixels: the nearest point of a pixel may lie on a box top while its centre ray misses it.
  EXPECT_GT(static_cast<double>(agree), 0.98 * static_cast<double>(n));
}

// Propagation over a 1 m, 30 deg-yaw motion at 150 Hz (an arc), no new frames.
TEST(Egocan, PropagatedFloorStaysOnTheTrueSurface) {
  const DepthScene s = propagation_scene();
  Frame f;
  const math::Pose cam0 = testing::go2_world_T_camera(0, 0, 0);
  make_frame(s, cam0, f);
  const double yaw_end = M_PI / 6, len = 1.0;
  const int steps = 300;  // 2 s at 150 Hz
  const double R = len / yaw_end;  // arc radius, turning left
  std::printf("[egocan] after 1 m / 30 deg of propagation (300 steps at 150 Hz):\n");
  for (AttritionFix fix : {AttritionFix::kSplat, AttritionFix::kSubpixel, AttritionFix::kOff}) {
    EgocanConfig cfg;
    cfg.attrition_fix = fix;
    LeggedEgocan ego(cfg);
    ego.insert(*f.depth, f.normals.get(), nullptr, cam0);
    const std::size_t before = ego.valid_count(Surface::kLowerCap);
    for (int k = 1; k <= steps; ++k) {
      const double a = yaw_end * k / steps;
      const math::Pose cam = testing::go2_world_T_camera(R * std::sin(a), R * (1 - std::cos(a)), a);
      ego.propagate(LeggedEgocan::egocan_frame(cam), from_seconds(k / 150.0));
    }
    auto img = std::make_unique<msg::EgocanFloorImage>();
    ego.publish_floor(*img);
    const FloorCheck c = check_floor(*img, s);
    const char* name = fix == AttritionFix::kSplat ? "splat" : fix == AttritionFix::kSubpixel ? "subpixel" : "off (paper)";
    std::printf("[egocan]   attrition_fix %-11s: %zu of %zu floor pixels left (%zu on obstacles), distance to "
                "surface max %.2f mm, p99 %.2f mm, normal median %.3f deg\n", name, c.valid, before, c.raised,
                1e3 * c.max_dist, 1e3 * c.p99_dist, c.median_normal_deg);
    if (fix == AttritionFix::kSplat) {
      EXPECT_GT(c.valid, 5000u);
      EXPECT_GT(c.raised, 500u);
      EXPECT_LT(c.max_dist, 0.02);
      EXPECT_LT(c.median_normal_deg, 1.0);  // normals rotated with T_move
    }
    if (fix == AttritionFix::kSubpixel) {
      EXPECT_LT(c.max_dist, 0.02);  // exact, but thinned out
    }
    const math::Pose expect = LeggedEgocan::egocan_frame(
        testing::go2_world_T_camera(R * std::sin(yaw_end), R * (1 - std::cos(yaw_end)), yaw_end));
    const math::Pose got = msg::to_pose(img->world_T_egocan);
    EXPECT_LT((got.translation - expect.translation).norm(), 1e-9);
    EXPECT_LT(got.rotation.angularDistance(expect.rotation), 1e-9);
  }
}

TEST(Egocan, NewestFrameReplacesOlderContent) {
  DepthScene with_box;
  with_box.add_ground(0.0);
  with_box.add_box(math::Pose{math::Quat::Identity(), Eigen::Vector3d(0.45, 0.0, 0.1)}, Eigen::Vector3d(0.1, 0.1, 0.1));
  DepthScene without;
  without.add_ground(0.0);
  const math::Pose cam = testing::go2_world_T_camera(0, 0, 0);
  Frame a, b;
  make_frame(with_box, cam, a);
  make_frame(without, cam, b);
  // The floor pixel straight above the box centre.
  const math::Pose E = LeggedEgocan::egocan_frame(cam);
  const Eigen::Vector3d top = E.inverse() * Eigen::Vector3d(0.45, 0.0, 0.2);
  for (bool newest : {true, false}) {
    EgocanConfig cfg;
    cfg.newest_wins = newest;
    LeggedEgocan ego(cfg);
    ego.insert(*a.depth, nullptr, nullptr, cam);
    LeggedEgocan::Projection pr;
    ASSERT_TRUE(ego.project(top.cast<float>(), pr));
    ASSERT_EQ(pr.surface, Surface::kLowerCap);
    const SurfaceView low = ego.surface(Surface::kLowerCap);
    const std::size_t i = static_cast<std::size_t>(pr.v) * 256u + static_cast<std::size_t>(pr.u);
    ASSERT_TRUE(low.valid(i));
    EXPECT_NEAR(low.key[i], top.y(), 0.003);  // box top, the nearest
    ego.insert(*b.depth, nullptr, nullptr, cam);  // the box has gone
    const SurfaceView low2 = ego.surface(Surface::kLowerCap);
    EXPECT_NEAR(low2.key[i], newest ? E.translation.z() : top.y(), 0.003) << "newest_wins " << newest;
  }
}

TEST(Egocan, UpperCapHoldsOverheadObstacles) {
  // A ceiling 0.5 m above a camera pitched up 45 deg.
  DepthScene s;
  s.add_plane(Eigen::Vector3d::UnitZ(), 1.0);
  const math::Pose base_up{math::quat_from_rpy(0, -1.57, 0), Eigen::Vector3d(0, 0, 0.45)};
  const math::Pose cam = base_up * testing::go2_base_T_camera();
  Frame f;
  make_frame(s, cam, f);
  for (bool upper : {true, false}) {
    EgocanConfig cfg;
    cfg.upper_cap = upper;
    LeggedEgocan ego(cfg);
    ego.insert(*f.depth, f.normals.get(), nullptr, cam);
    const std::size_t n_up = ego.valid_count(Surface::kUpperCap);
    EXPECT_EQ(n_up > 10000u, upper);
    EXPECT_EQ(ego.valid_count(Surface::kLowerCap), 0u);
    if (!upper) continue;
    const SurfaceView up = ego.surface(Surface::kUpperCap);
    const double h = 1.0 - cam.translation.z();
    for (std::size_t i = 0; i < 256u * 256u; ++i) {
      if (!up.valid(i)) continue;
      ASSERT_NEAR(up.key[i], h, 1e-3);
      if (std::isnan(up.pixel[i].n[1])) continue;  // the image border has no normal
      ASSERT_NEAR(up.pixel[i].n[1], 1.0f, 1e-3f);  // the ceiling faces down (+y in E), toward the camera
    }
  }
}

TEST(Egocan, LabelsTravelWithThePoints) {
  DepthScene s;
  s.add_ground(0.0);
  const math::Pose cam = testing::go2_world_T_camera(0, 0, 0);
  Frame f;
  make_frame(s, cam, f);
  auto labels = std::make_unique<msg::LabelImage>();
  labels->width = 320;  // half resolution, as a network might run
  labels->height = 240;
  for (int v = 0; v < 240; ++v)
    for (int u = 0; u < 320; ++u)
      labels->label[static_cast<std::size_t>(v * 320 + u)] =
          static_cast<std::uint8_t>(u < 160 ? msg::Steppability::kSteppable : msg::Steppability::kNonPassable);
  LeggedEgocan ego(EgocanConfig{});
  ego.insert(*f.depth, f.normals.get(), labels.get(), cam);
  ego.propagate(LeggedEgocan::egocan_frame(testing::go2_world_T_camera(0.1, 0, 0.05)), 1);
  auto img = std::make_unique<msg::EgocanFloorImage>();
  ego.publish_floor(*img);
  std::size_t ok = 0, n = 0;
  for (int v = 0; v < 256; ++v) {
    for (int u = 0; u < 256; ++u) {
      const std::size_t i = static_cast<std::size_t>(v * 256 + u);
      if (!(img->flags[i] & msg::floor_flags::kValid)) continue;
      // Left of the camera (x_E < 0, u < 128 before the small turn) is the image's left half.
      const double y = img->abs_y[i];
      const double xw = (msg::to_pose(img->world_T_egocan) *
                         Eigen::Vector3d((u + 0.5 - 128) / img->f_low * y, y, (v + 0.5 - 128) / img->f_low * y))
                            .y();
      if (std::fabs(xw) < 0.02) continue;  // the seam
      ++n;
      const auto want = xw > 0 ? msg::Steppability::kSteppable : msg::Steppability::kNonPassable;
      ok += img->label[i] == static_cast<std::uint8_t>(want) ? 1u : 0u;
    }
  }
  EXPECT_GT(n, 10000u);
  EXPECT_GT(static_cast<double>(ok), 0.99 * static_cast<double>(n));
  // No labels: unknown.
  LeggedEgocan ego2(EgocanConfig{});
  ego2.insert(*f.depth, nullptr, nullptr, cam);
  ego2.publish_floor(*img);
  for (std::size_t i = 0; i < 256u * 256u; ++i) ASSERT_EQ(img->label[i], 0);
}

TEST(Egocan, ObservedFlagsDistinguishNeverSeenFromSeenEmpty) {
  DepthScene s;
  s.add_ground(0.0);
  const math::Pose cam = testing::go2_world_T_camera(0, 0, 0);
  Frame f;
  make_frame(s, cam, f);
  // No returns over a patch of the image (a dark mat): seen, but empty.
  for (int v = 300; v < 380; ++v)
    for (int u = 280; u < 360; ++u) f.depth->depth[static_cast<std::size_t>(v * 640 + u)] = std::numeric_limits<float>::quiet_NaN();
  LeggedEgocan ego(EgocanConfig{});
  ego.insert(*f.depth, nullptr, nullptr, cam);
  auto img = std::make_unique<msg::EgocanFloorImage>();
  ego.publish_floor(*img);
  auto pixel_of = [&](const Eigen::Vector3d& world) {
    LeggedEgocan::Projection pr;
    EXPECT_TRUE(ego.project((ego.world_T_egocan().inverse() * world).cast<float>(), pr));
    return static_cast<std::size_t>(pr.v) * 256u + static_cast<std::size_t>(pr.u);
  };
  // The patch centre's floor point (camera pixel (320, 340)).
  const Eigen::Vector3d ray = cam.rotate(Eigen::Vector3d((320 - 319.5) / 382.6, (340 - 239.5) / 382.6, 1.0));
  const Eigen::Vector3d patch = cam.translation + ray * (cam.translation.z() / -ray.z());
  const std::size_t ip = pixel_of(patch);
  EXPECT_EQ(img->flags[ip], msg::floor_flags::kObserved);
  // Under the robot (behind the camera): never observed.
  const std::size_t iu = pixel_of(Eigen::Vector3d(0.0, 0.0, 0.0));
  EXPECT_EQ(img->flags[iu], 0);
  // A floor point in view with a return: valid and observed.
  const std::size_t iv = pixel_of(Eigen::Vector3d(0.5, 0.1, 0.0));
  EXPECT_EQ(img->flags[iv], msg::floor_flags::kObserved | msg::floor_flags::kValid);
  // Walk 0.25 m forward without new frames: the flags travel with the ground.
  for (int k = 1; k <= 50; ++k)
    ego.propagate(LeggedEgocan::egocan_frame(testing::go2_world_T_camera(0.005 * k, 0, 0)), k);
  ego.publish_floor(*img);
  EXPECT_EQ(img->flags[pixel_of(patch)], msg::floor_flags::kObserved);
  EXPECT_TRUE(img->flags[pixel_of(Eigen::Vector3d(0.5, 0.1, 0.0))] & msg::floor_flags::kObserved);
  EXPECT_EQ(img->flags[pixel_of(Eigen::Vector3d(0.0, 0.0, 0.0))], 0);
}

TEST(Egocan, NoHeapAllocationPerStep) {
  const DepthScene s = test_scene();
  Frame f;
  const math::Pose cam = testing::go2_world_T_camera(0, 0, 0);
  make_frame(s, cam, f);
  auto labels = std::make_unique<msg::LabelImage>();
  labels->width = 640;
  labels->height = 480;
  auto img = std::make_unique<msg::EgocanFloorImage>();
  for (AttritionFix fix : {AttritionFix::kSplat, AttritionFix::kOff}) {
    EgocanConfig cfg;
    cfg.attrition_fix = fix;
    LeggedEgocan ego(cfg);
    ego.insert(*f.depth, f.normals.get(), labels.get(), cam);
    quadpips::testing::AllocationCounter c;
    for (int k = 1; k <= 10; ++k) {
      ego.propagate(LeggedEgocan::egocan_frame(testing::go2_world_T_camera(0.01 * k, 0.002 * k, 0.01 * k, 0.287 + 0.003 * (k % 2))), k);
      if (k % 5 == 0) ego.insert(*f.depth, f.normals.get(), labels.get(), cam);
      ego.publish_floor(*img);
    }
    EXPECT_EQ(c.count(), 0u);
  }
  // The whole task chain.
  EgocanSettings st;
  st.depth.decimation = 2;
  st.depth.hole_filling = HoleFilling::kFarthest;
  EgocanPipeline pipe(st, testing::go2_base_T_camera());
  msg::BaseState bs;
  bs.valid = true;
  pipe.on_base_state(bs);
  pipe.on_depth_frame(*f.depth, labels.get());
  quadpips::testing::AllocationCounter c;
  for (int k = 1; k <= 10; ++k) {
    bs.t_sample = k;
    bs.world_T_base.translation[0] = 0.01 * k;
    pipe.on_base_state(bs);
    if (k % 5 == 0) pipe.on_depth_frame(*f.depth, labels.get());
    pipe.publish_floor(*img);
  }
  EXPECT_EQ(c.count(), 0u);
}

TEST(Egocan, PipelineUsesTheRobotYamlCamera) {
  const robot::RobotDescription go2 = robot::load_robot(source_dir() + "/config/robots/go2.yaml");
  const Eigen::Isometry3d b_T_c = go2.camera.base_T_camera();
  const math::Pose base_T_camera{math::Quat(b_T_c.linear()).normalized(), b_T_c.translation()};
  const math::Pose mine = testing::go2_base_T_camera();  // the test helper's copy of the mount
  EXPECT_LT((base_T_camera.translation - mine.translation).norm(), 1e-12);
  EXPECT_LT(base_T_camera.rotation.angularDistance(mine.rotation), 1e-12);

  const EgocanSettings st = load_egocan_settings(source_dir() + "/config/perception.yaml");
  EgocanPipeline pipe(st, base_T_camera);
  const DepthScene s = test_scene();
  msg::BaseState bs;
  bs.valid = true;
  bs.t_sample = from_seconds(1.0);
  bs.world_T_base.translation = {0.0, 0.0, go2.nominal_base_height};
  pipe.on_base_state(bs);
  // A raw sensor frame: misses read 0 (conditioning turns them to NaN).
  auto raw = std::make_unique<msg::DepthImage>();
  testing::CameraModel cm;
  cm.fx = go2.camera.fx;
  cm.fy = go2.camera.fy;
  cm.cx = go2.camera.cx;
  cm.cy = go2.camera.cy;
  const math::Pose world_T_camera = msg::to_pose(bs.world_T_base) * base_T_camera;
  testing::render_depth(s, world_T_camera, cm, *raw, nullptr, nullptr, 0.0f);
  raw->t_sample = bs.t_sample;
  pipe.on_depth_frame(*raw);
  bs.t_sample = from_seconds(1.005);
  pipe.on_base_state(bs);
  auto img = std::make_unique<msg::EgocanFloorImage>();
  pipe.publish_floor(*img);
  EXPECT_EQ(img->t_sample, from_seconds(1.005));
  const FloorCheck c = check_floor(*img, s);
  EXPECT_GT(c.valid, 10000u);
  EXPECT_LT(c.max_dist, 0.01);
  EXPECT_LT(c.median_normal_deg, 1.0);
}

TEST(Egocan, SettingsFromYaml) {
  const EgocanSettings st = load_egocan_settings(source_dir() + "/config/perception.yaml");
  // PARAMETERS.md "Egocan": cylinder 256 x 120, cap 256, v_fov 60 deg.
  EXPECT_EQ(st.egocan.cylinder_width, 256);
  EXPECT_EQ(st.egocan.cylinder_height, 120);
  EXPECT_EQ(st.egocan.cap_size, 256);
  EXPECT_NEAR(st.egocan.v_fov, M_PI / 3, 1e-12);
  EXPECT_NEAR(st.egocan.resolved_f_low(), M_PI / 3 * 256 / 4, 1e-9);
  EXPECT_EQ(st.egocan.attrition_fix, AttritionFix::kSplat);
  EXPECT_GE(st.propagate_rate_hz, 150.0);
  EXPECT_EQ(st.normals.radius, 2);
  EXPECT_EQ(st.depth.decimation, 1);
  // Defaults equal the file.
  const EgocanSettings d = egocan_settings_from_yaml(config::Node::load_string("{}", "e.yaml"));
  EXPECT_EQ(d.egocan.cylinder_width, st.egocan.cylinder_width);
  EXPECT_EQ(d.egocan.cap_size, st.egocan.cap_size);
  EXPECT_DOUBLE_EQ(d.egocan.v_fov, st.egocan.v_fov);

  auto expect_error = [](const std::string& text, const std::string& needle) {
    try {
      egocan_settings_from_yaml(config::Node::load_string(text, "perception.yaml"));
      ADD_FAILURE() << "accepted: " << text;
    } catch (const config::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  expect_error("cap_size: 512\n", "perception.yaml:1: key 'cap_size'");  // the floor message holds 256
  expect_error("v_fov_deg: 30\n", "v_fov_deg");
  expect_error("cylinder_width: 256\nattrition: off\n", "perception.yaml:2: key 'attrition'");
  expect_error("attrition_fix: maybe\n", "attrition_fix");
  expect_error("f_low: 200\n", "f_low");  // the caps would miss points below the band
  expect_error("propagate_rate_hz: 30\n", "propagate_rate_hz");
  expect_error("normals:\n  radius: 5\n", "normals.radius");
  expect_error("depth_conditioning:\n  decimation: 3\n", "depth_conditioning.decimation");
}

}  // namespace
}  // namespace quadpips::perception
