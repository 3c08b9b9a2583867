#include "tasks/elevation_map_task.hpp"

namespace quadpips::app {

ElevationMapTask::ElevationMapTask(Channels& ch, FramePool<msg::DepthImage>& depth_pool,
                                   const perception::ElevationMapSettings& s)
    : ch_(ch), depth_pool_(depth_pool), map_(s.map), planes_(s.planes) {}

void ElevationMapTask::step(const exec::TaskContext& c) {
  if (ch_.depth_frame.read(c.read, frame_) == kNoLabel || frame_.seq == last_seq_) return;
  last_seq_ = frame_.seq;
  if (!depth_pool_.retain(frame_.frame)) {
    ++stats_.stale;
    return;
  }
  map_.update(*depth_pool_.get(frame_.frame));
  depth_pool_.release(frame_.frame);
  ++stats_.fused;
  planes_.segment(map_, *regions_);
  regions_->t_sample = frame_.t_sample;
  stats_.regions = regions_->count;
  ch_.planar_regions.write(*regions_, c.publish);
}

}  // namespace quadpips::app
