#pragma once
// The planar regions of a world's exact geometry: what a perfect perception would hand the
// planners (the simulator's counterpart of the egocan -> superpixels -> regions chain, as the
// ground-truth estimator is of the state estimator). Top faces of the terrain primitives that
// are steppable (terrain.hpp's label policy) are tiled into convex regions no larger than
// `tile` (the foothold search puts footholds at region centroids, as the paper's superpixels do):
// box faces facing up and wedge tops as rectangles, upright cylinder tops as regular polygons,
// the terrain ground (if any) over a corridor around the start and the goal. A tile survives
// only where the terrain's height (a vertical ray from above) is the tile's own surface at its
// centre and corners, so faces covered by another primitive (a ramp on its base) give nothing.
// Start-up only (allocates); regions are in the world frame, ids 1 + index, label steppable.
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "common/msg/messages.hpp"
#include "sim_stub/terrain.hpp"
#include "sim_stub/world.hpp"

namespace quadpips::sim {

struct TerrainRegionOptions {
  double tile = 0.12;             // m, longest tile side
  double corridor_margin = 0.6;   // m around the start-goal box: tiles outside are dropped
  double max_tilt_deg = 30.0;     // faces steeper than this are not terrain tops
  int disc_vertices = 8;          // polygon of an upright cylinder's top (inscribed)
  double surface_tolerance = 0.005;  // m between a tile point and the terrain height there
};

struct TerrainRegionReport {
  std::size_t regions = 0;
  std::size_t covered = 0;   // tiles dropped: another primitive lies on them
  std::size_t outside = 0;   // tiles dropped: outside the corridor
  std::size_t overflow = 0;  // tiles dropped: msg::kMaxRegions reached
};

TerrainRegionReport terrain_regions(const World& world, const TerrainScene& scene, const TerrainRegionOptions& opt,
                                    msg::PlanarRegions& out);
// Every region, however many (ids 1 + index): for a consumer that publishes the ones near the
// robot (LocalTerrainRegions) instead of the first msg::kMaxRegions.
TerrainRegionReport terrain_regions(const World& world, const TerrainScene& scene, const TerrainRegionOptions& opt,
                                    std::vector<msg::PlanarRegion>& out);

// The world's regions as a robot-centred local map, as perception gives them: the regions
// within `radius` (xy) of a point, nearest first, at most msg::kMaxRegions. Sized at
// construction; select() allocates nothing.
class LocalTerrainRegions {
 public:
  LocalTerrainRegions(std::vector<msg::PlanarRegion> all, double radius);
  // Fills out (t_sample untouched) with the regions near (x, y); returns how many were left out
  // because of the message's capacity.
  std::size_t select(double x, double y, msg::PlanarRegions& out);
  std::size_t size() const { return all_.size(); }

 private:
  std::vector<msg::PlanarRegion> all_;
  double radius_;
  std::vector<std::pair<double, std::uint32_t>> near_;  // squared distance, index
};

}  // namespace quadpips::sim
