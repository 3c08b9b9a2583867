#pragma once
// Foothold search (paper Sec. V-C): A* over the contact mode family transition graph G_foot.
//
// A contact mode family is a partial stance: the stance feet, each on a different planar region
// (footholds are region poses q_phi, as in the paper). An edge between two families is a full
// stance. The search state used here is a family together with the full stance it was entered
// by, because the swing-distance constraint needs the lift-off points of the swing feet; the
// plan is the sequence of those full stances. The graph is built lazily from the start stance:
// expanding a family enumerates the candidates that satisfy, in order,
//   contact sequence  the swing set is the gait's next one (trot / standing trot: LF+RH then
//                     RF+LH; static walk: LH, LF, RH, RF); acyclic mode: any diagonal pair or
//                     single foot (ours: acyclic_when_stuck, where the cycle leads nowhere);
//   reachability      each touchdown region's pose lies inside the foot's superquadric (eq.
//                     superquadrics) placed in the current nominal torso frame (or, with
//                     reach_at_touchdown, in the new stance's); it differs from
//                     the region the foot lifts off and from every other stance foot's region;
//   stance stability  in the new full stance, |w - w_ideal| / w_ideal < eps_w for the front and
//                     hind widths and |l - l_ideal| / l_ideal < eps_l for the left and right
//                     lengths, measured in the stance's nominal torso frame (signed: a left foot
//                     right of its right foot is a negative width); (ours) a bound the stance
//                     before already breaks (the executed start) may stay broken, no worse;
//   swing distance    ||p_liftoff - p_touchdown|| <= d_max_swing;
//   heading           (ours) the new stance's nominal torso heading within max_heading_error of
//                     q_LG's yaw, or nearer to it than the stance before's;
//   support line      (ours) with two feet swinging, the nominal torsos before and after lie
//                     within max_support_offset of the line through the two stance feet;
//   clearance         the touchdown region's pose lies min_clearance inside its boundary (ours:
//                     the swing TO's margin, so the TO never refuses a foothold for it);
//   kinematics        where a StanceFeasibility is set (ours): the swing TO's own IK reaches the
//                     new stance from a torso near its nominal one.
// Edge weight: the distance between consecutive nominal torso positions plus step_cost, plus
// (ours) stance_cost x sum_i |y_t'(p_i - torso) -+ w_ideal / 2| over the new stance's feet,
// yaw_cost x |heading change|, sync_cost x ||(step_a - step_b)_xy|| for two swing feet, and
// clearance_cost x max(0, preferred_clearance - c) per touchdown, c its region's
// msg::real_edge_clearance.
// Heuristic: w (1 + step_cost / d_torso_max) max(0, ||p_torso - p_LG|| - goal_tolerance), where
// d_torso_max bounds the torso motion of one transition (half the swing distance, plus what the
// mean normal can move the torso on tilted regions). With w = 1 it is admissible and consistent
// and the plan is optimal for this cost (the paper's A*); w > 1 is weighted A*, whose cost stays
// within w of the optimum. Goal: nominal torso within goal_tolerance of q_LG. Among equal
// priorities the deeper family is expanded first; every tie is broken deterministically.
//
// Nominal torso pose of a full stance: z_t = normalised mean of the four footholds' region
// normals (world z for a foot on no region); heading v = f + (l_y, -l_x, 0) with
// f = (p_LF + p_RF - p_LH - p_RH) / 2, l = (p_LF + p_LH - p_RF - p_RH) / 2 (xy parts);
// x_t = v projected into the plane normal to z_t, normalised; y_t = z_t x x_t; position = mean
// foothold + h_nom z_t (torso_placement: normal, the paper), or that point moved horizontally to
// stand above the mean foothold (torso_placement: gravity, ours).
//
// Real time: all storage (nodes, hash, heap, candidate lists) is sized at construction from the
// parameters; plan() allocates nothing, throws nothing, and is bounded by max_expansions,
// max_nodes, max_time_ms and msg::kMaxStances stances.
#include <array>
#include <cstdint>
#include <optional>
#include <memory>
#include <string>
#include <string_view>

#include "common/msg/messages.hpp"

namespace quadpips::config {
class Node;
}

