#pragma once
// Convex planar regions P from the superpixel segments (paper Sec. IV-E), and the small convex
// polygon toolkit both region sources (superpixels, elevation map) share, so that planners see
// one PlanarRegions format whatever made it.
//
// Per segment: every pixel of the segment that ends a run of its row (the leftmost and rightmost
// of each run; all other pixels lie between two of them, so they cannot be hull vertices) is
// projected orthogonally onto the segment's plane (p_zeta, n_zeta) in 2D plane coordinates; the
// convex hull is the monotone chain (Andrew's variant of the paper's Graham scan). Then each
// hull edge is tested for support: points probed just outside its middle are looked up in the
// floor image. An edge with a coplanar pixel outside is internal (the next superpixel continues
// the surface): it moves out by half a pixel, so neighbouring regions tile without seams. An edge
// without one is a real edge of the terrain: it moves in by `inset` (foot radius plus a margin),
// so that footholds stay off edges (0: off, the paper's regions). Whatever the support test says,
// an edge beyond which the terrain rises (a riser, a peg's side, a barrier: a point up to
// wall_reach foot radii out lies higher than the support tolerance above the plane and rises
// more steeply than wall_slope_deg from the edge) is a wall: it moves in by wall_inset foot radii
// more, so that the foot's side, not only its centre, stays off it. A drop edge needs no such
// margin (the foot overhangs it and its centre still stands). The polygon is the intersection
// of the moved edge half-planes, reduced to at most max_vertices by dropping the vertex whose
// triangle is smallest (an inner approximation, never outside the hull).
//
// Creases (a ramp meeting its landing): a segment's pixels within the superpixels' plane
// tolerance of its plane reach tolerance / tan(angle) past a shallow crease, so its hull would
// span two support surfaces. Every pair of nearby segments (pixel boxes within one grid step)
// whose normals differ by more than crease_deg, and whose planes' intersection line runs between
// their centroids and within crease_reach of both, is a crease: each region is clipped to its own
// side of that line (no inset there: it is not an edge of the terrain).
//
// The region frame: origin at the polygon's area centroid on the plane, z along the normal
// (world), x the world x axis projected on the plane (world y where that degenerates); boundary
// counter-clockwise about z. Everything after construction is allocation-free and bounded.
#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "common/msg/messages.hpp"
#include "perception/superpixels/superpixels.hpp"

namespace quadpips::config {
class Node;
}

