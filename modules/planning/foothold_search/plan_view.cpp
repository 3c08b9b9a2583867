#include "common/msg/pose.hpp"
#include "planning/foothold_search/plan_view.hpp"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wsign-conversion"
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wdouble-promotion"
#pragma GCC diagnostic ignored "-Wshadow"
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#pragma GCC diagnostic pop

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "common/math/se3.hpp"

namespace quadpips::planning {

namespace {

using math::Vec3;

struct Frame {
  double x0 = 0, y1 = 0, ppm = 1;
  cv::Point px(double x, double y) const {
    return cv::Point(static_cast<int>(std::lround((x - x0) * ppm)), static_cast<int>(std::lround((y1 - y) * ppm)));
  }
};

cv::Scalar bgr(std::size_t leg) {
  const auto c = leg_colour(leg);
  return cv::Scalar(c[0], c[1], c[2]);
}

}  // namespace

std::array<unsigned char, 3> leg_colour(std::size_t leg) {
  switch (leg) {
    case 0: return {40, 40, 220};    // LF red
    case 1: return {40, 180, 40};    // RF green
    case 2: return {220, 90, 30};    // LH blue
    default: return {0, 150, 255};   // RH orange
  }
}

std::string write_plan_view(const std::string& png_path, const msg::PlanarRegions& regions,
                            const msg::TorsoPath* torso, const msg::FootholdPlan* plan,
                            const PlanViewStyle& style) {
  // Region outlines in world xy, and the extent of everything drawn.
  const std::uint32_t n = std::min<std::uint32_t>(regions.count, msg::kMaxRegions);
  std::vector<std::vector<Vec3>> outlines(n);
  double min_x = std::numeric_limits<double>::max(), min_y = min_x, max_x = -min_x, max_y = -min_x;
  double min_z = min_x, max_z = -min_x;
  auto grow = [&](double x, double y) {
    min_x = std::min(min_x, x);
    max_x = std::max(max_x, x);
    min_y = std::min(min_y, y);
    max_y = std::max(max_y, y);
  };
  for (std::uint32_t i = 0; i < n; ++i) {
    const msg::PlanarRegion& r = regions.regions[i];
    const math::Pose pose = msg::to_pose(r.world_T_region);
    for (std::size_t k = 0; k < r.n_vertices && k < msg::kMaxRegionVertices; ++k) {
      const Vec3 w = pose * Vec3(r.boundary[k][0], r.boundary[k][1], 0.0);
      outlines[i].push_back(w);
      grow(w.x(), w.y());
      min_z = std::min(min_z, w.z());
      max_z = std::max(max_z, w.z());
    }
  }
  if (torso != nullptr) {
    for (std::uint32_t i = 0; i < torso->count && i < msg::kMaxTorsoPath; ++i) {
      grow(torso->poses[i].translation[0], torso->poses[i].translation[1]);
    }
  }
  if (plan != nullptr) {
    for (std::uint32_t s = 0; s < plan->count && s < msg::kMaxStances; ++s) {
      for (std::size_t leg = 0; leg < msg::kLegs; ++leg) grow(plan->stances[s].foot[leg][0], plan->stances[s].foot[leg][1]);
    }
  }
  if (min_x > max_x) return "nothing to draw: no regions, torso path or plan";
  min_x -= style.margin;
  min_y -= style.margin;
  max_x += style.margin;
  max_y += style.margin;
  Frame fr;
  fr.x0 = min_x;
  fr.y1 = max_y;
  fr.ppm = std::min(style.pixels_per_metre, 4000.0 / std::max(max_x - min_x, max_y - min_y));
  const int w = static_cast<int>(std::ceil((max_x - min_x) * fr.ppm)) + 1;
  const int h = static_cast<int>(std::ceil((max_y - min_y) * fr.ppm)) + 1;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));

  // 1 m grid.
  for (double x = std::ceil(min_x); x <= max_x; x += 1.0) {
    cv::line(img, fr.px(x, min_y), fr.px(x, max_y), cv::Scalar(235, 235, 235), 1);
  }
  for (double y = std::ceil(min_y); y <= max_y; y += 1.0) {
    cv::line(img, fr.px(min_x, y), fr.px(max_x, y), cv::Scalar(235, 235, 235), 1);
  }

  // Regions: grey, darker when higher; non-steppable ones hatched red.
  const double dz = std::max(max_z - min_z, 1e-6);
  for (std::uint32_t i = 0; i < n; ++i) {
    if (outlines[i].size() < 3) continue;
    std::vector<cv::Point> poly;
    for (const Vec3& v : outlines[i]) poly.push_back(fr.px(v.x(), v.y()));
    const double zc = regions.regions[i].world_T_region.translation[2];
    const int grey = 215 - static_cast<int>(std::lround(95.0 * (zc - min_z) / dz));
    const bool steppable = regions.regions[i].label == msg::Steppability::kSteppable;
    const cv::Scalar fill = steppable ? cv::Scalar(grey, grey, grey) : cv::Scalar(190, 190, 240);
    cv::fillConvexPoly(img, poly, fill, cv::LINE_AA);
    cv::polylines(img, poly, true, cv::Scalar(120, 120, 120), 1, cv::LINE_AA);
  }

  // Torso path: a magenta polyline with a heading tick per pose; q_LG as a ring.
  if (torso != nullptr && torso->count > 0) {
    const int tick = std::max(3, static_cast<int>(0.08 * fr.ppm));
    for (std::uint32_t i = 0; i < torso->count && i < msg::kMaxTorsoPath; ++i) {
      const math::Pose p = msg::to_pose(torso->poses[i]);
      const cv::Point c = fr.px(p.translation.x(), p.translation.y());
      if (i > 0) {
        const math::Pose q = msg::to_pose(torso->poses[i - 1]);
        cv::line(img, fr.px(q.translation.x(), q.translation.y()), c, cv::Scalar(180, 0, 180), 2, cv::LINE_AA);
      }
      const double yaw = math::yaw_of(p.rotation);
      const cv::Point e(c.x + static_cast<int>(std::lround(tick * std::cos(yaw))),
                        c.y - static_cast<int>(std::lround(tick * std::sin(yaw))));
      cv::line(img, c, e, cv::Scalar(180, 0, 180), 1, cv::LINE_AA);
    }
    const math::Pose lg = msg::to_pose(torso->local_goal);
    cv::circle(img, fr.px(lg.translation.x(), lg.translation.y()), std::max(5, static_cast<int>(0.06 * fr.ppm)),
               cv::Scalar(180, 0, 180), 2, cv::LINE_AA);
  }

  // Stances: torso rectangle through the hips (thin black), its centre, and the footholds.
  if (plan != nullptr && plan->count > 0) {
    const std::uint32_t count = std::min<std::uint32_t>(plan->count, msg::kMaxStances);
    for (std::uint32_t s = 0; s < count; ++s) {
      const msg::Stance& st = plan->stances[s];
      const math::Pose t = msg::to_pose(st.torso);
      const std::array<std::array<double, 2>, 4> corner{{{style.hip[0], style.hip[1]},
                                                         {style.hip[0], -style.hip[1]},
                                                         {-style.hip[0], -style.hip[1]},
                                                         {-style.hip[0], style.hip[1]}}};
      std::vector<cv::Point> rect;
      for (const auto& c : corner) {
        const Vec3 wpt = t * Vec3(c[0], c[1], 0.0);
        rect.push_back(fr.px(wpt.x(), wpt.y()));
      }
      cv::polylines(img, rect, true, cv::Scalar(60, 60, 60), 1, cv::LINE_AA);
      cv::circle(img, fr.px(t.translation.x(), t.translation.y()), 2, cv::Scalar(0, 0, 0), cv::FILLED);
      for (std::size_t leg = 0; leg < msg::kLegs; ++leg) {
        const cv::Point f = fr.px(st.foot[leg][0], st.foot[leg][1]);
        if (s > 0) {
          const msg::Stance& prev = plan->stances[s - 1];
          cv::line(img, fr.px(prev.foot[leg][0], prev.foot[leg][1]), f, bgr(leg), 1, cv::LINE_AA);
        }
        cv::circle(img, f, std::max(3, static_cast<int>(0.025 * fr.ppm)), bgr(leg), cv::FILLED, cv::LINE_AA);
      }
    }
  }

  // Legend and title.
  const char* names[4] = {"LF", "RF", "LH", "RH"};
  for (std::size_t leg = 0; leg < msg::kLegs; ++leg) {
    const cv::Point o(10 + 45 * static_cast<int>(leg), h - 12);
    cv::circle(img, o, 5, bgr(leg), cv::FILLED);
    cv::putText(img, names[leg], cv::Point(o.x + 8, o.y + 5), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1);
  }
  if (!style.title.empty()) {
    cv::putText(img, style.title, cv::Point(10, 22), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 1);
  }
  try {
    if (!cv::imwrite(png_path, img)) return "cannot write '" + png_path + "'";
  } catch (const cv::Exception& e) {
    return "cannot write '" + png_path + "': " + e.what();
  }
  return {};
}

}  // namespace quadpips::planning
