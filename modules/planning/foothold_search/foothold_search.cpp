#include "planning/foothold_search/foothold_search.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include "common/bounded_heap.hpp"
#include "common/clock.hpp"
#include "common/config/config.hpp"
#include "common/math/se3.hpp"
#include "common/msg/region_geometry.hpp"

namespace quadpips::planning {

using math::Vec3;

namespace {

constexpr std::size_t kLegs = msg::kLegs;
// Point indices: regions use their index in PlanarRegions (< kMaxRegions); the start feet use
// kStartPoint + leg, so that a start foot keeps its measured position until it swings.
constexpr std::size_t kStartPoint = msg::kMaxRegions;
constexpr std::size_t kPoints = msg::kMaxRegions + kLegs;
static_assert(kPoints <= 512, "point indices are packed in 9 bits");
constexpr std::uint8_t kAnyPhase = 0xFF;

// Uniform xy grid with per-cell linked lists, sized once (see torso_search.cpp for the twin).
class PointGrid {
 public:
  static constexpr int kMaxCellsPerAxis = 64;
  void allocate(std::size_t max_points) {
    head_.assign(static_cast<std::size_t>(kMaxCellsPerAxis) * kMaxCellsPerAxis, -1);
    next_.assign(max_points, -1);
  }
  void reset(double min_x, double min_y, double max_x, double max_y, double cell) {
    const double span = std::max(max_x - min_x, max_y - min_y);
    cell_ = std::max({cell, span / (kMaxCellsPerAxis - 1), 1e-3});
    x0_ = min_x;
    y0_ = min_y;
    nx_ = std::min(kMaxCellsPerAxis, static_cast<int>((max_x - min_x) / cell_) + 1);
    ny_ = std::min(kMaxCellsPerAxis, static_cast<int>((max_y - min_y) / cell_) + 1);
    std::fill(head_.begin(), head_.begin() + static_cast<std::ptrdiff_t>(nx_ * ny_), -1);
  }
  void insert(std::int32_t idx, double x, double y) {
    const std::size_t c = static_cast<std::size_t>(clamp_y(y) * nx_ + clamp_x(x));
    next_[static_cast<std::size_t>(idx)] = head_[c];
    head_[c] = idx;
  }
  template <class F>
  void for_each_near(double x, double y, F&& f) const {
    const int cx = clamp_x(x), cy = clamp_y(y);
    for (int j = std::max(0, cy - 1); j <= std::min(ny_ - 1, cy + 1); ++j) {
      for (int i = std::max(0, cx - 1); i <= std::min(nx_ - 1, cx + 1); ++i) {
        for (std::int32_t k = head_[static_cast<std::size_t>(j * nx_ + i)]; k >= 0;
             k = next_[static_cast<std::size_t>(k)]) {
          f(k);
        }
      }
    }
  }

