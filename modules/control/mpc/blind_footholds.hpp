#pragma once
// Blind footholds (paper Sec. VIII-B, the S-MPC and EM-MPC baselines' heuristic): a Raibert-style
// touchdown from the commanded twist - the foot lands where its nominal stance position will be
// at the middle of the coming stance, plus a capture-point correction for the velocity error -
// moved to the nearest planar region (inside its boundary by a margin, on its plane) when
// regions are given. Allocation-free.
#include <Eigen/Core>
#include <array>
#include <cstddef>

#include "common/msg/messages.hpp"

namespace quadpips::control::mpc {

struct BlindFootholdConfig {
  double feedback_gain = 1.0;      // x sqrt(h / g) (v - v_cmd): the capture-point term
  double max_feedback = 0.12;      // m, per axis
  double region_margin = 0.04;     // m inside a region's boundary
  double height_weight = 1.0;      // picking a region: metres of distance per metre of height change
  // m of that cost at most: a foot whose nearest region is farther keeps its heuristic touchdown
  // (with no region near, e.g. an elevation map that has not seen the ground under the robot yet,
  // the nearest region was wherever the camera had looked, and the foot swung there).
  double max_snap_distance = 0.25;
};

// Touchdown xy (world) of a foot whose nominal position in the base frame is `nominal_xy`, for
// a base that will be at `base_xy` with heading `yaw` at the middle of the coming stance.
// `velocity_error` is the measured minus the commanded horizontal base velocity (world), `height`
// the base height over the ground, `gravity` > 0.
Eigen::Vector2d raibert_foothold(const Eigen::Vector2d& base_xy, double yaw, const Eigen::Vector2d& nominal_xy,
                                 const Eigen::Vector2d& velocity_error, double height, double gravity,
                                 const BlindFootholdConfig& cfg) noexcept;

struct RegionSnap {
  int region = -1;                                   // index into PlanarRegions::regions; -1: none
  Eigen::Vector3d point = Eigen::Vector3d::Zero();   // on the region's plane, inside its shrunk boundary
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ(); // the region's normal (world)
  double cost = 0.0;                                 // horizontal distance + height_weight |dz|
};

// The steppable region nearest to p (world; p.z is the height expected there, e.g. the ground
// the foot lifted off from), and p moved into it. region = -1 when none is steppable within
// max_snap_distance (then point = p).
RegionSnap snap_to_regions(const msg::PlanarRegions& regions, const Eigen::Vector3d& p,
                           const BlindFootholdConfig& cfg) noexcept;

// Half-spaces a' p + b >= 0 (a = (a_x, a_y, a_z), stored as (a, b); world) of the region's
// boundary shrunk by `margin`, in the region's plane. Returns how many (= the vertex count).
std::size_t region_halfspaces(const msg::PlanarRegion& region, double margin,
                              std::array<Eigen::Vector4d, msg::kMaxRegionVertices>& out) noexcept;

// The point of the convex polygon (CCW vertices, n >= 3) shrunk by `margin` closest to q;
// falls back to the vertices' mean when the shrunk polygon is empty.
Eigen::Vector2d closest_in_polygon(const std::array<std::array<double, 2>, msg::kMaxRegionVertices>& vertices,
                                   std::size_t n, double margin, const Eigen::Vector2d& q) noexcept;

}  // namespace quadpips::control::mpc