namespace quadpips::planning {

// Feet, in the order used everywhere (docs/architecture.md s.4).
enum Leg : std::uint8_t { kLF = 0, kRF = 1, kLH = 2, kRH = 3 };
inline constexpr std::uint8_t leg_bit(std::size_t leg) { return static_cast<std::uint8_t>(1u << leg); }

enum class Gait : std::uint8_t {
  kStandingTrot = 0,  // LF+RH, all four, RF+LH, all four (the authors' gait)
  kTrot,              // the same swing-set cycle; differs only in timing, which is not planned here
  kStaticWalk,        // one foot at a time: LH, LF, RH, RF
};
const char* to_string(Gait g);

// The swing sets of a gait's cycle (bit masks of leg_bit), or of acyclic planning.
struct SwingCycle {
  std::array<std::uint8_t, 6> sets{};
  std::uint8_t count = 0;
};
SwingCycle swing_cycle(Gait gait, bool acyclic);

// Reachable volume of one foot (eq. superquadrics): the points (x, y, z) of the torso frame with
// |(x - x0)/a|^d + |(y - y0)/b|^e + |(z - z0)/c|^f <= 1. Given for LF; the other legs mirror x
// (hind) and y (right) of the centre.
struct SuperquadricReach {
  std::array<double, 3> semi_axes{0.2, 0.15, 0.15};  // a, b, c (m)
  std::array<double, 3> exponents{5.0, 5.0, 5.0};    // d, e, f
  std::array<double, 3> centre{0.225, 0.2, -0.275};  // x0, y0, z0 of LF (m)

  std::array<double, 3> centre_of(std::size_t leg) const;
  // p: point in the nominal torso frame.
  bool contains(std::size_t leg, const std::array<double, 3>& p) const;
};

struct IdealStance {
  double width = 0.25;            // m, w_ideal
  double length = 0.35;           // m, l_ideal
  double max_width_error = 0.5;   // relative: eps_width / w_ideal
  // Relative (ours; unset: max_width_error, the paper's symmetric bound): how much narrower than
  // w_ideal a stance may be. A 0.5 m beam takes ANYmal C's feet 0.46 m apart at most (0.60 ideal),
  // while a 0.85 m wide stance must still be rejected (the parallel beams).
  std::optional<double> max_narrowing;
  double narrowing() const { return max_narrowing.value_or(max_width_error); }
  double max_length_error = 0.5;  // relative: eps_length / l_ideal
  // Relative to l_ideal (ours; 0 = any, the paper): how far a left foot may lie ahead of or behind
  // its right neighbour (front pair, hind pair) along the stance's heading. A trot staggers them
  // by up to one swing; a stance sheared further on a beam had no stable successor.
  double max_shear = 0.0;
};

struct FootholdSearchParams {
  double nominal_torso_height = 0.325;  // m
  // m, the robot's foot sphere (the robot YAML; set by the caller): measured feet are sphere
  // centres, footholds are contact points on the regions.
  double foot_radius = 0.0;
  std::array<double, 2> hip{0.1934, 0.0465};  // LF hip (x, y) in the torso frame (views)
  double max_swing_distance = 0.25;     // m, d^max_swing
  IdealStance stance{};
  SuperquadricReach reach{};
  Gait gait = Gait::kStandingTrot;
  bool acyclic = false;
  // Ours: when the gait's swing sets have led nowhere from the same start for stuck_time (each
  // plan the start alone, the goal not reached, no first phase requested), plan again
  // acyclically (any diagonal pair or single foot; the paper's contact mode families allow
  // both). A stance sheared across a beam or twisted over a barrier has no stable diagonal step,
  // yet one foot at a time straightens it; the robot otherwise stood on it until the time limit.
  // Most such plans are transient (the next regions update gives a diagonal step): the wait
  // leaves those to the gait. Ignored in acyclic mode.
  bool acyclic_when_stuck = false;
  double stuck_time = 0.0;              // s, measured on the regions' t_sample
  // Reachability in the current nominal torso frame, where the feet lift off (the paper), or in
  // the new stance's, where they touch down (the swing TO moves the torso across the transition,
  // so touchdown is where the leg must reach; lets a short robot cross stones pitched at half
  // its body length, where lift-off reach deadlocks).
  bool reach_at_touchdown = false;
  // Ours: the nominal torso above the mean foothold along gravity (true) instead of along the mean
  // normal (the paper). On a slope of angle a the paper's torso stands h_nom sin a downhill of its
  // feet (ANYmal C on a 10 deg ramp: 0.10 m), so the centre of mass lies off both diagonals of the
  // stance and the trot tips toward a swinging foot; above the feet it lies where they cross.
  bool torso_over_feet = false;
  double goal_tolerance = 0.25;         // m
  // m, ours: when q_LG is the global goal (the torso path reached it). The trial's goal radius is
  // measured on the real torso, a few cm off the nominal one: stopping at 0.25 m never got in.
  // 0: goal_tolerance.
  double final_goal_tolerance = 0.0;
  double step_cost = 0.01;              // m per transition
  // Ours (the paper's edge weight is the torso distance alone, so every stance shape within the
  // stability bounds ties and the plan wanders): metres added per metre of the new stance's feet
  // away sideways from the ideal stance (+-w/2 across its nominal torso frame, summed over the
  // feet; along it a trot's feet lead and trail by half a step by design), and per radian of
  // heading change. 0: the paper.
  double stance_cost = 0.0;
  double yaw_cost = 0.0;
  // Ours: metres per metre of the difference between two swing feet's steps (xy): a diagonal pair
  // that steps alike (a straight trot) costs nothing, one foot racing ahead of its partner does.
  double sync_cost = 0.0;
  // Ours: with two feet swinging, both nominal torsos of the transition (before and after) lie
  // within this of the line through the two stance feet (m, horizontal; 0: any). The CoM starts
  // and ends the swing that far off its support line, and the further off, the faster it has to
  // move across toward it, and the more a small error then grows (an inverted pendulum about the
  // line).
  double max_support_offset = 0.0;
  // Ours: a new stance's nominal torso heading lies within this of q_LG's yaw (rad; 0: any), or
  // turns toward it. The stability test measures widths and lengths in the stance's own frame, so
  // a stance skewed into a parallelogram (the feet of a pair half a body length apart along the
  // way) passes it with its heading turned; the robot, facing the torso path, stands on it askew.
  double max_heading_error = 0.0;
  // A touchdown region's pose must lie this far inside its boundary (msg::region_clearance): the
  // margin the swing TO keeps (one feasibility model for both). 0: any region.
  double min_clearance = 0.0;           // m
  // Ours, per robot: metres added per metre a touchdown region's pose lies less than
  // preferred_clearance inside its real edges (msg::real_edge_clearance: where the surface ends,
  // not where a coplanar neighbour goes on). A foot lands a few cm off its foothold and its
  // sphere overhangs an edge by its radius: ANYmal C's feet planned a few cm from a divot's or
  // the ramp's edge slid off (ramped balance beam). 0: none.
  double preferred_clearance = 0.0;     // m
  double clearance_cost = 0.0;          // m per m
  // Ours, per robot: a touchdown region's pose must lie this far inside its real edges
  // (msg::real_edge_clearance). A region narrower than the foot's contact sphere is no foothold:
  // the crown of a barrier lying across the beam is a level strip a few cm wide that the
  // steppability network can miss, and a foot stood on it slides off (obstructed balance beam).
  // 0: any.
  double min_edge_clearance = 0.0;      // m
  double heuristic_weight = 1.0;        // 1: A* (optimal); > 1: weighted A*, cost <= weight x optimal
  std::uint32_t max_expansions = 4000;
  std::uint32_t max_nodes = 50000;      // storage, sized at construction
  double max_time_ms = 12.0;            // 0 = none (deterministic)