 private:
  int clamp_x(double x) const { return std::clamp(static_cast<int>(std::floor((x - x0_) / cell_)), 0, nx_ - 1); }
  int clamp_y(double y) const { return std::clamp(static_cast<int>(std::floor((y - y0_) / cell_)), 0, ny_ - 1); }
  std::vector<std::int32_t> head_, next_;
  double x0_ = 0, y0_ = 0, cell_ = 1;
  int nx_ = 1, ny_ = 1;
};

using HeapEntry = SearchEntry;
using Heap = BoundedSearchHeap;

Vec3 to_vec(const msg::Vec3f& v) { return Vec3(v[0], v[1], v[2]); }
msg::Vec3f to_arr(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

std::uint64_t mix(std::uint64_t x) {  // splitmix64 finaliser
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ULL;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebULL;
  x ^= x >> 31;
  return x;
}

bool inside_convex(const msg::PlanarRegion& r, double x, double y) {
  const std::size_t n = r.n_vertices;
  if (n < 3) return false;
  for (std::size_t i = 0; i < n; ++i) {
    const auto& a = r.boundary[i];
    const auto& b = r.boundary[(i + 1) % n];
    if ((b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0]) < -1e-9) return false;  // CCW
  }
  return true;
}

}  // namespace

// ------------------------------------------------------------------------------- small API

const char* to_string(Gait g) {
  switch (g) {
    case Gait::kStandingTrot: return "standing_trot";
    case Gait::kTrot: return "trot";
    case Gait::kStaticWalk: return "static_walk";
  }
  return "?";
}

SwingCycle swing_cycle(Gait gait, bool acyclic) {
  SwingCycle c;
  const std::uint8_t lf = leg_bit(kLF), rf = leg_bit(kRF), lh = leg_bit(kLH), rh = leg_bit(kRH);
  if (acyclic) {
    c.sets = {static_cast<std::uint8_t>(lf | rh), static_cast<std::uint8_t>(rf | lh), lf, rf, lh, rh};
    c.count = 6;
  } else if (gait == Gait::kStaticWalk) {
    c.sets = {lh, lf, rh, rf, 0, 0};
    c.count = 4;
  } else {
    c.sets = {static_cast<std::uint8_t>(lf | rh), static_cast<std::uint8_t>(rf | lh), 0, 0, 0, 0};
    c.count = 2;
  }
  return c;
}

std::array<double, 3> SuperquadricReach::centre_of(std::size_t leg) const {
  const double sx = (leg == kLF || leg == kRF) ? 1.0 : -1.0;
  const double sy = (leg == kLF || leg == kLH) ? 1.0 : -1.0;
  return {sx * centre[0], sy * centre[1], centre[2]};
}

bool SuperquadricReach::contains(std::size_t leg, const std::array<double, 3>& p) const {
  const auto c = centre_of(leg);
  double sum = 0;
  for (std::size_t i = 0; i < 3; ++i) {
    const double u = std::abs((p[i] - c[i]) / semi_axes[i]);
    if (u > 1.0) return false;  // one term alone exceeds 1
    sum += std::pow(u, exponents[i]);
  }
  return sum <= 1.0;
}

const char* describe(FootholdOutcome o) {
  switch (o) {
    case FootholdOutcome::kNone: return "no plan requested yet";
    case FootholdOutcome::kReachedGoal: return "reached the local goal";
    case FootholdOutcome::kExpansionBudget:
      return "expansion budget spent before reaching the local goal: best partial plan toward it";
    case FootholdOutcome::kTimeBudget:
      return "time budget spent before reaching the local goal: best partial plan toward it";
    case FootholdOutcome::kNodeCapacity:
      return "node storage full before reaching the local goal: best partial plan toward it";
    case FootholdOutcome::kExhausted:
      return "local goal out of reach: every stance reachable from the start was expanded and none "
             "satisfies the constraints near the goal (the stances are the closest approach)";
    case FootholdOutcome::kNoRegions: return "no steppable planar region";
    case FootholdOutcome::kBadStart: return "unusable start (invalid base state or not a full stance)";
    case FootholdOutcome::kNoLocalGoal: return "no local goal (the torso path is invalid)";
  }
  return "?";
}

// ------------------------------------------------------------------------------- parameters

FootholdSearchParams FootholdSearchParams::from_config(const config::Node& root, std::string_view robot) {
  // The top-level and per-robot maps are shared with torso_search; both check the full list.
  root.expect_only({"torso_search", "foothold_search", "robots"});
  const config::Node robots = root.at("robots");
  robots.expect_only({"go2", "anymal_c"});
  if (!robots.has(robot)) robots.fail("no robot '" + std::string(robot) + "' (expected go2 or anymal_c)");
  const config::Node r = robots.at(robot);
  r.expect_only({"nominal_torso_height", "hip", "torso_search", "foothold_search", "swing_to"});

  FootholdSearchParams p;
  const config::Node fs = root.at("foothold_search");
  fs.expect_only({"gait", "acyclic", "acyclic_when_stuck", "stuck_time", "goal_tolerance", "final_goal_tolerance", "step_cost", "stance_cost", "yaw_cost", "max_heading_error", "sync_cost", "min_clearance",
                  "heuristic_weight", "max_expansions", "max_nodes", "max_time_ms", "reach_frame", "torso_placement"});
  const std::string gait = fs.get_enum("gait", {"standing_trot", "trot", "static_walk"});
  p.gait = gait == "trot" ? Gait::kTrot : gait == "static_walk" ? Gait::kStaticWalk : Gait::kStandingTrot;
  p.acyclic = fs.get_bool("acyclic");
  p.acyclic_when_stuck = fs.get_bool_or("acyclic_when_stuck", false);
  p.stuck_time = fs.get_double_or("stuck_time", 0.0, 0.0, 60.0);
  p.reach_at_touchdown = fs.get_enum_or("reach_frame", "liftoff", {"liftoff", "touchdown"}) == "touchdown";
  p.torso_over_feet = fs.get_enum_or("torso_placement", "normal", {"normal", "gravity"}) == "gravity";
  p.goal_tolerance = fs.get_double("goal_tolerance", 0.0, 10.0);
  p.final_goal_tolerance = fs.get_double_or("final_goal_tolerance", 0.0, 0.0, 10.0);
  p.step_cost = fs.get_double("step_cost", 0.0, 10.0);
  p.stance_cost = fs.get_double_or("stance_cost", 0.0, 0.0, 100.0);
  p.yaw_cost = fs.get_double_or("yaw_cost", 0.0, 0.0, 100.0);
  p.max_heading_error = fs.get_double_or("max_heading_error", 0.0, 0.0, M_PI);
  p.sync_cost = fs.get_double_or("sync_cost", 0.0, 0.0, 100.0);
  p.min_clearance = fs.get_double_or("min_clearance", 0.0, 0.0, 1.0);
  p.heuristic_weight = fs.get_double("heuristic_weight", 1.0, 10.0);
  p.max_expansions = static_cast<std::uint32_t>(fs.get_int("max_expansions", 1, 100000000));
  p.max_nodes = static_cast<std::uint32_t>(fs.get_int("max_nodes", 16, 16000000));
  p.max_time_ms = fs.get_double("max_time_ms", 0.0, 100000.0);

  p.nominal_torso_height = r.get_double("nominal_torso_height", 0.05, 2.0);
  p.hip = r.get_array<2>("hip", 0.0, 2.0);
  const config::Node rf = r.at("foothold_search");
  rf.expect_only(
      {"max_swing_distance", "max_support_offset", "preferred_clearance", "clearance_cost", "min_edge_clearance", "stance",
       "reachability"});
  p.max_swing_distance = rf.get_double("max_swing_distance", 0.01, 3.0);
  p.max_support_offset = rf.get_double_or("max_support_offset", 0.0, 0.0, 1.0);
  p.preferred_clearance = rf.get_double_or("preferred_clearance", 0.0, 0.0, 1.0);
  p.clearance_cost = rf.get_double_or("clearance_cost", 0.0, 0.0, 100.0);
  p.min_edge_clearance = rf.get_double_or("min_edge_clearance", 0.0, 0.0, 1.0);
  const config::Node st = rf.at("stance");
  st.expect_only({"ideal_width", "ideal_length", "max_width_error", "max_narrowing", "max_length_error", "max_shear"});
  p.stance.width = st.get_double("ideal_width", 0.01, 3.0);
  p.stance.length = st.get_double("ideal_length", 0.01, 3.0);
  p.stance.max_width_error = st.get_double("max_width_error", 0.0, 10.0);
  p.stance.max_length_error = st.get_double("max_length_error", 0.0, 10.0);
  p.stance.max_shear = st.get_double_or("max_shear", 0.0, 0.0, 10.0);
  if (st.has("max_narrowing")) p.stance.max_narrowing = st.get_double("max_narrowing", 0.0, 1.0);
  const config::Node re = rf.at("reachability");
  re.expect_only({"semi_axes", "exponents", "centre"});
  p.reach.semi_axes = re.get_array<3>("semi_axes", 1e-3, 5.0);
  p.reach.exponents = re.get_array<3>("exponents", 0.1, 100.0);
  p.reach.centre = re.get_array<3>("centre", -5.0, 5.0);
  return p;
}

FootholdSearchParams FootholdSearchParams::load(const std::string& file, std::string_view robot) {
  return from_config(config::Node::load_file(file), robot);
}

// ------------------------------------------------------------------------------- search

struct FootholdSearch::Impl {
  // A contact mode family with the full stance it was entered by (see the header).
  struct ContactModeFamily {
    std::array<std::uint16_t, kLegs> foot{};  // point index per leg (the entering full stance)
    std::uint8_t phase = kAnyPhase;           // index of the next swing set in the cycle
    std::uint8_t depth = 0;                   // stances before this one
    std::uint8_t closed = 0;
    std::int32_t parent = -1;
    double g = 0;
    double goal_distance = 0;
    Vec3 torso = Vec3::Zero();  // nominal torso position
    Vec3 x_axis = Vec3::UnitX();
    Vec3 z_axis = Vec3::UnitZ();
  };
  struct HashEntry {
    std::uint64_t key = 0;
    std::int32_t node = -1;
    std::uint32_t gen = 0;
  };

