#pragma once
// A D435i-like depth camera rendered by ray casting against the terrain (TerrainScene: MuJoCo's
// primitive intersection, the robot excluded), one pinhole ray per pixel, depth measured along
// the optical axis. A steppability label image can be rendered alongside from the hit face.
//
// Speed: per frame the terrain geoms are culled to the view by their oriented bounding boxes and
// sorted by their nearest possible depth; then per 64 x 64 pixel super tile and per 16 x 16 tile
// to the geoms whose box meets that frustum; a pixel's search stops as soon as the next geom
// cannot be nearer than the hit it has. No allocation per frame.
//
// Noise (each on when `enabled`; one draw per frame from the camera's own seeded stream keys a
// counter-based splitmix64 per pixel, and normal deviates come from a fixed quantile table):
//   range noise   sigma(z) = sigma_const + sigma_quad * z^2 (stereo: error grows with z^2),
//   edge dropout  a pixel whose 4-neighbour depth jumps by more than edge_jump + edge_jump_rel * z
//                 (or is invalid) is lost with probability edge_dropout,
//   holes         0 .. 2 * holes_mean elliptical blobs of radius hole_radius_min..max px,
//   dropout       single pixels lost with probability pixel_dropout,
//   quantisation  to `quantum` (the Z16 stream's millimetres).
// Invalid pixels (nothing hit, outside [min_range, max_range], dropped) are NaN.
#include <cstdint>
#include <vector>

#include "common/math/se3.hpp"
#include "sim_stub/rng.hpp"
#include "sim_stub/terrain.hpp"

namespace quadpips::sim {

struct CameraIntrinsics {
  int width = 640, height = 480;
  double fx = 382.6, fy = 382.6, cx = 319.5, cy = 239.5;
  double min_range = 0.1, max_range = 10.0;  // m, on the depth z
};

struct DepthNoise {
  bool enabled = true;
  double sigma_const = 0.0005;  // m
  double sigma_quad = 0.0015;   // 1/m: sigma 2 mm at 1 m, 6.5 mm at 2 m
  double edge_jump = 0.04;      // m
  double edge_jump_rel = 0.02;
  double edge_dropout = 0.6;
  double holes_mean = 4.0;
  double hole_radius_min = 2.0, hole_radius_max = 10.0;  // px
  double pixel_dropout = 0.002;
  double quantum = 0.001;  // m
};

class DepthCamera {
 public:
  DepthCamera(const TerrainScene& scene, const CameraIntrinsics& k, const DepthNoise& noise, std::uint64_t seed);

  void reseed(std::uint64_t seed) { rng_ = Rng(seed, kStreamDepth); }
  const CameraIntrinsics& intrinsics() const { return k_; }
  const DepthNoise& noise() const { return noise_; }

  // world_T_camera: the optical frame (x right, y down, z forward). `depth` and `labels` (may be
  // null) are width * height, row-major. Labels are msg::Steppability values, kUnknown where the
  // ray met nothing (or beyond max_range). Real-time safe.
  void render(const math::Pose& world_T_camera, float* depth, std::uint8_t* labels);
  // A whole frame taken at time t: its header (t_sample, size, intrinsics, world_T_camera) and
  // the depth (and labels, when given) above.
  void render(const math::Pose& world_T_camera, TimeNs t, msg::DepthImage& out, msg::LabelImage* labels);

 private:
  struct Candidate {
    int terrain;
    double near;  // smallest depth z any point of the bounding sphere can have
  };
  struct TilePlanes {
    std::array<Eigen::Vector3d, 4> n;  // inward unit normals of the four side planes (camera frame)
  };
  void render_tile(int tx, int ty, const Eigen::Matrix3d& R, const Eigen::Vector3d& p, float* out,
                   std::uint8_t* labels);
  void add_noise(float* depth, std::uint8_t* labels);

  const TerrainScene& scene_;
  CameraIntrinsics k_;
  DepthNoise noise_;
  Rng rng_;
  int tiles_x_ = 0, tiles_y_ = 0, supers_x_ = 0, supers_y_ = 0;
  std::vector<TilePlanes> tiles_, supers_;
  TilePlanes image_planes_{};
  std::vector<double> ray_x_, ray_y_;  // per column / row: (u - cx) / fx, (v - cy) / fy
  std::vector<Candidate> frame_, super_, tile_;
  std::vector<Eigen::Vector3d> centres_;  // camera-frame box centres, per terrain entry
  std::vector<Eigen::Matrix3d> axes_;     // camera-frame box axes, per terrain entry
  std::vector<float> clean_;
};

// Standard normal quantiles at (i + 0.5) / N, i < N = 16384: the camera's cheap normal deviates.
const std::vector<float>& normal_table();

}  // namespace quadpips::sim