  // Reads `foothold_search` and `robots.<robot>` of config/planning.yaml (README-planning.md).
  static FootholdSearchParams from_config(const config::Node& root, std::string_view robot);
  static FootholdSearchParams load(const std::string& file, std::string_view robot);
};

struct FootholdRequest {
  // The current full stance: foot positions (world) and their regions (PlanarRegion::id, or
  // msg::kNoRegion). A start foot keeps its measured position until it first swings.
  msg::Stance start{};
  msg::PoseData local_goal{};  // q_LG
  bool final_goal = false;     // q_LG is the global goal (final_goal_tolerance applies)
  // Index into swing_cycle(gait, false) of the first swing set; -1 lets the search choose.
  // Ignored in acyclic mode.
  int first_phase = -1;
};

enum class FootholdOutcome : std::uint8_t {
  kNone = 0,
  kReachedGoal,      // the last stance's nominal torso is within goal_tolerance of q_LG
  kExpansionBudget,  // max_expansions spent: the best partial plan toward q_LG
  kTimeBudget,       // max_time_ms spent: the best partial plan toward q_LG
  kNodeCapacity,     // max_nodes contact mode families stored: the best partial plan
  kExhausted,        // every stance reachable from the start (within msg::kMaxStances) was
                     // expanded and none reaches q_LG: the goal is out of reach
  kNoRegions,        // no steppable region
  kBadStart,         // the start stance is not a full stance, or the base state is invalid
  kNoLocalGoal,      // step(): the torso path is invalid
};
// A sentence for logs and the CLI (static storage).
const char* describe(FootholdOutcome o);

struct FootholdSearchStats {
  FootholdOutcome outcome = FootholdOutcome::kNone;
  std::uint32_t expansions = 0;
  std::uint32_t nodes = 0;        // contact mode families stored
  std::uint64_t candidates = 0;   // full stances evaluated against the constraints
  double plan_cost = 0;           // cost of the returned stances (edge weights summed)
  double goal_distance = 0;       // ||nominal torso of the last stance - p_LG||
  // Why candidates were turned away (per swing foot and region, or per full stance): what the
  // search saw when a plan comes back short.
  std::uint64_t rejected_swing_distance = 0;  // touchdown region farther than d_max_swing
  std::uint64_t rejected_reach = 0;           // outside the superquadric
  std::uint64_t rejected_degenerate = 0;      // full stance with no nominal torso frame
  std::uint64_t rejected_stability = 0;       // full stance outside the ideal stance's errors
  std::uint64_t rejected_heading = 0;         // nominal torso heading off q_LG's by more than max_heading_error
  std::uint64_t rejected_support = 0;         // a torso off the diagonal support line by more than max_support_offset
  std::uint64_t rejected_clearance = 0;       // touchdown region too small for a margin (min_clearance, min_edge_clearance)
  std::uint64_t rejected_kinematics = 0;      // no torso pose reaches the stance (StanceFeasibility)
  std::uint32_t start_on_regions = 0;         // start feet on a region (of 4)
  // The gait's cycle had no successor and the plan is the acyclic retry's (acyclic_when_stuck);
  // the counts above then sum both searches.
  bool acyclic_retry = false;
  double stuck_for = 0.0;  // s the gait's cycle has led nowhere from this start (0: it leads on)
};

// A kinematic check of a full stance that the planner shares with the whole-body planner after
// it (the swing TO owns it, planning/swing_to's StanceKinematics): true when a torso pose near
// the stance's nominal one reaches every foot inside the joint limits. One feasibility model, so
// the planner never proposes a stance the TO must refuse.
class StanceFeasibility {
 public:
  virtual ~StanceFeasibility() = default;
  // torso: the nominal torso pose; contact[i], normal[i]: foot i's contact point and surface
  // normal (world). Allocation-free.
  virtual bool reachable(const msg::PoseData& torso, const std::array<msg::Vec3f, msg::kLegs>& contact,
                         const std::array<msg::Vec3f, msg::kLegs>& normal) const noexcept = 0;
};

class FootholdSearch {
 public:
  explicit FootholdSearch(const FootholdSearchParams& params);
  ~FootholdSearch();
  FootholdSearch(const FootholdSearch&) = delete;
  FootholdSearch& operator=(const FootholdSearch&) = delete;