  FootholdSearchParams p;
  SwingCycle cycle;
  const StanceFeasibility* feasibility = nullptr;

  // Points: regions by message index, then the four start feet.
  std::vector<Vec3> point, normal;
  std::vector<std::int32_t> region_of;  // region index of a point (-1: none)
  std::vector<std::uint8_t> steppable;
  std::vector<std::uint8_t> fits;  // the region's pose lies min_clearance inside it
  std::vector<double> edge_cost;   // clearance_cost x the shortfall of its clearance (m)
  std::uint32_t n_regions = 0;
  PointGrid grid;

  std::vector<ContactModeFamily> nodes;
  std::uint32_t n_nodes = 0;
  std::vector<HashEntry> table;
  std::uint64_t table_mask = 0;
  std::uint32_t gen = 0;
  Heap heap;
  std::array<std::vector<std::uint16_t>, 2> cand;  // candidate touchdown regions per swing foot
  std::vector<std::int32_t> chain;
  bool capacity_hit = false;

  Vec3 goal = Vec3::Zero();
  double goal_yaw = 0.0;  // q_LG's heading (rad)
  double tolerance = 0.25;  // of this plan: goal_tolerance, or final_goal_tolerance at the global goal
  double h_scale = 1.0;  // heuristic per metre of distance beyond the tolerance (see plan())
  // acyclic_when_stuck: since when (t_sample) the gait's cycle has led nowhere from stuck_feet.
  static constexpr double kSameStart = 0.02;  // m, per foot: the robot standing on one stance
  TimeNs stuck_since = -1;
  std::array<Vec3, kLegs> stuck_feet{};
  FootholdSearchStats stats;
  msg::FootholdPlan out;

  explicit Impl(const FootholdSearchParams& params) : p(params) {
    cycle = swing_cycle(p.gait, p.acyclic);
    point.resize(kPoints);
    normal.resize(kPoints);
    region_of.resize(kPoints);
    steppable.resize(kPoints);
    fits.resize(kPoints);
    edge_cost.assign(kPoints, 0.0);
    grid.allocate(kPoints);
    nodes.resize(p.max_nodes);
    std::size_t cap = 1;
    while (cap < 2 * static_cast<std::size_t>(p.max_nodes)) cap <<= 1;
    table.resize(cap);
    table_mask = cap - 1;
    heap.allocate(4 * static_cast<std::size_t>(p.max_nodes));
    for (auto& c : cand) c.resize(kPoints);
    chain.resize(msg::kMaxStances);
  }

  static std::uint64_t key_of(const std::array<std::uint16_t, kLegs>& f, std::uint8_t phase) {
    return static_cast<std::uint64_t>(f[0]) | static_cast<std::uint64_t>(f[1]) << 9 |
           static_cast<std::uint64_t>(f[2]) << 18 | static_cast<std::uint64_t>(f[3]) << 27 |
           static_cast<std::uint64_t>(phase) << 36;
  }

  // Slot for key: either the entry holding it (gen current) or a free one to claim.
  HashEntry& slot(std::uint64_t key) {
    std::uint64_t i = mix(key) & table_mask;
    for (;;) {
      HashEntry& e = table[i];
      if (e.gen != gen || e.key == key) return e;
      i = (i + 1) & table_mask;
    }
  }

  // Nominal torso of a full stance (header); false when degenerate.
  bool nominal_torso(const std::array<std::uint16_t, kLegs>& f, Vec3& t, Vec3& x, Vec3& z) const {
    const Vec3& lf = point[f[kLF]];
    const Vec3& rf = point[f[kRF]];
    const Vec3& lh = point[f[kLH]];
    const Vec3& rh = point[f[kRH]];
    z = normal[f[0]] + normal[f[1]] + normal[f[2]] + normal[f[3]];
    const double zn = z.norm();
    if (zn < 1e-9) return false;
    z /= zn;
    const Vec3 fwd = 0.5 * (lf + rf - lh - rh);
    const Vec3 left = 0.5 * (lf + lh - rf - rh);
    const Vec3 v(fwd.x() + left.y(), fwd.y() - left.x(), 0.0);
    x = v - v.dot(z) * z;
    const double xn = x.norm();
    if (xn < 1e-9) return false;
    x /= xn;
    const Vec3 centre = 0.25 * (lf + rf + lh + rh);
    t = centre + p.nominal_torso_height * z;
    if (p.torso_over_feet) t.head<2>() = centre.head<2>();
    return true;
  }

