#include "tests/perception/regions/viz.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace quadpips::testing::terrain {

namespace {

Eigen::Isometry3d iso(const msg::PoseData& d) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(d.rotation[0], d.rotation[1], d.rotation[2], d.rotation[3]).normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(d.translation[0], d.translation[1], d.translation[2]);
  return T;
}

void write(const std::string& path, const cv::Mat& img) {
  if (!cv::imwrite(path, img)) throw std::runtime_error("cannot write " + path);
}

// Region boundary vertices in the world.
std::vector<Eigen::Vector3d> outline(const msg::PlanarRegion& r) {
  const Eigen::Isometry3d T = iso(r.world_T_region);
  std::vector<Eigen::Vector3d> v;
  for (std::size_t k = 0; k < r.n_vertices; ++k) v.push_back(T * Eigen::Vector3d(r.boundary[k][0], r.boundary[k][1], 0));
  return v;
}

}  // namespace

std::string artifact_dir() {
  const char* env = std::getenv("QUADPIPS_ARTIFACT_DIR");
  std::string dir = env != nullptr && *env != '\0' ? std::string(env) : std::string(".");
  dir += "/regions";
  std::filesystem::create_directories(dir);
  return dir;
}

void write_superpixels_png(const std::string& path, const perception::Superpixels& sp,
                           const msg::PlanarRegions& regions, int zoom) {
  const int W = sp.size();
  if (W == 0) return;
  cv::Mat img(W * zoom, W * zoom, CV_8UC3, cv::Scalar(0, 0, 0));
  float y_lo = 1e9f, y_hi = -1e9f;
  for (std::size_t i = 0; i < static_cast<std::size_t>(W * W); ++i) {
    if (sp.state()[i] == perception::FloorPixel::kNoPoint) continue;
    y_lo = std::min(y_lo, sp.point(i).y());
    y_hi = std::max(y_hi, sp.point(i).y());
  }
  const float span = std::max(1e-3f, y_hi - y_lo);
  const std::int16_t* seg = sp.segment_labels();
  for (int v = 0; v < W; ++v) {
    for (int u = 0; u < W; ++u) {
      const std::size_t i = static_cast<std::size_t>(v * W + u);
      cv::Vec3b c(0, 0, 0);
      const auto s = sp.state()[i];
      if (s != perception::FloorPixel::kNoPoint) {
        // Near (high) surfaces bright; light from the normal for relief.
        const float g = 90.0f + 140.0f * (1.0f - (sp.point(i).y() - y_lo) / span);
        const float shade = std::clamp(-sp.normal(i).y(), 0.0f, 1.0f);
        const auto b = static_cast<unsigned char>(std::clamp(g * shade, 0.0f, 255.0f));
        c = s == perception::FloorPixel::kDefaultGround ? cv::Vec3b(static_cast<unsigned char>(std::min(255, b + 60)), b, static_cast<unsigned char>(b / 2))
                                                       : cv::Vec3b(b, b, b);
        if (seg[i] < 0) c = cv::Vec3b(static_cast<unsigned char>(b / 3), static_cast<unsigned char>(b / 3), static_cast<unsigned char>(b / 2 + 40));
      }
      const bool edge = seg[i] >= 0 && ((u + 1 < W && seg[i + 1] != seg[i]) ||
                                        (v + 1 < W && seg[i + static_cast<std::size_t>(W)] != seg[i]));
      if (edge) c = cv::Vec3b(0, 0, 255);
      cv::rectangle(img, cv::Rect(u * zoom, v * zoom, zoom, zoom), cv::Scalar(c[0], c[1], c[2]), cv::FILLED);
    }
  }
  for (std::size_t k = 0; k < sp.cluster_count(); ++k) {
    if (!sp.cluster_active(k)) continue;
    const auto& c = sp.cluster(k);
    cv::circle(img, cv::Point(static_cast<int>(c.u * static_cast<float>(zoom)), static_cast<int>(c.v * static_cast<float>(zoom))), 2,
               cv::Scalar(0, 230, 255), cv::FILLED);
  }
  const Eigen::Isometry3d Einv = sp.world_T_egocan().isometry().inverse();
  for (std::size_t r = 0; r < regions.count; ++r) {
    std::vector<cv::Point> poly;
    for (const auto& q : outline(regions.regions[r])) {
      const Eigen::Vector3f p = (Einv * q).cast<float>();
      float fu = 0, fv = 0;
      sp.project(p, fu, fv);
      if (!(p.y() > 0)) continue;
      fu = static_cast<float>(sp.f_low()) * p.x() / p.y() + 0.5f * static_cast<float>(W);
      fv = static_cast<float>(sp.f_low()) * p.z() / p.y() + 0.5f * static_cast<float>(W);
      poly.emplace_back(static_cast<int>(std::lround(fu * static_cast<float>(zoom))), static_cast<int>(std::lround(fv * static_cast<float>(zoom))));
    }
    if (poly.size() >= 3) cv::polylines(img, poly, true, cv::Scalar(40, 220, 40), 1, cv::LINE_AA);
  }
  write(path, img);
}

