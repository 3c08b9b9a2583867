// Attrition (issue "Legged egocan", item 4): a Go2 walks 2 m straight at 0.5 m/s over flat ground,
// 30 Hz depth frames (with the range-dependent noise model of depth_scene.hpp), egocan propagated
// at 150 Hz from the base pose; the fraction of floor-cap pixels under the robot's footprint that
// hold a point, with and without the attrition fix. The whole task chain runs (EgocanPipeline:
// conditioning -> normals -> insert; propagate per base state).
//
// Two motions: a trot-like one (the torso bobs 8 mm at 4 Hz, sways 1 cm and rolls / yaws 1.5 deg at
// 2 Hz, pitches 1 deg at 4 Hz: the egocan frame moves up and down and yaws, so forward-warped
// floor points collide and spread), and a perfectly straight one.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "perception/egocan/egocan.hpp"
#include "tests/perception/normals/depth_scene.hpp"

namespace quadpips::perception {
namespace {

constexpr double kSpeed = 0.5, kDistance = 2.0, kFrameHz = 30.0, kPropagateHz = 150.0;
// Footprint of the Go2 in the base frame: the feet span about +-0.19 m x +-0.13 m; with margin.
constexpr double kFootHalfX = 0.25, kFootHalfY = 0.15;

math::Pose base_pose(double t, bool trot) {
  const double w2 = 2 * M_PI * 2.0 * t, w4 = 2 * M_PI * 4.0 * t;
  const double x = kSpeed * std::min(t, kDistance / kSpeed);
  if (!trot) return math::Pose{math::Quat::Identity(), Eigen::Vector3d(x, 0.0, 0.287)};
  return math::Pose{math::quat_from_rpy(0.026 * std::sin(w2), 0.017 * std::sin(w4 + 1.0), 0.026 * std::sin(w2 + 0.5)),
                    Eigen::Vector3d(x, 0.01 * std::sin(w2), 0.287 + 0.008 * std::sin(w4))};
}

struct Retention {
  std::size_t pixels = 0, valid = 0, observed = 0;
  std::size_t stored = 0;  // pixels holding a stored point (valid before publication's gap filling)
  double fraction() const { return pixels ? static_cast<double>(valid) / static_cast<double>(pixels) : 0.0; }
};

// Floor pixels whose ground point (ground at z = 0) lies under the footprint at world_T_base.
Retention footprint_retention(const msg::EgocanFloorImage& img, const SurfaceView& low, const math::Pose& world_T_base) {
  Retention r;
  const math::Pose E = msg::to_pose(img.world_T_egocan);
  const double h = E.translation.z();  // |y| of the ground: E's y axis is vertical
  const math::Pose base_T_world = world_T_base.inverse();
  const double c = 0.5 * img.size;
  for (int v = 0; v < img.size; ++v) {
    for (int u = 0; u < img.size; ++u) {
      const Eigen::Vector3d pE((u + 0.5 - c) / img.f_low * h, h, (v + 0.5 - c) / img.f_low * h);
      const Eigen::Vector3d pb = base_T_world * (E * pE);
      if (std::fabs(pb.x()) > kFootHalfX || std::fabs(pb.y()) > kFootHalfY) continue;
      const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(img.size) + static_cast<std::size_t>(u);
      ++r.pixels;
      r.valid += (img.flags[i] & msg::floor_flags::kValid) ? 1u : 0u;
      r.observed += (img.flags[i] & msg::floor_flags::kObserved) ? 1u : 0u;
      r.stored += low.valid(i) ? 1u : 0u;
    }
  }
  return r;
}

struct WalkResult {
  Retention final_;
  double min_last_second = 1.0;
  Retention first;
};

void walk(bool trot, std::vector<WalkResult>& out, const std::vector<AttritionFix>& fixes) {
  testing::DepthScene scene;
  scene.add_ground(0.0);
  std::vector<std::unique_ptr<EgocanPipeline>> pipes;
  for (AttritionFix fix : fixes) {
    EgocanSettings st;
    st.egocan.attrition_fix = fix;
    pipes.push_back(std::make_unique<EgocanPipeline>(st, testing::go2_base_T_camera()));
  }
  out.assign(fixes.size(), WalkResult{});
  auto raw = std::make_unique<msg::DepthImage>();
  auto img = std::make_unique<msg::EgocanFloorImage>();
  const int ticks = static_cast<int>(std::lround(kDistance / kSpeed * kPropagateHz));
  const int per_frame = static_cast<int>(std::lround(kPropagateHz / kFrameHz));
  for (int j = 0; j <= ticks; ++j) {
    const double t = j / kPropagateHz;
    const math::Pose world_T_base = base_pose(t, trot);
    msg::BaseState bs;
    bs.valid = true;
    bs.t_sample = from_seconds(t);
    bs.world_T_base = msg::to_data(world_T_base);
    for (auto& p : pipes) p->on_base_state(bs);
    if (j % per_frame != 0) continue;
    testing::NoiseModel noise;
    noise.enabled = true;
    noise.seed = static_cast<std::uint32_t>(j + 1);
    testing::render_depth(scene, world_T_base * testing::go2_base_T_camera(), testing::CameraModel{}, *raw,
                          nullptr, &noise, 0.0f);
    raw->t_sample = bs.t_sample;
    for (std::size_t k = 0; k < pipes.size(); ++k) {
      pipes[k]->on_depth_frame(*raw);
      pipes[k]->publish_floor(*img);
      const Retention r = footprint_retention(*img, pipes[k]->egocan().surface(Surface::kLowerCap), world_T_base);
      if (j == 0) out[k].first = r;
      if (t >= kDistance / kSpeed - 1.0) out[k].min_last_second = std::min(out[k].min_last_second, r.fraction());
      if (j == ticks) out[k].final_ = r;
    }
  }
}

const char* name_of(AttritionFix f) {
  return f == AttritionFix::kSplat ? "splat" : f == AttritionFix::kSubpixel ? "subpixel" : "off (paper)";
}

TEST(EgocanWalk, FootprintStaysValid) {
  const std::vector<AttritionFix> fixes{AttritionFix::kSplat, AttritionFix::kSubpixel, AttritionFix::kOff};
  std::printf("[egocan] retention under the footprint after a 2 m walk at 0.5 m/s (30 Hz frames, 150 Hz "
              "propagation), fraction of floor-cap pixels valid:\n");
  for (bool trot : {true, false}) {
    std::vector<WalkResult> res;
    walk(trot, res, fixes);
    for (std::size_t k = 0; k < fixes.size(); ++k) {
      const WalkResult& r = res[k];
      const double px = static_cast<double>(r.final_.pixels);
      std::printf("[egocan]   %-9s motion, attrition_fix %-11s: at the end %.1f%% (%zu of %zu px; stored points "
                  "%.1f%%), lowest in the last second %.1f%%, observed %.1f%%\n",
                  trot ? "trot-like" : "straight", name_of(fixes[k]), 100 * r.final_.fraction(), r.final_.valid,
                  r.final_.pixels, 100.0 * static_cast<double>(r.final_.stored) / px, 100 * r.min_last_second,
                  100.0 * static_cast<double>(r.final_.observed) / px);
      ASSERT_GT(r.final_.pixels, 3000u);
      // Standing at the start: the ground under the robot was never seen.
      EXPECT_EQ(r.first.observed, 0u);
      EXPECT_EQ(r.first.valid, 0u);
      if (fixes[k] == AttritionFix::kSplat) {
        EXPECT_GE(r.final_.fraction(), 0.95);
        EXPECT_GE(r.min_last_second, 0.95);
        EXPECT_EQ(r.final_.observed, r.final_.pixels);
      }
    }
  }
}

}  // namespace
}  // namespace quadpips::perception