  // The six shape measures of a full stance in the frame (x, z), each as its deviation from the
  // ideal stance over its bound (>= 1: the bound is broken): front and hind width (narrower or
  // wider), left and right length, front and hind shear.
  std::array<double, 6> shape_excess(const std::array<std::uint16_t, kLegs>& f, const Vec3& x, const Vec3& z) const {
    const Vec3 y = z.cross(x);
    const Vec3& lf = point[f[kLF]];
    const Vec3& rf = point[f[kRF]];
    const Vec3& lh = point[f[kLH]];
    const Vec3& rh = point[f[kRH]];
    const double w_lim = p.stance.max_width_error * p.stance.width;
    const double n_lim = p.stance.narrowing() * p.stance.width;
    const double l_lim = p.stance.max_length_error * p.stance.length;
    const double s_lim = p.stance.max_shear > 0.0 ? p.stance.max_shear * p.stance.length
                                                  : std::numeric_limits<double>::infinity();
    const auto width = [&](double w) { return w >= p.stance.width ? (w - p.stance.width) / w_lim : (p.stance.width - w) / n_lim; };
    return {width(y.dot(lf - rf)),
            width(y.dot(lh - rh)),
            std::abs(x.dot(lf - lh) - p.stance.length) / l_lim,
            std::abs(x.dot(rf - rh) - p.stance.length) / l_lim,
            std::abs(x.dot(lf - rf)) / s_lim,
            std::abs(x.dot(lh - rh)) / s_lim};
  }

  // Stance stability of f (frame x, z), entered from u whose shape measures in its own frame
  // are eu: every shape measure inside its bound, or, for a bound u broke, no worse than u's (in
  // u's frame or measured in f's). A stance the robot already stands in outside a bound (the
  // executed start, touchdowns some cm off their plan) may step toward the bounds, never away; a
  // bound u kept stays kept, however the frame turns.
  bool stable(const std::array<std::uint16_t, kLegs>& f, const ContactModeFamily& u, const std::array<double, 6>& eu,
              const Vec3& x, const Vec3& z) const {
    const std::array<double, 6> e = shape_excess(f, x, z);
    bool eu_here_known = false;
    std::array<double, 6> eu_here{};
    for (std::size_t i = 0; i < e.size(); ++i) {
      if (e[i] < 1.0) continue;
      if (eu[i] < 1.0) return false;  // the common case: u kept the bound f breaks
      if (!eu_here_known) {
        eu_here = shape_excess(u.foot, x, z);
        eu_here_known = true;
      }
      if (e[i] > std::max(eu[i], eu_here[i])) return false;
    }
    return true;
  }

  // Heading of a nominal torso: its x axis's horizontal direction (rad).
  static double heading_of(const Vec3& x) { return std::atan2(x.y(), x.x()); }

  // The edge weight's terms beyond the torso distance (stance_cost, yaw_cost: the header).
  double shape_cost(const std::array<std::uint16_t, kLegs>& f, const Vec3& t, const Vec3& x, const Vec3& z,
                    const Vec3& prev_x, const std::array<std::uint16_t, kLegs>& u_feet) const {
    double c = 0.0;
    if (p.stance_cost > 0.0) {
      const Vec3 y = z.cross(x);
      double dev = 0.0;
      for (std::size_t leg = 0; leg < kLegs; ++leg) {
        const double sy = (leg == kLF || leg == kLH) ? 0.5 : -0.5;
        dev += std::abs(y.dot(point[f[leg]] - t) - sy * p.stance.width);
      }
      c += p.stance_cost * dev;
    }
    if (p.sync_cost > 0.0) {  // two swing feet: the difference of their steps (0 for a straight trot)
      int moved[2] = {-1, -1}, n = 0;
      for (std::size_t leg = 0; leg < kLegs && n <= 2; ++leg) {
        if (f[leg] != u_feet[leg]) {
          if (n < 2) moved[n] = static_cast<int>(leg);
          ++n;
        }
      }
      if (n == 2) {
        const auto a = static_cast<std::size_t>(moved[0]), b = static_cast<std::size_t>(moved[1]);
        const Vec3 d = (point[f[a]] - point[u_feet[a]]) - (point[f[b]] - point[u_feet[b]]);
        c += p.sync_cost * std::hypot(d.x(), d.y());
      }
    }
    if (p.yaw_cost > 0.0) c += p.yaw_cost * std::abs(math::wrap_angle(heading_of(x) - heading_of(prev_x)));
    for (std::size_t leg = 0; leg < kLegs; ++leg) {
      if (f[leg] != u_feet[leg]) c += edge_cost[f[leg]];
    }
    return c;
  }

  double heuristic(double goal_distance) const {
    return h_scale * std::max(0.0, goal_distance - tolerance);
  }

  // Two swing feet: the larger horizontal distance of the torsos before (u's) and after (t) from
  // the line through the two stance feet (max_support_offset); 0 for any other swing set.
  double support_offset(const ContactModeFamily& u, const std::array<std::uint16_t, kLegs>& f, const Vec3& t) const {
    std::size_t support[kLegs] = {};
    std::size_t n = 0;
    for (std::size_t leg = 0; leg < kLegs; ++leg) {
      if (f[leg] == u.foot[leg]) support[n++] = leg;
    }
    if (n != 2) return 0.0;
    const Vec3 a = point[f[support[0]]], b = point[f[support[1]]];
    const double dx = b.x() - a.x(), dy = b.y() - a.y(), len = std::hypot(dx, dy);
    if (len < 1e-6) return std::max(std::hypot(u.torso.x() - a.x(), u.torso.y() - a.y()), std::hypot(t.x() - a.x(), t.y() - a.y()));
    const auto offset = [&](const Vec3& q) { return std::abs(dx * (q.y() - a.y()) - dy * (q.x() - a.x())) / len; };
    return std::max(offset(u.torso), offset(t));
  }

  // The kinematic check (StanceFeasibility) of a stored stance, done lazily when A* pops it:
  // thousands of stances are offered per plan, a few dozen are expanded.
  bool kinematically_feasible(const ContactModeFamily& v) const {
    if (feasibility == nullptr) return true;
    math::Mat3 r;
    r.col(0) = v.x_axis;
    r.col(1) = v.z_axis.cross(v.x_axis);
    r.col(2) = v.z_axis;
    const math::Quat q(r);
    msg::PoseData torso;
    torso.rotation = {q.w(), q.x(), q.y(), q.z()};
    torso.translation = to_arr(v.torso);
    std::array<msg::Vec3f, kLegs> contact{}, nrm{};
    for (std::size_t leg = 0; leg < kLegs; ++leg) {
      contact[leg] = to_arr(point[v.foot[leg]]);
      nrm[leg] = to_arr(normal[v.foot[leg]]);
    }
    return feasibility->reachable(torso, contact, nrm);
  }

