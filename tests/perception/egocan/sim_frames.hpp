#pragma once
// Test support for the perception tests on the simulator's frames: a benchmark world compiled by
// sim_stub (its TerrainScene: MuJoCo's primitives, per-face steppability labels) and the robot's
// D435-like depth camera (sim::DepthCamera with the simulator's own sensor noise model: range
// noise growing with z^2, edge dropout, holes, pixel dropout, millimetre quantisation). Frames are
// rendered at any camera pose, so a path is walked by poses (the robot's physics is not needed
// for perception and would not follow a scripted path). Ground truth comes from the world's
// geometry: the face normal at a point, the top face of each terrain entry, ray casts.
// Not a real-time path: allocates freely.
#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <string>

#include "common/msg/pose.hpp"
#include "common/clock.hpp"
#include "common/math/se3.hpp"
#include "common/msg/messages.hpp"
#include "sim_stub/simulator.hpp"

namespace quadpips::testing::simframes {

class SimWorld {
 public:
  // robot "go2", world e.g. "stairs": config/robots/<robot>.yaml, config/worlds/<robot>/<world>.yaml
  // under QUADPIPS_SOURCE_DIR.
  SimWorld(const std::string& robot, const std::string& world);
  ~SimWorld();

  const sim::TerrainScene& terrain() const { return sim_->terrain(); }
  const sim::World& world() const { return sim_->world(); }
  const math::Pose& base_T_camera() const { return base_T_camera_; }
  const sim::CameraIntrinsics& intrinsics() const { return clean_->intrinsics(); }
  double base_height() const { return base_height_; }  // the robot YAML's standing height

  // Renders the depth camera at world_T_camera (optical frame) with the simulator's noise model
  // (keyed by `seed`) or noise-free; labels (may be null) are the hit faces' steppability (a
  // hazard ground's pixels: non-passable, see render()).
  void render(const math::Pose& world_T_camera, bool noise, std::uint64_t seed, msg::DepthImage& out,
              msg::LabelImage* labels, TimeNs t = 0);

  // Terrain height under (x, y) (the first surface from above), and which entry.
  double height_at(double x, double y, int* terrain = nullptr) const;
  // A walking base over (x, y) heading yaw: each foot (nominal stance +-0.19 m, +-0.13 m) stands
  // on the highest terrain within 6 cm of it; the base is base_height() above the feet's mean
  // height, pitched and rolled with the plane through them.
  math::Pose base_at(double x, double y, double yaw) const;

  // The true unit normal (world) of the face of terrain entry `terrain` nearest to the world
  // point p, and how far p is from that face's edges (m; large inside a face). false when the
  // entry's shape is not handled.
  bool face_normal(int terrain, const Eigen::Vector3d& p, Eigen::Vector3d& n, double& edge_distance) const;
  // The entry whose surface contains p (within tol), or -1: entries whose bounding sphere holds p.
  int entry_at(const Eigen::Vector3d& p, double tol) const;

  // Euclidean distance from p to the top face of entry k (ground: its plane); +inf when k has no
  // top face (spheres, capsules, lying cylinders).
  double top_distance(int k, const Eigen::Vector3d& p) const;
  // The top-face point of entry k above (x, y), if (x, y) lies within its top face.
  bool top_point(int k, double x, double y, Eigen::Vector3d& q) const;
  // The steppability label of entry k's top face.
  msg::Steppability top_label(int k) const;

 private:
  std::unique_ptr<sim::Simulator> sim_;
  std::unique_ptr<sim::DepthCamera> clean_, noisy_;
  math::Pose base_T_camera_;
  double base_height_ = 0.287;
};


}  // namespace quadpips::testing::simframes