void write_elevation_png(const std::string& path, const perception::ElevationMap& map,
                         const perception::EMPlaneSegmenter& seg, const msg::PlanarRegions& regions,
                         int zoom) {
  const int S = map.size();
  float z_lo = 1e9f, z_hi = -1e9f;
  for (std::size_t i = 0; i < static_cast<std::size_t>(S * S); ++i) {
    const float h = seg.filtered()[i];
    if (!std::isfinite(h)) continue;
    z_lo = std::min(z_lo, h);
    z_hi = std::max(z_hi, h);
  }
  const float span = std::max(1e-3f, z_hi - z_lo);
  cv::Mat grey(S, S, CV_8UC1, cv::Scalar(0));
  for (int j = 0; j < S; ++j) {
    for (int i = 0; i < S; ++i) {
      const float h = seg.filtered()[static_cast<std::size_t>(j * S + i)];
      if (std::isfinite(h)) grey.at<unsigned char>(S - 1 - j, i) = static_cast<unsigned char>(255.0f * (h - z_lo) / span);
    }
  }
  cv::Mat colour;
  cv::applyColorMap(grey, colour, cv::COLORMAP_TURBO);
  for (int j = 0; j < S; ++j) {
    for (int i = 0; i < S; ++i) {
      const std::size_t c = static_cast<std::size_t>(j * S + i);
      cv::Vec3b& px = colour.at<cv::Vec3b>(S - 1 - j, i);
      if (!std::isfinite(seg.filtered()[c])) px = cv::Vec3b(0, 0, 0);
      else if (!std::isfinite(map.height()[c])) px = cv::Vec3b(static_cast<unsigned char>(px[0] / 3), static_cast<unsigned char>(px[1] / 3), static_cast<unsigned char>(px[2] / 3));
      else if (seg.planar()[c] == 0) px = cv::Vec3b(110, 110, 110);
    }
  }
  cv::Mat big;
  cv::resize(colour, big, cv::Size(S * zoom, S * zoom), 0, 0, cv::INTER_NEAREST);
  const double res = map.resolution();
  const double x0 = map.cell_x(0) - 0.5 * res, y0 = map.cell_y(0) - 0.5 * res;
  for (std::size_t r = 0; r < regions.count; ++r) {
    std::vector<cv::Point> poly;
    for (const auto& q : outline(regions.regions[r])) {
      const double u = (q.x() - x0) / res * zoom;
      const double v = (S - (q.y() - y0) / res) * zoom;
      poly.emplace_back(static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v)));
    }
    if (poly.size() >= 3) cv::polylines(big, poly, true, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  write(path, big);
}

}  // namespace quadpips::testing::terrain