  std::int32_t new_node() {
    if (n_nodes >= nodes.size()) {
      capacity_hit = true;
      return -1;
    }
    return static_cast<std::int32_t>(n_nodes++);
  }

  // u_excess: u's shape measures in its own frame (shape_excess), the same for all its successors.
  void offer(const ContactModeFamily& u, std::int32_t ui, const std::array<double, 6>& u_excess,
             const std::array<std::uint16_t, kLegs>& f, std::uint8_t next_phase) {
    ++stats.candidates;
    Vec3 t, x, z;
    if (!nominal_torso(f, t, x, z)) {
      ++stats.rejected_degenerate;
      return;
    }
    if (!stable(f, u, u_excess, x, z)) {
      ++stats.rejected_stability;
      return;
    }
    if (p.max_heading_error > 0.0) {  // heading: within the bound of q_LG's yaw, or turning toward it
      const double e = std::abs(math::wrap_angle(heading_of(x) - goal_yaw));
      if (e > p.max_heading_error && e > std::abs(math::wrap_angle(heading_of(u.x_axis) - goal_yaw))) {
        ++stats.rejected_heading;
        return;
      }
    }
    if (p.max_support_offset > 0.0 && support_offset(u, f, t) > p.max_support_offset) {
      ++stats.rejected_support;
      return;
    }
    if (p.reach_at_touchdown) {  // reachability of each swing foot from the new stance's torso
      const Vec3 y = z.cross(x);
      for (std::size_t leg = 0; leg < kLegs; ++leg) {
        if (f[leg] == u.foot[leg]) continue;
        const Vec3 rel = point[f[leg]] - t;
        if (!p.reach.contains(leg, {x.dot(rel), y.dot(rel), z.dot(rel)})) {
          ++stats.rejected_reach;
          return;
        }
      }
    }
    const double gv = u.g + (t - u.torso).norm() + p.step_cost + shape_cost(f, t, x, z, u.x_axis, u.foot);
    const std::uint64_t key = key_of(f, next_phase);
    HashEntry& e = slot(key);
    ContactModeFamily* v = nullptr;
    std::int32_t vi = -1;
    if (e.gen == gen) {
      vi = e.node;
      v = &nodes[static_cast<std::size_t>(vi)];
      if (v->closed || gv >= v->g) return;
    } else {
      vi = new_node();
      if (vi < 0) return;
      e.gen = gen;
      e.key = key;
      e.node = vi;
      v = &nodes[static_cast<std::size_t>(vi)];
      v->foot = f;
      v->phase = next_phase;
      v->closed = 0;
      v->torso = t;
      v->x_axis = x;
      v->z_axis = z;
      v->goal_distance = (t - goal).norm();
    }
    v->g = gv;
    v->parent = ui;
    v->depth = static_cast<std::uint8_t>(u.depth + 1);
    if (!heap.push({gv + heuristic(v->goal_distance), gv, vi})) capacity_hit = true;
  }

  void expand(std::int32_t ui) {
    const ContactModeFamily u = nodes[static_cast<std::size_t>(ui)];
    if (static_cast<std::size_t>(u.depth) + 1 >= msg::kMaxStances) return;
    const std::array<double, 6> u_excess = shape_excess(u.foot, u.x_axis, u.z_axis);
    const Vec3 y_axis = u.z_axis.cross(u.x_axis);
    const double swing2 = p.max_swing_distance * p.max_swing_distance;
    const std::uint8_t first = (p.acyclic || u.phase == kAnyPhase) ? 0 : u.phase;
    const std::uint8_t last = (p.acyclic || u.phase == kAnyPhase) ? static_cast<std::uint8_t>(cycle.count - 1) : u.phase;
    for (std::uint8_t ph = first; ph <= last; ++ph) {
      const std::uint8_t swing = cycle.sets[ph];
      const auto next_phase = static_cast<std::uint8_t>(p.acyclic ? 0 : (ph + 1) % cycle.count);
      std::array<std::size_t, 2> legs{};
      std::array<std::size_t, 2> n_cand{};
      std::size_t n_legs = 0;
      for (std::size_t leg = 0; leg < kLegs; ++leg) {
        if (swing & leg_bit(leg)) legs[n_legs++] = leg;
      }
      // Reachability and swing distance per swing foot (independent of the other swing foot).
      for (std::size_t s = 0; s < n_legs; ++s) {
        const std::size_t leg = legs[s];
        const Vec3& lift = point[u.foot[leg]];
        const std::int32_t lift_region = region_of[u.foot[leg]];
        std::size_t n = 0;
        grid.for_each_near(lift.x(), lift.y(), [&](std::int32_t r) {
          const auto rs = static_cast<std::size_t>(r);
          if (!steppable[rs] || r == lift_region) return;
          if (!fits[rs]) {
            ++stats.rejected_clearance;
            return;
          }
          for (std::size_t o = 0; o < kLegs; ++o) {  // distinct from every stance foot's region
            if (!(swing & leg_bit(o)) && region_of[u.foot[o]] == r) return;
          }
          const Vec3 d = point[rs] - lift;
          if (d.squaredNorm() > swing2) {  // swing distance
            ++stats.rejected_swing_distance;
            return;
          }
          const Vec3 rel = point[rs] - u.torso;
          if (!p.reach_at_touchdown && !p.reach.contains(leg, {u.x_axis.dot(rel), y_axis.dot(rel), u.z_axis.dot(rel)})) {
            ++stats.rejected_reach;
            return;
          }
          cand[s][n++] = static_cast<std::uint16_t>(r);
        });
        n_cand[s] = n;
        if (n == 0) break;
      }
      if (n_legs == 1) {
        for (std::size_t i = 0; i < n_cand[0]; ++i) {
          auto f = u.foot;
          f[legs[0]] = cand[0][i];
          offer(u, ui, u_excess, f, next_phase);
        }
      } else if (n_legs == 2 && n_cand[0] > 0) {
        for (std::size_t i = 0; i < n_cand[0]; ++i) {
          for (std::size_t j = 0; j < n_cand[1]; ++j) {
            if (cand[0][i] == cand[1][j]) continue;  // each foot on a different region
            auto f = u.foot;
            f[legs[0]] = cand[0][i];
            f[legs[1]] = cand[1][j];
            offer(u, ui, u_excess, f, next_phase);
          }
        }
      }
      if (capacity_hit) return;
    }
  }

