#pragma once
// An independent checker of foothold plans, and the exhaustive-search oracle built on it. Every
// constraint of paper Sec. V-C is re-implemented here from the paper and the planner's header
// text, without calling any planner code (only its parameter struct is read, as data).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/msg/messages.hpp"
#include "planning/foothold_search/foothold_search.hpp"

namespace quadpips::planning::check {

struct Torso {
  Eigen::Vector3d p, x, y, z;
};

// Normal of the region with this id (world z when there is none).
Eigen::Vector3d region_normal(const msg::PlanarRegions& r, std::uint32_t id);
// Nominal torso of a full stance.
bool nominal_torso(const msg::PlanarRegions& r, const msg::Stance& s, const FootholdSearchParams& p, Torso& out);
// eq. superquadrics for leg (LF, RF, LH, RH), p in the torso frame.
bool in_superquadric(const FootholdSearchParams& p, std::size_t leg, const Eigen::Vector3d& local);
bool stable(const FootholdSearchParams& p, const msg::Stance& s, const Torso& t);
// Stance stability of b (frame tb) entered from a (frame ta): every bound kept, or each one b
// breaks already broken by a and no further than a broke it (in ta, or measured in tb).
bool stable_after(const FootholdSearchParams& p, const msg::Stance& a, const Torso& ta, const msg::Stance& b,
                  const Torso& tb);
// The weight of the edge a -> b (torsos ta, tb): the nominal torso distance, the step cost, the
// stance cost (the feet of b sideways off the ideal stance in tb's frame), the sync cost (two
// swing feet stepping differently) and the yaw cost.
double edge_cost(const FootholdSearchParams& p, const Torso& ta, const Torso& tb, const msg::Stance& a, const msg::Stance& b);
// Distance of the region's pose inside its boundary (negative outside).
double pose_clearance(const msg::PlanarRegion& g);
// The gait's swing sets as leg masks (bit i = leg i), in cycle order; acyclic: the allowed sets.
std::vector<unsigned> gait_sets(Gait gait, bool acyclic);

// Horizontal distance of a torso position from the line through the feet of `a` that are not in
// `moved` (bit per leg), when exactly two are; 0 for any other swing set.
double support_offset(const msg::Stance& a, unsigned moved, const Eigen::Vector3d& torso);

// Checks one transition a -> b (b's moved feet given by `moved`, a leg mask) toward the local goal
// (its yaw bounds the heading, max_heading_error). Empty when valid.
std::string check_transition(const msg::PlanarRegions& r, const FootholdSearchParams& p, const msg::Stance& a,
                             const msg::Stance& b, unsigned moved, const msg::PoseData& goal);

struct Report {
  std::string error;  // empty: every constraint holds at every step
  double cost = 0;    // sum of edge_cost() over the transitions
  double goal_distance = 0;
  int first_phase = -1;
};
// Checks a whole plan against the request it answered.
Report check_plan(const msg::PlanarRegions& r, const FootholdSearchParams& p, const FootholdRequest& req,
                  const msg::FootholdPlan& plan);
// Checks a hand-made stance sequence (starting with the start stance); fills cost to the first
// stance within the goal tolerance (goal_distance: of that stance, or the last one).
Report check_sequence(const msg::PlanarRegions& r, const FootholdSearchParams& p, const msg::PoseData& goal,
                      const std::vector<msg::Stance>& seq);

// Exhaustive search (depth-first with an exact branch-and-bound) over every stance sequence of
// at most max_transitions transitions satisfying the constraints above. Returns the least cost
// of a sequence whose last nominal torso lies within the goal tolerance, or +inf.
struct OracleResult {
  double cost = 0;
  int transitions = -1;
  std::uint64_t sequences = 0;  // partial sequences visited
};
OracleResult exhaustive(const msg::PlanarRegions& r, const FootholdSearchParams& p, const FootholdRequest& req,
                        int max_transitions);

}  // namespace quadpips::planning::check
