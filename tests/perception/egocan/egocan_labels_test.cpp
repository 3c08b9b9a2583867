// Asynchronous steppability labels in the egocan (issue 8 item 3): frames arrive at 30 Hz without
// labels, labels at 5 Hz for an older frame. (1) An unlabelled fresher look at the same surface
// keeps a pixel's label; another surface (an object moved in) starts unknown. (2) The labels of
// an older frame applied after the robot moved (apply_labels, with that frame's own pose) land on
// the pixels they would have had if the frame had been inserted with its labels at the time, and
// on the world positions the labels were made for (a label pattern fixed to the world: the
// oracle). (3) No heap allocation in insert / apply / publish.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "common/config/config.hpp"
#include "common/testing/alloc_counter.hpp"
#include "perception/egocan/egocan.hpp"
#include "tests/perception/normals/depth_scene.hpp"

namespace quadpips::perception {
namespace {

using testing::DepthScene;

constexpr auto kUnknown = static_cast<std::uint8_t>(msg::Steppability::kUnknown);

// The model-sized camera (640 x 480 decimated by 2 twice, as StepDepthConditioner does).
testing::CameraModel model_camera() {
  testing::CameraModel c;
  c.width = 160;
  c.height = 120;
  c.fx = c.fy = 382.6 / 4;
  c.cx = ((319.5 - 0.5) / 2 - 0.5) / 2;
  c.cy = ((239.5 - 0.5) / 2 - 0.5) / 2;
  return c;
}

// A label fixed to the world: 0.4 m squares of the three known classes.
std::uint8_t world_label(const Eigen::Vector3d& w) {
  const long k = static_cast<long>(std::floor(w.x() / 0.4)) + static_cast<long>(std::floor(w.y() / 0.4));
  return static_cast<std::uint8_t>(1 + ((k % 3) + 3) % 3);
}

// Labels of a frame from the world pattern at each valid pixel's point.
void pattern_labels(const msg::DepthImage& d, msg::LabelImage& out) {
  out.t_sample = d.t_sample;
  out.width = d.width;
  out.height = d.height;
  const math::Pose wTc = msg::to_pose(d.world_T_camera);
  for (int v = 0; v < d.height; ++v) {
    for (int u = 0; u < d.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v * d.width + u);
      const float z = d.depth[i];
      if (!(z == z)) {
        out.label[i] = kUnknown;
        continue;
      }
      const double zd = z;
      const Eigen::Vector3d pc((u - static_cast<double>(d.cx)) / static_cast<double>(d.fx) * zd,
                               (v - static_cast<double>(d.cy)) / static_cast<double>(d.fy) * zd, zd);
      out.label[i] = world_label(wTc * pc);
    }
  }
}

// Lower-cap points: world position and label.
template <typename F>
void for_floor_points(const LeggedEgocan& ego, F&& f) {
  const SurfaceView low = ego.surface(Surface::kLowerCap);
  const math::Pose& E = ego.world_T_egocan();
  for (std::size_t i = 0; i < static_cast<std::size_t>(low.width * low.height); ++i) {
    if (!low.valid(i)) continue;
    const auto& p = low.pixel[i].p;
    f(i, E * Eigen::Vector3d(p[0], p[1], p[2]), low.pixel[i].label);
  }
}

std::size_t known_floor(const LeggedEgocan& ego) {
  std::size_t n = 0;
  for_floor_points(ego, [&](std::size_t, const Eigen::Vector3d&, std::uint8_t l) { n += l != kUnknown ? 1u : 0u; });
  return n;
}

struct Frames {
  std::unique_ptr<msg::DepthImage> full = std::make_unique<msg::DepthImage>();
  std::unique_ptr<msg::DepthImage> small = std::make_unique<msg::DepthImage>();
  std::unique_ptr<msg::LabelImage> labels = std::make_unique<msg::LabelImage>();
};

void render(const DepthScene& s, const math::Pose& cam, TimeNs t, Frames& f) {
  testing::render_depth(s, cam, testing::CameraModel{}, *f.full);
  testing::render_depth(s, cam, model_camera(), *f.small);
  f.full->t_sample = f.small->t_sample = t;
  pattern_labels(*f.small, *f.labels);
}

TEST(EgocanLabels, UnlabelledFresherFrameKeepsTheSameSurfacesLabels) {
  DepthScene ground;
  ground.add_ground(0.0);
  // A box moved in: 8 cm tall (|y| 25 % less than the floor's: another surface).
  DepthScene with_box = ground;
  with_box.add_box(math::Pose{math::Quat::Identity(), Eigen::Vector3d(0.65, 0.0, 0.04)},
                   Eigen::Vector3d(0.15, 0.15, 0.04));
  const math::Pose cam0 = testing::go2_world_T_camera(0.0, 0.0, 0.0);
  Frames f;
  render(ground, cam0, 0, f);
  LeggedEgocan ego(EgocanConfig{});
  ego.insert(*f.full, nullptr, f.labels.get(), cam0);
  const std::size_t labelled = known_floor(ego);
  ASSERT_GT(labelled, 10000u);
  EXPECT_EQ(labelled, ego.valid_count(Surface::kLowerCap));

  // The robot walks on 6 cm and turns a little; the new frames carry no labels.
  for (int k = 1; k <= 3; ++k) {
    const math::Pose cam = testing::go2_world_T_camera(0.02 * k, 0.0, 0.02 * k);
    render(ground, cam, k * 33 * kNsPerMs, f);
    ego.propagate(LeggedEgocan::egocan_frame(cam), f.full->t_sample);
    ego.insert(*f.full, nullptr, nullptr, cam);
  }
  const std::size_t kept = known_floor(ego);
  std::printf("labelled floor points %zu; after 3 unlabelled frames %zu known of %zu valid\n", labelled, kept,
              ego.valid_count(Surface::kLowerCap));
  // Only the strip newly seen at the far edge is unknown.
  EXPECT_GT(static_cast<double>(kept), 0.98 * static_cast<double>(labelled));
  // ... and each kept label is still the one the pattern gives its world position.
  std::size_t right = 0, n = 0;
  for_floor_points(ego, [&](std::size_t, const Eigen::Vector3d& w, std::uint8_t l) {
    if (l == kUnknown) return;
    ++n;
    right += l == world_label(w) ? 1u : 0u;
  });
  EXPECT_GT(static_cast<double>(right), 0.97 * static_cast<double>(n));

  // The box moved in, seen without labels from the same pose: its top is another surface and
  // starts unknown; the floor around it keeps its labels.
  std::vector<std::uint8_t> before(256u * 256u, kUnknown);
  for_floor_points(ego, [&](std::size_t i, const Eigen::Vector3d&, std::uint8_t l) { before[i] = l; });
  const math::Pose cam3 = testing::go2_world_T_camera(0.06, 0.0, 0.06);
  render(with_box, cam3, 4 * 33 * kNsPerMs, f);
  ego.insert(*f.full, nullptr, nullptr, cam3);
  std::size_t top = 0, top_unknown = 0, floor = 0, floor_known = 0;
  for_floor_points(ego, [&](std::size_t i, const Eigen::Vector3d& w, std::uint8_t l) {
    const bool over_box = std::fabs(w.x() - 0.65) < 0.13 && std::fabs(w.y()) < 0.13;
    if (w.z() > 0.07 && over_box) {
      ++top;
      top_unknown += l == kUnknown ? 1u : 0u;
    } else if (std::fabs(w.z()) < 0.01 && before[i] != kUnknown &&
               (std::fabs(w.x() - 0.65) > 0.25 || std::fabs(w.y()) > 0.25)) {
      ++floor;
      floor_known += l == before[i] ? 1u : 0u;
    }
  });
  std::printf("box top points %zu (unknown %zu); floor away from it %zu (known %zu)\n", top, top_unknown, floor,
              floor_known);
  ASSERT_GT(top, 500u);
  EXPECT_EQ(top_unknown, top);
  ASSERT_GT(floor, 4000u);
  EXPECT_GT(static_cast<double>(floor_known), 0.99 * static_cast<double>(floor));
}

// Floor labels of b against the reference a (the same geometry), on the pixels a labelled: the
// share with the same label (b unknown counts against it), and per class IoU there.
struct Comparison {
  std::size_t both_valid = 0, a_known = 0, b_known = 0, agree = 0;
  std::array<double, 3> iou{};
  double mean_iou = 0;
};

Comparison compare(const LeggedEgocan& a, const LeggedEgocan& b) {
  const SurfaceView la = a.surface(Surface::kLowerCap), lb = b.surface(Surface::kLowerCap);
  Comparison c;
  std::array<std::size_t, 3> inter{}, uni{};
  for (std::size_t i = 0; i < static_cast<std::size_t>(la.width * la.height); ++i) {
    if (!la.valid(i) || !lb.valid(i)) continue;
    ++c.both_valid;
    const std::uint8_t x = la.pixel[i].label, y = lb.pixel[i].label;
    c.b_known += y != kUnknown ? 1u : 0u;
    if (x == kUnknown) continue;
    ++c.a_known;
    c.agree += x == y ? 1u : 0u;
    for (std::uint8_t k = 1; k <= 3; ++k) {
      inter[k - 1u] += (x == k && y == k) ? 1u : 0u;
      uni[k - 1u] += (x == k || y == k) ? 1u : 0u;
    }
  }
  for (std::size_t k = 0; k < 3; ++k) {
    c.iou[k] = uni[k] ? static_cast<double>(inter[k]) / static_cast<double>(uni[k]) : 1.0;
    c.mean_iou += c.iou[k] / 3.0;
  }
  return c;
}

TEST(EgocanLabels, OlderFramesLabelsAppliedAfterTheRobotMovedLandOnTheRightPixels) {
  DepthScene s;
  s.add_ground(0.0);
  s.add_box(math::Pose{math::Quat::Identity(), Eigen::Vector3d(0.8, 0.25, 0.05)}, Eigen::Vector3d(0.2, 0.15, 0.05));
  s.add_box(math::Pose{math::Quat::Identity(), Eigen::Vector3d(1.1, -0.3, 0.08)}, Eigen::Vector3d(0.15, 0.2, 0.08));
  const math::Pose cam0 = testing::go2_world_T_camera(0.0, 0.0, 0.0);
  Frames f0;
  render(s, cam0, 0, f0);
  // A: the frame inserted with its labels at the time. B: inserted unlabelled, its labels applied
  // 0.5 s later, after 15 more unlabelled frames while the robot walked 0.3 m and turned 13 deg.
  LeggedEgocan a(EgocanConfig{}), b(EgocanConfig{});
  a.insert(*f0.full, nullptr, f0.labels.get(), cam0);
  b.insert(*f0.full, nullptr, nullptr, cam0);
  Frames f;
  TimeNs t = 0;
  for (int k = 1; k <= 15; ++k) {
    for (int j = 1; j <= 6; ++j) {  // the 200 Hz propagation between 30 Hz frames
      const double x = (k - 1 + j / 6.0);
      const math::Pose cam = testing::go2_world_T_camera(0.02 * x, 0.004 * x, 0.015 * x);
      t += 33 * kNsPerMs / 6;
      a.propagate(LeggedEgocan::egocan_frame(cam), t);
      b.propagate(LeggedEgocan::egocan_frame(cam), t);
    }
    const math::Pose cam = testing::go2_world_T_camera(0.02 * k, 0.004 * k, 0.015 * k);
    render(s, cam, t, f);
    a.insert(*f.full, nullptr, nullptr, cam);
    b.insert(*f.full, nullptr, nullptr, cam);
  }
  ASSERT_EQ(known_floor(b), 0u);
  const std::size_t n = b.apply_labels(*f0.small, *f0.labels, cam0);
  EXPECT_EQ(n, b.last_stats().labelled);
  const Comparison c = compare(a, b);
  // The oracle: the label the pattern gives a point's world position.
  auto oracle = [](const LeggedEgocan& e) {
    std::size_t right = 0, known = 0;
    for_floor_points(e, [&](std::size_t, const Eigen::Vector3d& w, std::uint8_t l) {
      if (l == kUnknown) return;
      ++known;
      right += l == world_label(w) ? 1u : 0u;
    });
    return known ? static_cast<double>(right) / static_cast<double>(known) : 0.0;
  };
  const double agreement = static_cast<double>(c.agree) / static_cast<double>(c.a_known);
  const double oracle_a = oracle(a), oracle_b = oracle(b);
  std::printf("floor: %zu valid; labelled at insert %zu, applied later %zu (%zu points labelled in all "
              "images, %zu in the frame's view); on the pixels labelled at insert: agreement %.4f, IoU %.4f "
              "%.4f %.4f (mean %.4f); labels matching the world pattern: at insert %.4f, applied %.4f\n",
              c.both_valid, c.a_known, c.b_known, n, b.last_stats().label_tested, agreement, c.iou[0], c.iou[1],
              c.iou[2], c.mean_iou, oracle_a, oracle_b);
  ASSERT_GT(c.a_known, 10000u);
  EXPECT_GE(c.b_known, c.a_known);  // the frame's view holds newer points of its surfaces too
  EXPECT_GE(agreement, 0.95);
  // Per class IoU is bounded by the reference's own errors (it matches the pattern at 97.5 %: label
  // pixels span up to 12 cm of floor far away), doubled: reported, loosely asserted.
  for (double iou : c.iou) EXPECT_GE(iou, 0.8);
  EXPECT_GE(oracle_b, 0.95);
  EXPECT_GE(oracle_b, oracle_a - 0.01);  // as right as inserting with the labels at the time

  // The message payload gives the same labels.
  auto frame = std::make_unique<msg::StepLabelFrame>();
  frame->t_sample = f0.small->t_sample;
  frame->width = f0.small->width;
  frame->height = f0.small->height;
  frame->fx = f0.small->fx;
  frame->fy = f0.small->fy;
  frame->cx = f0.small->cx;
  frame->cy = f0.small->cy;
  frame->world_T_camera = msg::to_data(cam0);
  std::copy(f0.small->depth.begin(), f0.small->depth.begin() + 160 * 120, frame->depth.begin());
  std::copy(f0.labels->label.begin(), f0.labels->label.begin() + 160 * 120, frame->label.begin());
  EXPECT_EQ(b.apply_labels(*frame), n);

  // Labels never move, add or remove points.
  const std::size_t valid = b.valid_count(Surface::kLowerCap);
  EXPECT_EQ(valid, a.valid_count(Surface::kLowerCap));
  EXPECT_EQ(b.valid_count(Surface::kCylinder), a.valid_count(Surface::kCylinder));

  // The control: on an egocan holding only the newest frame, the labels placed with the current
  // pose instead of the frame's own land on the wrong places.
  const math::Pose cam15 = testing::go2_world_T_camera(0.3, 0.06, 0.225);
  LeggedEgocan c_right(EgocanConfig{}), c_wrong(EgocanConfig{});
  c_right.insert(*f.full, nullptr, nullptr, cam15);
  c_wrong.insert(*f.full, nullptr, nullptr, cam15);
  c_right.apply_labels(*f0.small, *f0.labels, cam0);
  c_wrong.apply_labels(*f0.small, *f0.labels, cam15);
  std::printf("newest frame only: labels placed with the frame's pose match the pattern %.4f (%zu), with the "
              "current pose %.4f (%zu)\n",
              oracle(c_right), known_floor(c_right), oracle(c_wrong), known_floor(c_wrong));
  EXPECT_GE(oracle(c_right), 0.95);
  EXPECT_LT(oracle(c_wrong), 0.6);
}

TEST(EgocanLabels, PipelineAppliesOnlyFreshLabels) {
  DepthScene s;
  s.add_ground(0.0);
  const math::Pose cam0 = testing::go2_world_T_camera(0.0, 0.0, 0.0);
  Frames f;
  render(s, cam0, 0, f);
  auto frame = std::make_unique<msg::StepLabelFrame>();
  frame->width = 160;
  frame->height = 120;
  frame->fx = f.small->fx;
  frame->fy = f.small->fy;
  frame->cx = f.small->cx;
  frame->cy = f.small->cy;
  frame->world_T_camera = msg::to_data(cam0);
  std::copy(f.small->depth.begin(), f.small->depth.begin() + 160 * 120, frame->depth.begin());
  std::copy(f.labels->label.begin(), f.labels->label.begin() + 160 * 120, frame->label.begin());
  EgocanSettings st;
  st.label_max_age_s = 0.5;
  EgocanPipeline pipe(st, testing::go2_base_T_camera());
  EXPECT_FALSE(pipe.on_step_labels(*frame));  // nothing inserted yet
  pipe.on_depth_frame(*f.full);
  pipe.egocan().propagate(LeggedEgocan::egocan_frame(cam0), 600 * kNsPerMs);
  frame->t_sample = 0;  // 0.6 s old
  EXPECT_FALSE(pipe.on_step_labels(*frame));
  EXPECT_EQ(known_floor(pipe.egocan()), 0u);
  frame->t_sample = 200 * kNsPerMs;  // 0.4 s old
  EXPECT_TRUE(pipe.on_step_labels(*frame));
  EXPECT_GT(known_floor(pipe.egocan()), 10000u);
}

TEST(EgocanLabels, NoHeapAllocationInInsertApplyPublish) {
  DepthScene s;
  s.add_ground(0.0);
  s.add_box(math::Pose{math::Quat::Identity(), Eigen::Vector3d(0.8, 0.0, 0.05)}, Eigen::Vector3d(0.2, 0.15, 0.05));
  const math::Pose cam0 = testing::go2_world_T_camera(0.0, 0.0, 0.0);
  const math::Pose cam1 = testing::go2_world_T_camera(0.05, 0.0, 0.03);
  Frames f0, f1;
  render(s, cam0, 0, f0);
  render(s, cam1, 33 * kNsPerMs, f1);
  auto frame = std::make_unique<msg::StepLabelFrame>();
  frame->width = 160;
  frame->height = 120;
  frame->fx = f0.small->fx;
  frame->fy = f0.small->fy;
  frame->cx = f0.small->cx;
  frame->cy = f0.small->cy;
  frame->world_T_camera = msg::to_data(cam0);
  std::copy(f0.small->depth.begin(), f0.small->depth.begin() + 160 * 120, frame->depth.begin());
  std::copy(f0.labels->label.begin(), f0.labels->label.begin() + 160 * 120, frame->label.begin());
  auto img = std::make_unique<msg::EgocanFloorImage>();
  LeggedEgocan ego(EgocanConfig{});
  auto cycle = [&] {
    ego.insert(*f0.full, nullptr, nullptr, cam0);
    ego.propagate(LeggedEgocan::egocan_frame(cam1), 33 * kNsPerMs);
    ego.insert(*f1.full, nullptr, f1.labels.get(), cam1);
    ego.apply_labels(*f0.small, *f0.labels, cam0);
    ego.apply_labels(*frame);
    ego.publish_floor(*img);
    ego.propagate(LeggedEgocan::egocan_frame(cam0), 66 * kNsPerMs);
  };
  cycle();  // warm-up
  quadpips::testing::AllocationCounter c;
  for (int k = 0; k < 3; ++k) cycle();
  EXPECT_EQ(c.count(), 0u);
}

TEST(EgocanLabels, LabelSettingsFromYaml) {
  const EgocanSettings d = egocan_settings_from_yaml(config::Node::load_string("{}", "e.yaml"));
  EXPECT_FLOAT_EQ(d.egocan.label_tolerance, 0.03f);
  EXPECT_DOUBLE_EQ(d.label_max_age_s, 0.5);
  const EgocanSettings e = egocan_settings_from_yaml(
      config::Node::load_string("label_tolerance: 0.05\nlabel_max_age_s: 0.3\n", "perception.yaml"));
  EXPECT_FLOAT_EQ(e.egocan.label_tolerance, 0.05f);
  EXPECT_DOUBLE_EQ(e.label_max_age_s, 0.3);
  try {
    egocan_settings_from_yaml(config::Node::load_string("label_tolerance: 2\n", "perception.yaml"));
    ADD_FAILURE() << "accepted label_tolerance 2";
  } catch (const config::ConfigError& err) {
    EXPECT_NE(std::string(err.what()).find("perception.yaml:1: key 'label_tolerance'"), std::string::npos)
        << err.what();
  }
}

}  // namespace
}  // namespace quadpips::perception