namespace quadpips::perception {

// ---------------------------------------------------------------- convex polygon toolkit

using Vec2 = Eigen::Vector2d;

// Convex hull of pts[0..n) (sorted in place), counter-clockwise, without collinear points, into
// hull (capacity n + 1). Returns the vertex count (n < 3 or all collinear: up to 2).
std::size_t convex_hull(Vec2* pts, std::size_t n, Vec2* hull);
// Keeps the part of convex polygon in[0..n) where m . x <= c (Sutherland-Hodgman for one line),
// into out (capacity n + 1). Returns the new count.
std::size_t clip_half_plane(const Vec2* in, std::size_t n, const Vec2& m, double c, Vec2* out);
double polygon_area(const Vec2* p, std::size_t n);  // signed, > 0 counter-clockwise
Vec2 polygon_centroid(const Vec2* p, std::size_t n);
// Drops vertices of a convex CCW polygon, smallest triangle first, while more than max_vertices
// remain or a triangle is below min_triangle (near-collinear). Returns the new count.
std::size_t simplify_convex(Vec2* p, std::size_t n, std::size_t max_vertices, double min_triangle);
bool point_in_convex(const Vec2* p, std::size_t n, const Vec2& q, double margin = 0.0);

// An orthonormal frame of a plane in the world: origin on the plane, e1 = world x projected on
// the plane (world y where that is degenerate), e2 = n x e1, n the unit normal.
struct PlaneBasis {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d e1 = Eigen::Vector3d::UnitX();
  Eigen::Vector3d e2 = Eigen::Vector3d::UnitY();
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
};
PlaneBasis plane_basis(const Eigen::Vector3d& origin, const Eigen::Vector3d& normal);

// Writes one region from a convex CCW polygon (<= msg::kMaxRegionVertices vertices) given in the
// plane coordinates of `basis`: re-centres the frame on the polygon's centroid. False (nothing
// written) when the polygon is degenerate.
bool write_region(const PlaneBasis& basis, const Vec2* poly, std::size_t n, std::uint32_t id,
                  std::uint32_t support, msg::PlanarRegion& out);

// ---------------------------------------------------------------- regions from superpixels

struct RegionsConfig {
  float inset = 0.0f;               // m; real edges move in by this (0: off; Go2: 0.022 + margin)
  float probe = 0.01f;              // m outside an edge the support test looks (>= 1.5 pixels)
  float support_tolerance = 0.02f;  // m, a probed pixel within this of the plane supports it
  bool grow_internal = true;        // internal edges move out by half a pixel
  double min_area = 0.0004;         // m^2; smaller regions are dropped
  int max_vertices = static_cast<int>(msg::kMaxRegionVertices);
  float crease_deg = 4.0f;          // deg; neighbours whose normals differ more are split (0: off)
  float crease_reach = 0.05f;       // m; the crease line lies within this of both hulls
  float wall_inset = 0.0f;          // foot radii a wall edge moves in by, beyond `inset` (0: off)
  float wall_reach = 2.0f;          // foot radii beyond an edge the wall test looks
  float wall_slope_deg = 45.0f;     // deg; terrain rising more steeply than this from the edge is a wall
  double foot_radius = 0.0;         // m, the robot's (config/robots), not in regions.yaml; 0: no wall test
};

// Reads a `regions:` map (keys in config/README-regions.md); missing keys keep the defaults.
RegionsConfig regions_config_from_yaml(const config::Node& map);
// The config with the robot's foot radius (m), which scales the wall test.
inline RegionsConfig with_foot_radius(RegionsConfig c, double foot_radius) {
  c.foot_radius = foot_radius;
  return c;
}

// The superpixels and regions settings of a file (config/regions.yaml: maps `superpixels`,
// `regions`; the file's other maps, `elevation_map` and `em_planes`, belong to the baseline).
struct RegionSettings {
  SuperpixelsConfig superpixels;
  RegionsConfig regions;
};
RegionSettings load_region_settings(const std::string& path);

class ConvexRegions {
 public:
  explicit ConvexRegions(const RegionsConfig& cfg);
  ConvexRegions(const ConvexRegions&) = delete;
  ConvexRegions& operator=(const ConvexRegions&) = delete;
  ~ConvexRegions();

  // The regions of the superpixels' last update, in the world (t_sample: the floor image's).
  void convexify(const Superpixels& sp, msg::PlanarRegions& out);

  struct Stats {
    std::size_t segments = 0;
    std::size_t regions = 0;
    std::size_t dropped_small = 0;   // below min_area (or emptied by the inset)
    std::size_t edges_internal = 0;
    std::size_t edges_real = 0;
    std::size_t edges_wall = 0;      // of all edges, those moved in as walls
    std::size_t crease_clips = 0;    // region sides cut at a crease line
  };
  const Stats& stats() const { return stats_; }
  const RegionsConfig& config() const { return cfg_; }

 private:
  RegionsConfig cfg_;
  std::unique_ptr<std::int32_t[]> count_;   // per segment (+1)
  std::unique_ptr<std::int32_t[]> cursor_;
  std::unique_ptr<std::int32_t[]> pool_;    // candidate pixels grouped by segment
  std::unique_ptr<Vec2[]> pts_;             // one segment's projected candidates
  std::unique_ptr<Vec2[]> hull_;            // every segment's hull (hull_off_)
  std::unique_ptr<std::int32_t[]> hull_off_;  // per segment (+1)
  std::unique_ptr<PlaneBasis[]> basis_;     // per segment, world
  std::unique_ptr<double[]> radius_;        // per segment: hull vertex farthest from the origin
  std::unique_ptr<Vec2[]> poly_a_, poly_b_;
  std::unique_ptr<Eigen::Vector3d[]> real_lines_;  // one segment's real edges: outward normal (xy), offset
  Stats stats_{};
};

}  // namespace quadpips::perception
