#pragma once
// The static terrain of a compiled world: every world geom (and the ground plane) with its pose,
// bounding sphere, role and per-face steppability labels, and ray casting against it with
// MuJoCo's own primitive intersection (mju_rayGeom; wedges, a mesh to MuJoCo, by clipping the ray
// against their five faces, checked against mj_ray in the tests). The robot is never in here, so
// rays see the terrain only.
//
// Labels (paper Sec. IV-B, h_swing_max = 0.15 m), resolved once when the scene is built:
//   box, wedge, upright cylinder: the top face steppable; each other face passable when the
//     height discontinuity at its top edge (edge height minus the terrain just outside the face,
//     sampled along the edge) is <= h_swing_max, else non-passable;
//   sphere, capsule, lying cylinder (a pole or pipe): passable when its top is <= h_swing_max above
//     the lowest terrain just outside its footprint (16 directions; hazards, a pit, skipped), else
//     non-passable;
//   the ground: steppable.
// A geom's explicit `label` overrides the policy on all its faces.
#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "common/msg/messages.hpp"
#include "sim_stub/world.hpp"

namespace quadpips::sim {

inline constexpr double kSwingHeightMax = 0.15;  // h_swing_max, m

struct TerrainGeom {
  std::size_t world_index = 0;  // index into World::geoms; SIZE_MAX for the ground
  int mj_id = -1;               // MuJoCo geom id
  int mj_type = 0;              // mjtGeom
  Shape shape = Shape::kBox;
  Role role = Role::kTerrain;
  // MuJoCo's frame and size of the geom (for mju_rayGeom).
  std::array<mjtNum, 3> pos{};
  std::array<mjtNum, 9> mat{};
  std::array<mjtNum, 3> size{};
  // The world file's frame: centre and rotation, half extents (face classification).
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
  double bound_radius = 0.0;  // bounding sphere about `centre`
  // Face labels: box 2*axis + (positive side); cylinder 0 side, 1 bottom cap, 2 top cap (local z);
  // wedge 0 top, 1 bottom, 2 high end (+x), 3 left (+y), 4 right (-y); sphere, capsule, pole: [0].
  std::array<msg::Steppability, 6> face_label{};
  bool pole = false;  // cylinder lying down: labelled as a pole (one label)
};

struct RayHit {
  double distance = -1.0;  // along the ray in units of |vec|; < 0: no hit
  int terrain = -1;        // index into TerrainScene::geoms(); -1 none
};

class TerrainScene {
 public:
  // The ground is always entry 0. `m` must outlive the scene; only its static world geoms are read.
  TerrainScene(const mjModel* m, const World& world);

  const std::vector<TerrainGeom>& geoms() const { return geoms_; }
  const TerrainGeom& ground() const { return geoms_[0]; }
  double ground_z() const { return ground_z_; }
  double top_z() const { return top_z_; }  // highest point of the terrain (ground included)

  // Nearest hit along pnt + x vec, x >= 0 (vec need not be unit). `exclude` skips one entry.
  RayHit ray(const Eigen::Vector3d& pnt, const Eigen::Vector3d& vec, int exclude = -1) const;
  // One entry only (the camera's candidate loop); -1 when missed.
  double ray_geom(int terrain, const mjtNum pnt[3], const mjtNum vec[3]) const;
  // Terrain height under (x, y): the first surface a vertical ray from above meets.
  double height_at(double x, double y, int exclude = -1, int* terrain = nullptr) const;

  // The label of the face of entry `terrain` nearest to the world point p (a ray hit on it).
  msg::Steppability label_at(int terrain, const Eigen::Vector3d& p) const;

 private:
  void resolve_labels(const World& world);
  double side_discontinuity(int self, const std::vector<Eigen::Vector3d>& edge,
                            const std::vector<Eigen::Vector3d>& outward) const;
  // Lowest non-hazard terrain (other entries) just outside a round object's horizontal footprint;
  // the terrain under its centre when every probe falls in a hazard.
  double footprint_support(int self, const WorldGeom& g) const;

  std::vector<TerrainGeom> geoms_;
  double ground_z_ = 0.0;
  double top_z_ = 0.0;
};

}  // namespace quadpips::sim