  void emit(std::int32_t end, const msg::PlanarRegions& regions, const FootholdRequest& req,
            msg::FootholdPlan& plan) {
    std::size_t len = 0;
    for (std::int32_t n = end; n >= 0 && len < msg::kMaxStances; n = nodes[static_cast<std::size_t>(n)].parent) {
      chain[len++] = n;
    }
    for (std::size_t i = 0; i < len; ++i) {
      const ContactModeFamily& v = nodes[static_cast<std::size_t>(chain[len - 1 - i])];
      msg::Stance& s = plan.stances[i];
      for (std::size_t leg = 0; leg < kLegs; ++leg) {
        const std::uint16_t pt = v.foot[leg];
        s.in_contact[leg] = true;
        s.foot[leg] = to_arr(point[pt]);
        s.region[leg] = pt >= kStartPoint ? req.start.region[leg] : regions.regions[pt].id;
      }
      math::Mat3 r;
      r.col(0) = v.x_axis;
      r.col(1) = v.z_axis.cross(v.x_axis);
      r.col(2) = v.z_axis;
      const math::Quat q(r);
      s.torso.rotation = {q.w(), q.x(), q.y(), q.z()};
      s.torso.translation = to_arr(v.torso);
    }
    plan.count = static_cast<std::uint32_t>(len);
    const ContactModeFamily& e = nodes[static_cast<std::size_t>(end)];
    stats.plan_cost = e.g;
    stats.goal_distance = e.goal_distance;
  }

  using Clock = std::chrono::steady_clock;

  void set_acyclic(bool acyclic) {
    p.acyclic = acyclic;
    cycle = swing_cycle(p.gait, acyclic);
  }

  void plan(const msg::PlanarRegions& regions, const FootholdRequest& req, msg::FootholdPlan& plan) {
    const auto t0 = Clock::now();
    stats = FootholdSearchStats{};
    plan.t_sample = regions.t_sample;
    plan.count = 0;  // search() resets the rest; these stand where the input is unusable
    plan.status = msg::PlanStatus::kNoPlan;

    // Regions -> points and the grid.
    n_regions = std::min<std::uint32_t>(regions.count, msg::kMaxRegions);
    double min_x = std::numeric_limits<double>::max(), min_y = min_x, max_x = -min_x, max_y = -min_x;
    std::uint32_t n_step = 0;
    for (std::uint32_t i = 0; i < n_regions; ++i) {
      const msg::PlanarRegion& r = regions.regions[i];
      point[i] = to_vec(r.world_T_region.translation);
      Vec3 n = to_vec(r.normal);
      const double nn = n.norm();
      normal[i] = nn > 1e-9 ? Vec3(n / nn) : Vec3::UnitZ();
      region_of[i] = static_cast<std::int32_t>(i);
      steppable[i] = r.label == msg::Steppability::kSteppable && nn > 1e-9;
      const double edge_clearance = msg::real_edge_clearance(r);
      fits[i] = (p.min_clearance <= 0.0 || msg::region_clearance(r, 0.0, 0.0) >= p.min_clearance) &&
                (p.min_edge_clearance <= 0.0 || edge_clearance >= p.min_edge_clearance);
      edge_cost[i] = p.clearance_cost > 0.0 ? p.clearance_cost * std::max(0.0, p.preferred_clearance - edge_clearance) : 0.0;
      if (steppable[i]) {
        ++n_step;
        min_x = std::min(min_x, point[i].x());
        min_y = std::min(min_y, point[i].y());
        max_x = std::max(max_x, point[i].x());
        max_y = std::max(max_y, point[i].y());
      }
    }
    if (n_step == 0) {
      stats.outcome = FootholdOutcome::kNoRegions;
      return;
    }
    for (std::size_t leg = 0; leg < kLegs; ++leg) {
      if (!req.start.in_contact[leg]) {
        stats.outcome = FootholdOutcome::kBadStart;
        return;
      }
      const std::size_t pt = kStartPoint + leg;
      point[pt] = to_vec(req.start.foot[leg]);
      if (!point[pt].allFinite()) {
        stats.outcome = FootholdOutcome::kBadStart;
        return;
      }
      region_of[pt] = -1;
      normal[pt] = Vec3::UnitZ();
      steppable[pt] = 0;
      if (req.start.region[leg] != msg::kNoRegion) ++stats.start_on_regions;
      for (std::uint32_t i = 0; i < n_regions; ++i) {
        if (req.start.region[leg] != msg::kNoRegion && regions.regions[i].id == req.start.region[leg]) {
          region_of[pt] = static_cast<std::int32_t>(i);
          normal[pt] = normal[i];
          break;
        }
      }
    }
    grid.reset(min_x, min_y, max_x, max_y, p.max_swing_distance);
    double max_tilt_sin = 0;  // sin of the largest angle between a foothold normal and world z
    for (std::uint32_t i = 0; i < n_regions; ++i) {
      if (steppable[i]) grid.insert(static_cast<std::int32_t>(i), point[i].x(), point[i].y());
    }
    for (std::size_t i = 0; i < kPoints; ++i) {
      if (i < n_regions ? steppable[i] != 0 : i >= kStartPoint) {
        max_tilt_sin = std::max(max_tilt_sin, std::sqrt(std::max(0.0, 1.0 - normal[i].z() * normal[i].z())));
      }
    }
    // Heuristic: the remaining distance beyond the tolerance, plus step_cost for every transition
    // that distance needs. One transition moves the nominal torso by at most d_torso_max: the
    // mean foothold by at most 2 d_swing / 4 (two swing feet), the normal offset by at most
    // h_nom * 2 sin(tilt_max) (every mean normal lies within tilt_max of z). So
    // h = (1 + step_cost / d_torso_max) * max(0, d - tol) never overestimates and drops by at most
    // one edge weight along an edge: admissible and consistent.
    const double d_torso_max = 0.5 * p.max_swing_distance + 2.0 * p.nominal_torso_height * std::min(1.0, max_tilt_sin);
    h_scale = p.heuristic_weight * (1.0 + p.step_cost / d_torso_max);

    search(regions, req, plan, t0);
    if (stuck_long_enough(req, plan, regions.t_sample)) {
      // No swing set of the gait's has led on from this start: any diagonal pair or single foot,
      // within what is left of the expansion and time budgets (one bound for both searches).
      set_acyclic(true);
      search(regions, req, plan, t0);
      set_acyclic(false);
      stats.acyclic_retry = true;
    }
  }