  // Executive step: the start stance from the base state's feet (each snapped to the region
  // under it), q_LG from the torso path. The returned plan is valid until the next call.
  const msg::FootholdPlan& step(const msg::PlanarRegions& regions, const msg::BaseState& state,
                                const msg::TorsoPath& torso);

  // Receding plans (ours): answers a continuation request (ReplanRequest::continuation) by
  // planning on from request.end, the last stance of the plan being executed, so that the
  // reference goes on without a stop. Its feet keep their positions (they will be there) and take
  // the regions of `regions` that contain them (as start_stance); the first swing set is the one
  // after the step request.before -> request.end; plan.continues = request.t_sample. A foot
  // that no region of `regions` holds gives no plan (kNoPlan, outcome kBadStart): the robot then
  // stops and plans from where it stands. The returned plan is valid until the next call.
  const msg::FootholdPlan& continue_from(const msg::PlanarRegions& regions, const msg::ReplanRequest& request,
                                         const msg::TorsoPath& torso);

  // Plans from an explicit start stance. out.stances[0] is the start; every later stance is a
  // full stance with its nominal torso pose. out.status: kReachedGoal; kPartial when a budget
  // ran out (the best partial plan toward q_LG: least distance, then least cost); kNoPlan when
  // the goal is out of reach (kExhausted: the stances are still the best approach, count >= 1)
  // or the input is unusable (count = 0). stats() says which.
  void plan(const msg::PlanarRegions& regions, const FootholdRequest& request, msg::FootholdPlan& out);

  // The start stance step() uses: each foot's contact point (its measured centre less the foot
  // radius along the region normal, or world z) on the steppable region whose polygon contains it
  // (within 5 cm of the plane), else the nearest region centroid within 10 cm, else kNoRegion.
  msg::Stance start_stance(const msg::PlanarRegions& regions, const msg::BaseState& state) const;
  // A planned stance's footholds (contact points) on the regions of `regions` that contain them,
  // by the same rule; positions and torso unchanged.
  msg::Stance start_stance(const msg::PlanarRegions& regions, const msg::Stance& planned) const;
  // The index into swing_cycle(gait, false) of the swing set after the step from -> to (the feet
  // that moved), or -1 when that step is not one of the cycle's (acyclic: -1).
  int phase_after(const msg::Stance& from, const msg::Stance& to) const;

  void set_gait(Gait gait);
  void set_acyclic(bool acyclic);
  // The kinematic check every new stance must pass (nullptr: none, the paper's superquadrics
  // alone). The caller keeps it alive.
  void set_feasibility(const StanceFeasibility* f);

  const FootholdSearchStats& stats() const;
  const FootholdSearchParams& params() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace quadpips::planning
