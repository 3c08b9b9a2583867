#pragma once
// Torso search (paper Sec. V-B): a coarse A* over torso poses above the planar regions that
// yields the guiding torso path T_torso and its last pose, the local goal q_LG of the foothold
// search.
//
// Graph G_torso: for every steppable region phi within the local search radius, nodes
// eta_{phi,k} at the region pose lifted by h_nom along the region normal, one per yaw offset
// k * Delta gamma (k = 0..n-1 over -pi..pi, added to the region's yaw). Regions whose lifted
// pose lies within node_spacing of an earlier region's are merged into it (the authors' node
// spacing). An edge joins two nodes closer than d_max_torso whose yaws differ by at most
// Delta gamma_max. Edge weight and heuristic: Euclidean distance + yaw_weight * |yaw
// difference| (both metrics, so the heuristic is consistent and A* optimal). The start node is
// the robot's torso pose; the goal node is the node nearest the global goal in the same metric.
//
// Stance fit (ours; stance_fit_radius > 0): the goal node is the nearest node whose stance fits
// across: at its yaw, the points half the nominal stance width either side of it each have a
// steppable region within stance_fit_radius (xy) and stance_fit_height (z, about the node's own
// plane). A torso over a 0.25 m ledge beside a ramp has its outer feet over the pit, while one
// over a stone field has a stone near each side. Only the sides are tested: the feet ahead of a
// node on the view's far edge stand where nothing is seen yet. Paths may still pass unfit nodes.
// Where no node fits (nothing seen around the robot yet) the test is off for that plan.
//
// Real time: every buffer is sized at construction (kMaxRegions regions x yaw nodes); plan()
// allocates nothing, throws nothing and is bounded by max_expansions and max_time_ms.
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "common/msg/messages.hpp"

namespace quadpips::config {
class Node;
}

namespace quadpips::planning {

struct TorsoSearchParams {
  double nominal_torso_height = 0.325;   // m, h^nom_torso
  double node_spacing = 0.25;            // m; 0 keeps one node set per region
  double max_edge_distance = 0.40;       // m, d^max_torso
  double local_search_radius = 1.25;     // m (xy, from the robot); 0 = every region
  double yaw_step = 0.39269908169872414; // rad, Delta gamma_torso (pi/8)
  double max_yaw_difference = 0.39269908169872414;  // rad, Delta gamma^max_torso
  double yaw_weight = 1.0;               // m per rad
  std::uint32_t max_expansions = 20000;
  double max_time_ms = 1.5;              // 0 = no wall-clock budget (deterministic)
  double stance_half_width = 0.125;      // m, half the nominal stance's width (the feet at +-w/2)
  double stance_fit_radius = 0.0;        // m; 0 = no stance-fit test (the paper)
  double stance_fit_height = 0.3;        // m

  // Reads `torso_search` and `robots.<robot>` of config/planning.yaml (README-planning.md).
  static TorsoSearchParams from_config(const config::Node& root, std::string_view robot);
  static TorsoSearchParams load(const std::string& file, std::string_view robot);
};

enum class TorsoSearchStatus : std::uint8_t {
  kNone = 0,
  kReachedGoal,      // path to the goal node, which lies within the goal radius or one edge
                     // (max_edge_distance) of the goal; the path ends over the goal itself
  kLocalGoal,        // path to the goal node, but the goal itself is farther (beyond one edge
                     // or off the regions): q_LG is the best local waypoint
  kGoalUnreachable,  // every node reachable from the start was expanded; none is the goal node:
                     // the path leads to the reachable node nearest the goal
  kBudgetExhausted,  // expansion or time budget spent: path to the expanded node nearest the goal
  kNoGoal,           // the goal command is inactive
  kNoNodes,          // no steppable region in range, or no edge from the start
  kInvalidState,     // step(): the base state is not valid
};
const char* to_string(TorsoSearchStatus s);

struct TorsoSearchStats {
  TorsoSearchStatus status = TorsoSearchStatus::kNone;
  std::uint32_t regions_used = 0;  // regions that became node sets (after merging)
  std::uint32_t nodes = 0;         // regions_used * yaw nodes (+ the start)
  std::uint32_t unfit = 0;         // of those, nodes whose nominal stance does not fit across
  std::uint32_t expansions = 0;
  std::uint32_t edges = 0;         // edges evaluated
  double path_cost = 0;            // A* cost of the returned path
  bool truncated = false;          // path longer than msg::kMaxTorsoPath poses
};

class TorsoSearch {
 public:
  explicit TorsoSearch(const TorsoSearchParams& params);
  ~TorsoSearch();
  TorsoSearch(const TorsoSearch&) = delete;
  TorsoSearch& operator=(const TorsoSearch&) = delete;

  // Executive step: plans from the base pose to the goal and returns the path (valid until the
  // next call). An invalid base state or an inactive goal gives an invalid path.
  const msg::TorsoPath& step(const msg::PlanarRegions& regions, const msg::BaseState& state,
                             const msg::GoalCommand& goal);

  // The same from an explicit start pose. out.poses[0] is the start; out.local_goal the last
  // pose (q_LG); out.valid when a path with at least one edge exists; out.reached_goal when the
  // status is kReachedGoal.
  void plan(const msg::PlanarRegions& regions, const msg::PoseData& start,
            const msg::GoalCommand& goal, msg::TorsoPath& out);

  const TorsoSearchStats& stats() const;
  const TorsoSearchParams& params() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace quadpips::planning