  // acyclic_when_stuck: updates how long the gait's cycle has led nowhere from this start (plan:
  // the cyclic search's) and says whether that is stuck_time. A continuation's requested phase
  // counts neither way: the robot then stops and plans from its stance.
  bool stuck_long_enough(const FootholdRequest& req, const msg::FootholdPlan& plan, TimeNs t) {
    if (p.acyclic || req.first_phase >= 0) return false;
    if (plan.count != 1 || stats.outcome == FootholdOutcome::kReachedGoal) {
      stuck_since = -1;
      return false;
    }
    bool same_start = stuck_since >= 0;
    for (std::size_t leg = 0; leg < kLegs && same_start; ++leg)
      same_start = (to_vec(req.start.foot[leg]) - stuck_feet[leg]).norm() <= kSameStart;
    if (!same_start) {
      stuck_since = t;
      for (std::size_t leg = 0; leg < kLegs; ++leg) stuck_feet[leg] = to_vec(req.start.foot[leg]);
    }
    stats.stuck_for = to_seconds(t - stuck_since);
    return p.acyclic_when_stuck && stats.stuck_for >= p.stuck_time;
  }

  // A* from req.start over the points and grid plan() set up.
  void search(const msg::PlanarRegions& regions, const FootholdRequest& req, msg::FootholdPlan& plan,
              Clock::time_point t0) {
    plan.count = 0;
    plan.status = msg::PlanStatus::kNoPlan;
    capacity_hit = false;
    n_nodes = 0;

    // Start family.
    goal = to_vec(req.local_goal.translation);
    const msg::Quatd& gq = req.local_goal.rotation;
    goal_yaw = math::yaw_of(math::Quat(gq[0], gq[1], gq[2], gq[3]).normalized());
    tolerance = req.final_goal && p.final_goal_tolerance > 0.0 ? p.final_goal_tolerance : p.goal_tolerance;
    ++gen;
    if (gen == 0) {
      for (auto& e : table) e.gen = 0;
      gen = 1;
    }
    heap.clear();
    const std::int32_t s0 = new_node();
    ContactModeFamily& s = nodes[static_cast<std::size_t>(s0)];
    for (std::size_t leg = 0; leg < kLegs; ++leg) s.foot[leg] = static_cast<std::uint16_t>(kStartPoint + leg);
    s.phase = (!p.acyclic && req.first_phase >= 0 && req.first_phase < cycle.count)
                  ? static_cast<std::uint8_t>(req.first_phase)
                  : (p.acyclic ? std::uint8_t{0} : kAnyPhase);
    s.depth = 0;
    s.closed = 0;
    s.parent = -1;
    s.g = 0;
    if (!nominal_torso(s.foot, s.torso, s.x_axis, s.z_axis)) {
      stats.outcome = FootholdOutcome::kBadStart;
      return;
    }
    s.goal_distance = (s.torso - goal).norm();
    HashEntry& e0 = slot(key_of(s.foot, s.phase));
    e0 = HashEntry{key_of(s.foot, s.phase), s0, gen};
    heap.push({heuristic(s.goal_distance), 0.0, s0});

    std::int32_t reached = -1, best = s0;
    FootholdOutcome stop = FootholdOutcome::kExhausted;
    while (!heap.empty()) {
      const HeapEntry top = heap.pop();
      ContactModeFamily& u = nodes[static_cast<std::size_t>(top.node)];
      if (u.closed || top.g > u.g) continue;  // stale
      u.closed = 1;
      if (top.node != s0 && !kinematically_feasible(u)) {  // lazily: a stance the TO cannot reach
        ++stats.rejected_kinematics;
        continue;
      }
      if (u.goal_distance <= tolerance) {
        reached = top.node;
        break;
      }
      const ContactModeFamily& b = nodes[static_cast<std::size_t>(best)];
      if (u.goal_distance < b.goal_distance || (u.goal_distance == b.goal_distance && u.g < b.g)) best = top.node;
      if (stats.expansions >= p.max_expansions) {
        stop = FootholdOutcome::kExpansionBudget;
        break;
      }
      if (p.max_time_ms > 0 && (stats.expansions & 15u) == 15u &&
          std::chrono::duration<double, std::milli>(Clock::now() - t0).count() > p.max_time_ms) {
        stop = FootholdOutcome::kTimeBudget;
        break;
      }
      ++stats.expansions;
      expand(top.node);
      if (capacity_hit) {
        stop = FootholdOutcome::kNodeCapacity;
        break;
      }
    }
    stats.nodes = n_nodes;
    if (reached >= 0) {
      stats.outcome = FootholdOutcome::kReachedGoal;
      plan.status = msg::PlanStatus::kReachedGoal;
      emit(reached, regions, req, plan);
    } else {
      stats.outcome = stop;
      plan.status = stop == FootholdOutcome::kExhausted ? msg::PlanStatus::kNoPlan : msg::PlanStatus::kPartial;
      emit(best, regions, req, plan);
    }
  }
};

FootholdSearch::FootholdSearch(const FootholdSearchParams& params) : impl_(std::make_unique<Impl>(params)) {}
FootholdSearch::~FootholdSearch() = default;

namespace {
// The steppable region whose polygon contains the contact point f (within 5 cm of its plane),
// else the nearest region centroid within 10 cm, else kNoRegion; its normal in *normal.
std::uint32_t region_under(const msg::PlanarRegions& regions, const Vec3& f, Vec3* normal) {
  const std::uint32_t n = std::min<std::uint32_t>(regions.count, msg::kMaxRegions);
  std::uint32_t id = msg::kNoRegion;
  double nearest = 0.10;
  *normal = Vec3::UnitZ();
  for (std::uint32_t i = 0; i < n; ++i) {
    const msg::PlanarRegion& r = regions.regions[i];
    const msg::Quatd& q = r.world_T_region.rotation;
    const math::Pose pose{math::Quat(q[0], q[1], q[2], q[3]).normalized(), to_vec(r.world_T_region.translation)};
    const Vec3 local = pose.inverse() * f;
    if (std::abs(local.z()) <= 0.05 && inside_convex(r, local.x(), local.y())) {
      *normal = to_vec(r.normal).normalized();
      return r.id;
    }
    const double d = (f - pose.translation).norm();
    if (d < nearest) {
      nearest = d;
      id = r.id;
      *normal = to_vec(r.normal).normalized();
    }
  }
  return id;
}
}  // namespace

msg::Stance FootholdSearch::start_stance(const msg::PlanarRegions& regions, const msg::BaseState& state) const {
  msg::Stance s;
  for (std::size_t leg = 0; leg < kLegs; ++leg) {
    s.in_contact[leg] = true;
    const Vec3 centre = to_vec(state.foot_position[leg]);
    // Contact point: world z until a region is found, then along its normal.
    Vec3 region_normal;
    s.region[leg] = region_under(regions, centre - impl_->p.foot_radius * Vec3::UnitZ(), &region_normal);
    s.foot[leg] = to_arr(centre - impl_->p.foot_radius * region_normal);
  }
  s.torso = state.world_T_base;
  return s;
}

msg::Stance FootholdSearch::start_stance(const msg::PlanarRegions& regions, const msg::Stance& planned) const {
  msg::Stance s = planned;
  for (std::size_t leg = 0; leg < kLegs; ++leg) {
    s.in_contact[leg] = true;
    Vec3 region_normal;
    s.region[leg] = region_under(regions, to_vec(planned.foot[leg]), &region_normal);
  }
  return s;
}

int FootholdSearch::phase_after(const msg::Stance& from, const msg::Stance& to) const {
  if (impl_->p.acyclic) return -1;
  std::uint8_t moved = 0;
  for (std::size_t leg = 0; leg < kLegs; ++leg) {
    if ((to_vec(to.foot[leg]) - to_vec(from.foot[leg])).norm() > 1e-6) moved |= leg_bit(leg);
  }
  const SwingCycle& c = impl_->cycle;
  for (std::uint8_t i = 0; i < c.count; ++i) {
    if (c.sets[i] == moved) return (i + 1) % c.count;
  }
  return -1;
}

const msg::FootholdPlan& FootholdSearch::step(const msg::PlanarRegions& regions, const msg::BaseState& state,
                                              const msg::TorsoPath& torso) {
  msg::FootholdPlan& out = impl_->out;
  out.continues = 0;
  if (!state.valid || !torso.valid) {
    impl_->stats = FootholdSearchStats{};
    impl_->stats.outcome = state.valid ? FootholdOutcome::kNoLocalGoal : FootholdOutcome::kBadStart;
    out.count = 0;
    out.status = msg::PlanStatus::kNoPlan;
    out.t_sample = std::max(state.t_sample, torso.t_sample);
    return out;
  }
  FootholdRequest req;
  req.start = start_stance(regions, state);
  req.local_goal = torso.local_goal;
  req.final_goal = torso.reached_goal;
  impl_->plan(regions, req, out);
  out.t_sample = std::max({regions.t_sample, state.t_sample, torso.t_sample});
  return out;
}

const msg::FootholdPlan& FootholdSearch::continue_from(const msg::PlanarRegions& regions, const msg::ReplanRequest& request,
                                                       const msg::TorsoPath& torso) {
  msg::FootholdPlan& out = impl_->out;
  out.continues = request.t_sample;
  if (!torso.valid) {
    impl_->stats = FootholdSearchStats{};
    impl_->stats.outcome = FootholdOutcome::kNoLocalGoal;
    out.count = 0;
    out.status = msg::PlanStatus::kNoPlan;
    out.t_sample = torso.t_sample;
    return out;
  }
  FootholdRequest req;
  req.start = start_stance(regions, request.end);
  for (std::size_t leg = 0; leg < kLegs; ++leg) {
    if (req.start.region[leg] == msg::kNoRegion) {  // a foot on floor no longer mapped: plan from where it stands
      impl_->stats = FootholdSearchStats{};
      impl_->stats.outcome = FootholdOutcome::kBadStart;
      out.count = 0;
      out.status = msg::PlanStatus::kNoPlan;
      out.t_sample = std::max(regions.t_sample, torso.t_sample);
      return out;
    }
  }
  req.local_goal = torso.local_goal;
  req.final_goal = torso.reached_goal;
  req.first_phase = phase_after(request.before, request.end);
  impl_->plan(regions, req, out);
  out.t_sample = std::max(regions.t_sample, torso.t_sample);
  return out;
}

void FootholdSearch::plan(const msg::PlanarRegions& regions, const FootholdRequest& request, msg::FootholdPlan& out) {
  impl_->plan(regions, request, out);
}

void FootholdSearch::set_gait(Gait gait) {
  impl_->p.gait = gait;
  impl_->cycle = swing_cycle(impl_->p.gait, impl_->p.acyclic);
}
void FootholdSearch::set_feasibility(const StanceFeasibility* f) { impl_->feasibility = f; }
void FootholdSearch::set_acyclic(bool acyclic) { impl_->set_acyclic(acyclic); }

const FootholdSearchStats& FootholdSearch::stats() const { return impl_->stats; }
const FootholdSearchParams& FootholdSearch::params() const { return impl_->p; }

}  // namespace quadpips::planning
