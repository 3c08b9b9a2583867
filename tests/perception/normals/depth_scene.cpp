#include "tests/perception/normals/depth_scene.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wsign-conversion"
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wdouble-promotion"
#include <opencv2/core.hpp>
#include <opencv2/rgbd.hpp>
#pragma GCC diagnostic pop

namespace quadpips::testing {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}

bool DepthScene::raycast(const Eigen::Vector3d& o, const Eigen::Vector3d& dir, double& t,
                         Eigen::Vector3d& n, double t_min) const {
  double best = kInf;
  Eigen::Vector3d best_n = Eigen::Vector3d::Zero();
  for (const auto& pl : planes_) {
    const double den = pl.n.dot(dir);
    if (std::fabs(den) < 1e-12) continue;
    const double tt = (pl.d - pl.n.dot(o)) / den;
    if (tt > t_min && tt < best) {
      best = tt;
      best_n = den < 0 ? pl.n : Eigen::Vector3d(-pl.n);
    }
  }
  for (const auto& b : boxes_) {
    // Slab test in the box frame.
    const math::Pose inv = b.world_T_box.inverse();
    const Eigen::Vector3d ob = inv * o;
    const Eigen::Vector3d db = inv.rotate(dir);
    double t0 = -kInf, t1 = kInf;
    int axis0 = -1;
    double sign0 = 0;
    bool miss = false;
    for (int k = 0; k < 3; ++k) {
      if (std::fabs(db[k]) < 1e-15) {
        if (ob[k] < -b.half[k] || ob[k] > b.half[k]) miss = true;
        continue;
      }
      double ta = (-b.half[k] - ob[k]) / db[k];
      double tb = (b.half[k] - ob[k]) / db[k];
      double s = -1.0;  // the face we enter through at ta
      if (ta > tb) {
        std::swap(ta, tb);
        s = 1.0;
      }
      if (ta > t0) {
        t0 = ta;
        axis0 = k;
        sign0 = s;
      }
      t1 = std::min(t1, tb);
    }
    if (miss || t0 > t1 || axis0 < 0) continue;
    if (t0 > t_min && t0 < best) {
      best = t0;
      Eigen::Vector3d nb = Eigen::Vector3d::Zero();
      nb[axis0] = sign0;
      best_n = b.world_T_box.rotate(nb);
    }
  }
  if (!std::isfinite(best)) return false;
  t = best;
  n = best_n;
  return true;
}

double DepthScene::distance(const Eigen::Vector3d& p) const {
  double best = kInf;
  for (const auto& pl : planes_) best = std::min(best, std::fabs(pl.n.dot(p) - pl.d));
  for (const auto& b : boxes_) {
    const Eigen::Vector3d q = b.world_T_box.inverse() * p;
    const Eigen::Vector3d a = q.cwiseAbs() - b.half;
    const double outside = a.cwiseMax(0.0).norm();
    const double inside = std::min(a.maxCoeff(), 0.0);
    best = std::min(best, std::fabs(outside + inside));
  }
  return best;
}

void render_depth(const DepthScene& scene, const math::Pose& world_T_camera, const CameraModel& cam,
                  msg::DepthImage& out, perception::NormalImage* truth, const NoiseModel* noise,
                  float miss) {
  out.width = cam.width;
  out.height = cam.height;
  out.fx = static_cast<float>(cam.fx);
  out.fy = static_cast<float>(cam.fy);
  out.cx = static_cast<float>(cam.cx);
  out.cy = static_cast<float>(cam.cy);
  out.world_T_camera = msg::to_data(world_T_camera);
  if (truth) {
    truth->width = cam.width;
    truth->height = cam.height;
  }
  std::mt19937 rng(noise ? noise->seed : 1u);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const math::Mat3 R = world_T_camera.rotation.toRotationMatrix();
  const Eigen::Vector3d o = world_T_camera.translation;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(cam.width) +
                            static_cast<std::size_t>(u);
      const Eigen::Vector3d dc((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
      double t = 0;
      Eigen::Vector3d n;
      const bool hit = scene.raycast(o, R * dc, t, n) && t <= cam.max_range;
      if (!hit) {
        out.depth[i] = miss;
        if (truth) truth->n[i] = {nan, nan, nan};
        continue;
      }
      double z = t;  // dc.z == 1: the ray parameter is the depth
      if (noise && noise->enabled) z += (noise->a * z * z + noise->b) * gauss(rng);
      out.depth[i] = static_cast<float>(z);
      if (truth) {
        const Eigen::Vector3d nc = R.transpose() * n;
        truth->n[i] = {static_cast<float>(nc.x()), static_cast<float>(nc.y()),
                       static_cast<float>(nc.z())};
      }
    }
  }
}

math::Pose go2_base_T_camera() {
  math::Mat3 level;
  level.col(0) = -Eigen::Vector3d::UnitY();
  level.col(1) = -Eigen::Vector3d::UnitZ();
  level.col(2) = Eigen::Vector3d::UnitX();
  const math::Mat3 R = Eigen::AngleAxisd(0.785, Eigen::Vector3d::UnitY()).toRotationMatrix() * level;
  return math::Pose{math::Quat(R).normalized(), Eigen::Vector3d(0.28, 0.0, 0.05)};
}

math::Pose go2_world_T_camera(double x, double y, double yaw, double base_height, double roll,
                              double pitch) {
  const math::Pose world_T_base{math::quat_from_rpy(roll, pitch, yaw),
                                Eigen::Vector3d(x, y, base_height)};
  return world_T_base * go2_base_T_camera();
}

struct OpenCvFals::Impl {
  cv::Matx33f K;
  cv::Ptr<cv::rgbd::RgbdNormals> est;
  cv::Mat points, normals;
};

OpenCvFals::OpenCvFals(int width, int height, float fx, float fy, float cx, float cy, int window)
    : impl_(std::make_unique<Impl>()) {
  impl_->K = cv::Matx33f(fx, 0.f, cx, 0.f, fy, cy, 0.f, 0.f, 1.f);
  impl_->est = cv::rgbd::RgbdNormals::create(height, width, CV_32F, impl_->K, window,
                                             cv::rgbd::RgbdNormals::RGBD_NORMALS_METHOD_FALS);
  impl_->est->initialize();
}

OpenCvFals::~OpenCvFals() = default;

void OpenCvFals::compute_raw(const msg::DepthImage& depth) {
  const cv::Mat d(depth.height, depth.width, CV_32F, const_cast<float*>(depth.depth.data()));
  cv::rgbd::depthTo3d(d, impl_->K, impl_->points);
  (*impl_->est)(impl_->points, impl_->normals);
}

void OpenCvFals::compute(const msg::DepthImage& depth, perception::NormalImage& out) {
  compute_raw(depth);
  out.width = depth.width;
  out.height = depth.height;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(depth.width) +
                            static_cast<std::size_t>(u);
      const cv::Vec3f n = impl_->normals.at<cv::Vec3f>(v, u);
      const cv::Vec3f p = impl_->points.at<cv::Vec3f>(v, u);
      const float len = std::sqrt(n.dot(n));
      if (!(len > 0.5f) || !std::isfinite(len) || !std::isfinite(p[2])) {
        out.n[i] = {nan, nan, nan};
        continue;
      }
      const float s = n.dot(p) > 0.f ? -1.f / len : 1.f / len;  // toward the camera
      out.n[i] = {n[0] * s, n[1] * s, n[2] * s};
    }
  }
}

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.dot(b), -1.0, 1.0)) * 180.0 / M_PI;
}

double median(std::vector<double> v) { return percentile(std::move(v), 0.5); }

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

}  // namespace quadpips::testing
