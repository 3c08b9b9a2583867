#pragma once
// The `regions` row under region_source: elevation_map (EM-MPC, paper Sec. VIII-B): the newest
// depth frame fused into the robot-centric elevation map, the map segmented into convex planar
// regions (perception/elevation_map), published on planar_regions as the superpixel chain
// publishes its own, so the MPC cannot tell the sources apart.
#include <cstdint>
#include <memory>

#include "common/frame_pool.hpp"
#include "executive/task.hpp"
#include "perception/elevation_map/elevation_map.hpp"
#include "stack/channels.hpp"

namespace quadpips::app {

class ElevationMapTask final : public exec::Task {
 public:
  ElevationMapTask(Channels& ch, FramePool<msg::DepthImage>& depth_pool, const perception::ElevationMapSettings& s);
  void step(const exec::TaskContext& c) override;

  struct Stats {
    std::uint64_t fused = 0;     // depth frames fused into the map
    std::uint64_t stale = 0;     // frames recycled before this row got to them
    std::uint32_t regions = 0;   // in the last update
  };
  const Stats& stats() const { return stats_; }

 private:
  Channels& ch_;
  FramePool<msg::DepthImage>& depth_pool_;
  perception::ElevationMap map_;
  perception::EMPlaneSegmenter planes_;
  msg::DepthFrame frame_{};
  std::uint64_t last_seq_ = 0;
  std::unique_ptr<msg::PlanarRegions> regions_ = std::make_unique<msg::PlanarRegions>();
  Stats stats_{};
};

}  // namespace quadpips::app
