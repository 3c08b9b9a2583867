#pragma once
// Geometry of a planar region's boundary shared by the planners and the swing TO, so that they
// agree on where a foot fits: the clearance of a point is its distance inside the boundary
// polygon (negative outside). A foothold fits a region when its clearance is at least the
// margin the swing TO and the MPC keep from the edges.
#include <algorithm>
#include <cmath>
#include <limits>

#include "common/msg/messages.hpp"

namespace quadpips::msg {

// Signed distance of (x, y) (the region's own frame) inside its counter-clockwise boundary: the
// least distance to an edge's line, negative when outside some edge. -inf for a degenerate region.
inline double region_clearance(const PlanarRegion& r, double x, double y) noexcept {
  const std::size_t n = std::min<std::size_t>(r.n_vertices, kMaxRegionVertices);
  if (n < 3) return -std::numeric_limits<double>::infinity();
  double c = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const auto& a = r.boundary[i];
    const auto& b = r.boundary[(i + 1) % n];
    const double ex = b[0] - a[0], ey = b[1] - a[1];
    const double len = std::hypot(ex, ey);
    if (len < 1e-12) continue;
    c = std::min(c, (ex * (y - a[1]) - ey * (x - a[0])) / len);  // left of a -> b is inside
  }
  return c;
}

// How far the region's origin (a foothold) lies inside its real edges (PlanarRegion::edge_clearance),
// or inside its boundary where that is not known.
inline double real_edge_clearance(const PlanarRegion& r) noexcept {
  return r.edge_clearance >= 0.0 ? r.edge_clearance : region_clearance(r, 0.0, 0.0);
}

}  // namespace quadpips::msg
