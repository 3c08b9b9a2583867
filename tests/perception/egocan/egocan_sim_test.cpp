// The legged egocan's must-shows on the simulator's own frames (issue "Legged egocan"): depth
// rendered by sim_stub's DepthCamera on the benchmark worlds (config/worlds/go2) with the
// simulator's sensor noise model (range noise sigma = 0.5 mm + 1.5 mm/m^2 z^2, edge dropout,
// holes, pixel dropout, 1 mm quantisation), ground truth from the world's geometry.
//   - normals: ours beside OpenCV's FALS (cv::rgbd::RgbdNormals) on the same noisy frames and
//     pixels, and the noise-free accuracy, on flat ground, stairs, a ramp and stepping stones;
//   - retention: the floor image's pixels under the footprint while the Go2 walks 2 m at 0.5 m/s
//     (30 Hz frames, 150 Hz propagation) over flat ground and up the stairs, with and without
//     the attrition fix.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "perception/egocan/egocan.hpp"
#include "perception/normals/normals.hpp"
#include "tests/perception/egocan/sim_frames.hpp"
#include "tests/perception/normals/depth_scene.hpp"

namespace quadpips::perception {
namespace {

namespace sf = quadpips::testing::simframes;

// ---------------------------------------------------------------- normals

// True camera-frame normals (toward the camera) of a noise-free frame, from the face each pixel's
// point lies on; NaN on misses and within 1 cm of a face edge (where a 5 x 5 window straddles two
// faces and no estimator is expected to be right).
void true_normals(const sf::SimWorld& w, const msg::DepthImage& clean, NormalImage& truth) {
  const math::Pose T = msg::to_pose(clean.world_T_camera);
  const Eigen::Matrix3d R = T.rotation.toRotationMatrix();
  truth.width = clean.width;
  truth.height = clean.height;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < clean.height; ++v) {
    for (int u = 0; u < clean.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(clean.width) + static_cast<std::size_t>(u);
      truth.n[i] = {nan, nan, nan};
      const double z = clean.depth[i];
      if (!(z > 0)) continue;
      const Eigen::Vector3d pc((u - static_cast<double>(clean.cx)) / static_cast<double>(clean.fx) * z,
                               (v - static_cast<double>(clean.cy)) / static_cast<double>(clean.fy) * z, z);
      const Eigen::Vector3d pw = T * pc;
      const int k = w.entry_at(pw, 2e-3);
      Eigen::Vector3d n;
      double edge = 0;
      if (k < 0 || !w.face_normal(k, pw, n, edge) || edge < 0.01) continue;
      Eigen::Vector3d nc = R.transpose() * n;
      if (nc.dot(pc) > 0) nc = -nc;
      truth.n[i] = {static_cast<float>(nc.x()), static_cast<float>(nc.y()), static_cast<float>(nc.z())};
    }
  }
}

std::vector<double> errors(const NormalImage& a, const NormalImage& truth, const NormalImage* also = nullptr) {
  std::vector<double> e;
  const std::size_t n = static_cast<std::size_t>(truth.width) * static_cast<std::size_t>(truth.height);
  for (std::size_t i = 0; i < n; ++i) {
    if (!a.valid(i) || !truth.valid(i) || (also && !also->valid(i))) continue;
    e.push_back(testing::angle_deg(Eigen::Vector3d(a.n[i][0], a.n[i][1], a.n[i][2]),
                                   Eigen::Vector3d(truth.n[i][0], truth.n[i][1], truth.n[i][2])));
  }
  return e;
}

struct NormalsView {
  std::string world;
  double x, y, yaw;
};

TEST(EgocanSimFrames, NormalsNoWorseThanOpenCvFalsOnSimulatorNoise) {
  const std::vector<NormalsView> views = {
      {"flat", 0.0, 0.0, 0.0},          {"flat", 1.0, 0.3, 0.5},
      {"stairs", 0.2, 0.0, 0.0},        {"stairs", 1.0, 0.1, 0.2},
      {"ramp", 0.3, 0.0, 0.0},          {"ramp", 1.2, 0.0, -0.3},
      {"ramped_stepping_stones", 1.5, 0.0, 0.0}, {"ramped_stepping_stones", 1.9, 0.05, 0.1},
  };
  auto clean = std::make_unique<msg::DepthImage>();
  auto noisy = std::make_unique<msg::DepthImage>();
  auto truth = std::make_unique<NormalImage>();
  auto ours_out = std::make_unique<NormalImage>();
  auto fals_out = std::make_unique<NormalImage>();
  auto paper_out = std::make_unique<NormalImage>();
  NormalEstimator ours(NormalsConfig{});  // radius 2: a 5 x 5 window, as FALS's default
  NormalsConfig paper_cfg;
  paper_cfg.radius = 0;
  NormalEstimator paper(paper_cfg);
  std::unique_ptr<testing::OpenCvFals> fals;
  std::vector<double> all_ours, all_fals, all_paper;
  std::printf("[normals-sim] simulator frames (sim_stub DepthCamera noise model), median angular error, deg\n");
  std::printf("[normals-sim]   world                   x     y    yaw |  noise-free ours | noisy: ours(r=2)  FALS(w=5)"
              "  paper fwd-diff(r=0) | pixels\n");
  std::string loaded;
  std::unique_ptr<sf::SimWorld> w;
  std::uint64_t seed = 11;
  for (const NormalsView& nv : views) {
    if (nv.world != loaded) {
      w = std::make_unique<sf::SimWorld>("go2", nv.world);
      loaded = nv.world;
    }
    if (!fals) {
      const auto& k = w->intrinsics();
      fals = std::make_unique<testing::OpenCvFals>(k.width, k.height, static_cast<float>(k.fx), static_cast<float>(k.fy),
                                                   static_cast<float>(k.cx), static_cast<float>(k.cy), 5);
    }
    const math::Pose cam = w->base_at(nv.x, nv.y, nv.yaw) * w->base_T_camera();
    w->render(cam, false, seed, *clean, nullptr);
    w->render(cam, true, seed++, *noisy, nullptr);
    true_normals(*w, *clean, *truth);
    // Noise-free: our estimator against the geometry.
    ours.compute(*clean, *ours_out);
    const auto e_clean = errors(*ours_out, *truth);
    ASSERT_GT(e_clean.size(), 50000u) << nv.world;
    EXPECT_LT(testing::median(e_clean), 1.0) << nv.world;
    // Noisy: the same frame through both estimators, compared on the pixels both keep.
    ours.compute(*noisy, *ours_out);
    fals->compute(*noisy, *fals_out);
    paper.compute(*noisy, *paper_out);
    const auto eo = errors(*ours_out, *truth, fals_out.get());
    const auto ef = errors(*fals_out, *truth, ours_out.get());
    const auto ep = errors(*paper_out, *truth);
    ASSERT_EQ(eo.size(), ef.size());
    ASSERT_GT(eo.size(), 30000u) << nv.world;
    std::printf("[normals-sim]   %-22s %4.1f %5.2f %5.2f |  %8.3f        |  %8.3f        %8.3f   %8.3f           | %zu\n",
                nv.world.c_str(), nv.x, nv.y, nv.yaw, testing::median(e_clean), testing::median(eo),
                testing::median(ef), testing::median(ep), eo.size());
    EXPECT_LE(testing::median(eo), testing::median(ef) + 0.01) << nv.world << " x " << nv.x;
    all_ours.insert(all_ours.end(), eo.begin(), eo.end());
    all_fals.insert(all_fals.end(), ef.begin(), ef.end());
    all_paper.insert(all_paper.end(), ep.begin(), ep.end());
  }
  std::printf("[normals-sim]   all views: median ours %.3f, FALS %.3f, paper fwd-diff %.3f deg; p90 ours %.3f, "
              "FALS %.3f deg\n",
              testing::median(all_ours), testing::median(all_fals), testing::median(all_paper),
              testing::percentile(all_ours, 0.9), testing::percentile(all_fals, 0.9));
  EXPECT_LE(testing::median(all_ours), testing::median(all_fals) + 0.01);
}

// ---------------------------------------------------------------- retention

constexpr double kSpeed = 0.5, kDistance = 2.0, kFrameHz = 30.0, kPropagateHz = 150.0;
// The Go2's footprint in the base frame: feet at about +-0.19 m x +-0.13 m; with margin.
constexpr double kFootHalfX = 0.25, kFootHalfY = 0.15;

// The walking base at time t: along +x from the world's start over the terrain (sf::base_at:
// height and pitch from the feet's support), with a trot's torso motion on top (bob 8 mm at 4 Hz,
// sway 1 cm and roll / yaw 1.5 deg at 2 Hz, pitch 1 deg at 4 Hz).
math::Pose walking_base(const sf::SimWorld& w, double t) {
  const double w2 = 2 * M_PI * 2.0 * t, w4 = 2 * M_PI * 4.0 * t;
  const double x = w.world().start.x + kSpeed * std::min(t, kDistance / kSpeed);
  const math::Pose terrain = w.base_at(x, w.world().start.y, 0.0);
  const math::Pose trot{math::quat_from_rpy(0.026 * std::sin(w2), 0.017 * std::sin(w4 + 1.0), 0.026 * std::sin(w2 + 0.5)),
                        Eigen::Vector3d(0.0, 0.01 * std::sin(w2), 0.008 * std::sin(w4))};
  return math::Pose{terrain.rotation * trot.rotation, terrain.translation + trot.translation};
}

struct Retention {
  std::size_t pixels = 0, valid = 0, observed = 0, stored = 0;
  double fraction() const { return pixels ? static_cast<double>(valid) / static_cast<double>(pixels) : 0.0; }
};

// Floor pixels whose ray (from E's origin through the pixel centre) meets the true terrain under
// the footprint at world_T_base (every pipeline shares E: it is the camera's egocan frame).
std::vector<std::size_t> footprint_pixels(const sf::SimWorld& w, const msg::EgocanFloorImage& img,
                                          const math::Pose& world_T_base) {
  std::vector<std::size_t> out;
  const math::Pose E = msg::to_pose(img.world_T_egocan);
  const math::Pose base_T_world = world_T_base.inverse();
  const double c = 0.5 * img.size;
  for (int v = 0; v < img.size; ++v) {
    for (int u = 0; u < img.size; ++u) {
      const Eigen::Vector3d d = E.rotation * Eigen::Vector3d((u + 0.5 - c) / img.f_low, 1.0, (v + 0.5 - c) / img.f_low);
      const sim::RayHit h = w.terrain().ray(E.translation, d);
      if (h.distance < 0) continue;
      const Eigen::Vector3d pb = base_T_world * (E.translation + h.distance * d);
      if (std::fabs(pb.x()) > kFootHalfX || std::fabs(pb.y()) > kFootHalfY) continue;
      out.push_back(static_cast<std::size_t>(v) * static_cast<std::size_t>(img.size) + static_cast<std::size_t>(u));
    }
  }
  return out;
}

Retention retention(const std::vector<std::size_t>& pixels, const msg::EgocanFloorImage& img, const SurfaceView& low) {
  Retention r;
  for (std::size_t i : pixels) {
    ++r.pixels;
    r.valid += (img.flags[i] & msg::floor_flags::kValid) ? 1u : 0u;
    r.observed += (img.flags[i] & msg::floor_flags::kObserved) ? 1u : 0u;
    r.stored += low.valid(i) ? 1u : 0u;
  }
  return r;
}

struct WalkResult {
  Retention first, final_;
  double min_last_second = 1.0;
  double mean_last_second = 0.0;
  int last_second_frames = 0;
};

std::vector<WalkResult> walk(sf::SimWorld& w, const std::vector<AttritionFix>& fixes) {
  std::vector<std::unique_ptr<EgocanPipeline>> pipes;
  for (AttritionFix fix : fixes) {
    EgocanSettings st;
    st.egocan.attrition_fix = fix;
    pipes.push_back(std::make_unique<EgocanPipeline>(st, w.base_T_camera()));
  }
  std::vector<WalkResult> out(fixes.size());
  auto raw = std::make_unique<msg::DepthImage>();
  auto labels = std::make_unique<msg::LabelImage>();
  auto img = std::make_unique<msg::EgocanFloorImage>();
  const int ticks = static_cast<int>(std::lround(kDistance / kSpeed * kPropagateHz));
  const int per_frame = static_cast<int>(std::lround(kPropagateHz / kFrameHz));
  for (int j = 0; j <= ticks; ++j) {
    const double t = j / kPropagateHz;
    const math::Pose world_T_base = walking_base(w, t);
    msg::BaseState bs;
    bs.valid = true;
    bs.t_sample = from_seconds(t);
    bs.world_T_base = msg::to_data(world_T_base);
    for (auto& p : pipes) p->on_base_state(bs);
    if (j % per_frame != 0) continue;
    w.render(world_T_base * w.base_T_camera(), true, static_cast<std::uint64_t>(j + 1), *raw, labels.get(), bs.t_sample);
    const bool measure = j == 0 || j == ticks || t >= kDistance / kSpeed - 1.0;
    std::vector<std::size_t> under;
    for (std::size_t k = 0; k < pipes.size(); ++k) {
      pipes[k]->on_depth_frame(*raw, labels.get());
      if (!measure) continue;
      pipes[k]->publish_floor(*img);
      if (k == 0) under = footprint_pixels(w, *img, world_T_base);
      const Retention r = retention(under, *img, pipes[k]->egocan().surface(Surface::kLowerCap));
      if (j == 0) out[k].first = r;
      if (t >= kDistance / kSpeed - 1.0) {
        out[k].min_last_second = std::min(out[k].min_last_second, r.fraction());
        out[k].mean_last_second += r.fraction();
        ++out[k].last_second_frames;
      }
      if (j == ticks) out[k].final_ = r;
    }
  }
  for (auto& r : out) r.mean_last_second /= std::max(1, r.last_second_frames);
  return out;
}

const char* name_of(AttritionFix f) {
  return f == AttritionFix::kSplat ? "splat" : f == AttritionFix::kSubpixel ? "subpixel" : "off (paper)";
}

TEST(EgocanSimFrames, FootprintRetentionWalkingFlatAndUpTheStairs) {
  const std::vector<AttritionFix> fixes{AttritionFix::kSplat, AttritionFix::kSubpixel, AttritionFix::kOff};
  std::printf("[egocan-sim] retention under the footprint, simulator frames with noise, 2 m at 0.5 m/s (30 Hz "
              "frames, 150 Hz propagation), trot-like torso motion; fraction of floor-cap pixels valid:\n");
  for (const char* world : {"flat", "stairs"}) {
    sf::SimWorld w("go2", world);
    const std::vector<WalkResult> res = walk(w, fixes);
    for (std::size_t k = 0; k < fixes.size(); ++k) {
      const WalkResult& r = res[k];
      const double px = static_cast<double>(r.final_.pixels);
      std::printf("[egocan-sim]   %-6s attrition_fix %-11s: at the end %.1f%% (%zu of %zu px; stored points %.1f%%), "
                  "last second lowest %.1f%% mean %.1f%%, observed %.1f%%\n",
                  world, name_of(fixes[k]), 100 * r.final_.fraction(), r.final_.valid, r.final_.pixels,
                  100.0 * static_cast<double>(r.final_.stored) / px, 100 * r.min_last_second, 100 * r.mean_last_second,
                  100.0 * static_cast<double>(r.final_.observed) / px);
      ASSERT_GT(r.final_.pixels, 3000u) << world;
      // Standing at the start: the ground under the robot was never seen.
      EXPECT_LT(r.first.observed, r.first.pixels / 20) << world;
      if (fixes[k] == AttritionFix::kSplat) {
        EXPECT_GE(r.final_.fraction(), 0.95) << world;
        EXPECT_GE(r.min_last_second, 0.95) << world;
        EXPECT_GE(static_cast<double>(r.final_.observed), 0.99 * px) << world;
      }
    }
  }
}

}  // namespace
}  // namespace quadpips::perception
