#pragma once
// Test support: an analytic depth camera over planes and boxes (exact ray casts, no MuJoCo), with
// the true normals and an optional range-dependent Gaussian noise model, so the normals and the
// egocan can be checked against ground truth. Not a real-time path (allocates freely).
//
// Noise model (used until the MuJoCo simulation's own model is available): independent per pixel,
//   z_noisy = z + N(0, sigma(z)),  sigma(z) = a z^2 + b,  a = 0.001 1/m, b = 0.0005 m,
// the quadratic growth of stereo depth error with range (about 1 mm at 1 m, 9.5 mm at 3 m).
#include <Eigen/Core>

#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "common/msg/pose.hpp"
#include "common/math/se3.hpp"
#include "common/msg/messages.hpp"
#include "perception/normals/normals.hpp"

namespace quadpips::testing {

struct SceneBox {
  math::Pose world_T_box;  // box centre and orientation
  Eigen::Vector3d half;    // half extents along the box axes
};

struct ScenePlane {
  Eigen::Vector3d n;  // unit normal, world
  double d = 0;       // n . p = d
};

class DepthScene {
 public:
  void add_plane(const Eigen::Vector3d& n, double d) { planes_.push_back({n.normalized(), d}); }
  void add_box(const math::Pose& world_T_box, const Eigen::Vector3d& half) {
    boxes_.push_back({world_T_box, half});
  }
  // Flat ground z = height.
  void add_ground(double height = 0.0) { add_plane(Eigen::Vector3d::UnitZ(), height); }

  // Nearest hit of o + t dir, t > t_min. n: unit surface normal at the hit (world), facing the ray.
  bool raycast(const Eigen::Vector3d& o, const Eigen::Vector3d& dir, double& t,
               Eigen::Vector3d& n, double t_min = 1e-6) const;
  // Distance from p to the nearest surface (plane or box surface).
  double distance(const Eigen::Vector3d& p) const;

 private:
  std::vector<ScenePlane> planes_;
  std::vector<SceneBox> boxes_;
};

struct CameraModel {
  int width = 640;
  int height = 480;
  double fx = 382.6, fy = 382.6, cx = 319.5, cy = 239.5;
  double max_range = 10.0;  // farther hits read as misses
};

struct NoiseModel {
  bool enabled = false;
  double a = 0.001;   // 1/m
  double b = 0.0005;  // m
  std::uint32_t seed = 1;
};

// Renders depth along the optical axis (misses: `miss`, NaN unless told); world_T_camera is stored
// in the frame. When `truth` is given, it receives the true unit normals in the camera frame
// (toward the camera; NaN on misses).
void render_depth(const DepthScene& scene, const math::Pose& world_T_camera, const CameraModel& cam,
                  msg::DepthImage& out, perception::NormalImage* truth = nullptr,
                  const NoiseModel* noise = nullptr, float miss = std::numeric_limits<float>::quiet_NaN());

// The Go2 camera (config/robots/go2.yaml: mount (0.28, 0, 0.05) on the base, pitched 0.785 rad
// down) for a base at (x, y, base_height) with the given roll, pitch and yaw.
math::Pose go2_base_T_camera();
math::Pose go2_world_T_camera(double x, double y, double yaw, double base_height = 0.287,
                              double roll = 0.0, double pitch = 0.0);


// OpenCV's FALS normals (cv::rgbd::RgbdNormals, RGBD_NORMALS_METHOD_FALS, window 5), the anchor
// the issue compares against. The estimator is built once; compute() runs depthTo3d + FALS on a
// frame and writes unit normals oriented toward the camera (NaN where OpenCV gives none).
class OpenCvFals {
 public:
  OpenCvFals(int width, int height, float fx, float fy, float cx, float cy, int window = 5);
  ~OpenCvFals();
  void compute(const msg::DepthImage& depth, perception::NormalImage& out);
  void compute_raw(const msg::DepthImage& depth);  // depthTo3d + FALS only (the benchmark)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Angle between two unit vectors in degrees (clamped acos).
double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

// Median of a vector (copy sorted); NaN when empty.
double median(std::vector<double> v);
double percentile(std::vector<double> v, double q);

}  // namespace quadpips::testing
