#pragma once
// Plan trace (with the tracking trace: `trace: true`, or `quadpips run --trace`): every foothold
// plan the planner made and the guiding torso path it searched toward, so that a trial can be
// read back to what the planner saw and decided (which torso nodes led where, which footholds
// and regions each stance took, and those regions' shapes). Plans go into a buffer sized at
// start-up: record() allocates nothing, locks nothing and drops (and counts) what does not fit.
// write_csv() runs after the run, with the report: plans.csv (one row per stance),
// torso_paths.csv (one row per pose), regions.csv (one row per region a plan's feet stand on) and
// last_plan_regions.csv (every region the last plan was made on: what a stall saw).
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/msg/messages.hpp"

namespace quadpips::app {

class PlanTrace {
 public:
  explicit PlanTrace(std::size_t capacity);
  // The regions of one plan kept, in the order its stances first name them; more are counted.
  static constexpr std::size_t kRegionsPerPlan = 20;
  // t: the planner's release (s); the plan, the torso path it was made toward and the regions
  // it was made on (those its feet stand on are kept).
  void record(double t, const msg::FootholdPlan& plan, const msg::TorsoPath& torso,
              const msg::PlanarRegions& regions) noexcept;
  std::size_t size() const { return size_; }
  std::uint64_t dropped() const { return dropped_; }
  std::uint64_t regions_dropped() const { return regions_dropped_; }
  // plans_csv: plan, t, status, continues, stance, torso x y z yaw, then per leg (LF RF LH RH)
  // contact, foot x y z and region (-1: none). torso_csv: plan, t, valid, reached_goal, pose,
  // x y z yaw (the last pose is q_LG). regions_csv: plan, t, region (its id), label, support,
  // area, edge_clearance, origin x y z, normal x y z, vertices (world "x y z" triples, CCW,
  // separated by ';'). Throws std::runtime_error naming the file.
  void write_csv(const std::string& plans_csv, const std::string& torso_csv, const std::string& regions_csv) const;
  // Every region of the last recorded plan, in regions_csv's columns.
  void write_last_regions_csv(const std::string& path) const;

 private:
  struct Entry {
    double t = 0;
    msg::FootholdPlan plan{};
    msg::TorsoPath torso{};
    std::uint32_t n_regions = 0;
    std::array<msg::PlanarRegion, kRegionsPerPlan> regions{};
  };
  std::vector<Entry> entries_;
  std::unique_ptr<msg::PlanarRegions> last_regions_;
  std::size_t size_ = 0;
  std::uint64_t dropped_ = 0;
  std::uint64_t regions_dropped_ = 0;
};

}  // namespace quadpips::app
