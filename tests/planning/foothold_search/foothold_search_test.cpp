// Foothold search: configuration, the superquadric against an independent implementation, the
// gait cycles, optimality against exhaustive search on small instances, budgets and partial
// plans, the executive step(), and zero heap allocation per plan.
#include "planning/foothold_search/foothold_search.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <memory>
#include <random>
#include <sstream>
#include <string>

#include "common/config/config.hpp"
#include "common/testing/alloc_counter.hpp"
#include "tests/planning/foothold_search/plan_checker.hpp"
#include "tests/planning/scenes/scenes.hpp"

namespace quadpips::planning {
namespace {

std::string config_text() {
  std::ifstream f(scenes::planning_config_path());
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

FootholdSearchParams go2() { return FootholdSearchParams::load(scenes::planning_config_path(), "go2"); }

std::string load_error(const std::string& text, const std::string& robot = "go2") {
  try {
    FootholdSearchParams::from_config(config::Node::load_string(text, "planning.yaml"), robot);
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

TEST(FootholdSearchConfig, ReadsBothRobotsAsConfigured) {
  const FootholdSearchParams g = go2();
  EXPECT_DOUBLE_EQ(g.nominal_torso_height, 0.325);
  EXPECT_DOUBLE_EQ(g.max_swing_distance, 0.25);
  EXPECT_DOUBLE_EQ(g.stance.width, 0.25);
  EXPECT_DOUBLE_EQ(g.stance.length, 0.35);
  EXPECT_DOUBLE_EQ(g.stance.max_width_error, 0.5);
  EXPECT_DOUBLE_EQ(g.stance.max_shear, 0.0);       // any (the paper)
  EXPECT_FALSE(g.stance.max_narrowing.has_value());  // max_width_error's (the paper)
  EXPECT_DOUBLE_EQ(g.stance.narrowing(), g.stance.max_width_error);
  EXPECT_DOUBLE_EQ(g.reach.semi_axes[0], 0.2);
  EXPECT_DOUBLE_EQ(g.reach.exponents[2], 5.0);
  EXPECT_DOUBLE_EQ(g.reach.centre[2], -0.325);  // ours: centred on the stance's ground (planning.yaml)
  EXPECT_DOUBLE_EQ(g.hip[0], 0.1934);
  EXPECT_EQ(g.gait, Gait::kStandingTrot);
  EXPECT_FALSE(g.acyclic);
  EXPECT_TRUE(g.acyclic_when_stuck);  // ours (planning.yaml)
  EXPECT_DOUBLE_EQ(g.stuck_time, 1.0);
  EXPECT_FALSE(g.torso_over_feet);  // the paper's (planning.yaml: torso_placement normal)
  const FootholdSearchParams a = FootholdSearchParams::load(scenes::planning_config_path(), "anymal_c");
  EXPECT_DOUBLE_EQ(a.reach.semi_axes[0], 0.35);
  EXPECT_DOUBLE_EQ(a.reach.exponents[0], 2.0);
  EXPECT_DOUBLE_EQ(a.reach.centre[0], 0.375);
  EXPECT_DOUBLE_EQ(a.reach.centre[2], -0.578);  // ours: centred on the ground under the nominal torso (planning.yaml)
  EXPECT_DOUBLE_EQ(a.hip[1], 0.104);
  EXPECT_FALSE(a.torso_over_feet);
}

TEST(FootholdSearchConfig, BadFilesNameTheKey) {
  const std::string text = config_text();
  EXPECT_EQ(load_error(text), "");
  std::string e = load_error(replace(text, "ideal_length: 0.35", "ideal_lenght: 0.35"));
  EXPECT_NE(e.find("planning.yaml:"), std::string::npos) << e;
  EXPECT_NE(e.find("robots.go2.foothold_search.stance.ideal_lenght"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key"), std::string::npos) << e;
  e = load_error(replace(text, "gait: standing_trot", "gait: gallop"));
  EXPECT_NE(e.find("foothold_search.gait"), std::string::npos) << e;
  e = load_error(replace(text, "max_swing_distance: 0.25", "max_swing_distance: -1"));
  EXPECT_NE(e.find("robots.go2.foothold_search.max_swing_distance"), std::string::npos) << e;
  e = load_error(replace(text, "max_swing_distance: 0.25", "max_swing_distance: 0.25\n      clearance_cost: -1"));
  EXPECT_NE(e.find("robots.go2.foothold_search.clearance_cost"), std::string::npos) << e;
  e = load_error(replace(text, "max_swing_distance: 0.25", "max_swing_distance: 0.25\n      min_edge_clearance: -0.01"));
  EXPECT_NE(e.find("robots.go2.foothold_search.min_edge_clearance"), std::string::npos) << e;
  e = load_error(replace(text, "max_length_error: 0.5", "max_length_error: 0.5\n        max_shear: -0.1"));
  EXPECT_NE(e.find("robots.go2.foothold_search.stance.max_shear"), std::string::npos) << e;
  e = load_error(replace(text, "max_length_error: 0.5", "max_length_error: 0.5\n        max_narrowing: 1.5"));
  EXPECT_NE(e.find("robots.go2.foothold_search.stance.max_narrowing"), std::string::npos) << e;
  e = load_error(replace(text, "semi_axes: [0.200, 0.150, 0.220]", "semi_axes: [0.2, 0.15]"));
  EXPECT_NE(e.find("semi_axes"), std::string::npos) << e;
  e = load_error(replace(text, "acyclic_when_stuck: true", "acyclic_when_stuck: sometimes"));
  EXPECT_NE(e.find("foothold_search.acyclic_when_stuck"), std::string::npos) << e;
  e = load_error(replace(text, "stuck_time: 1.0", "stuck_time: -1"));
  EXPECT_NE(e.find("foothold_search.stuck_time"), std::string::npos) << e;
  e = load_error(text, "spot");
  EXPECT_NE(e.find("no robot 'spot'"), std::string::npos) << e;
  e = load_error(replace(text, "gait: standing_trot", "reach_frame: sideways\n  gait: standing_trot"));
  EXPECT_NE(e.find("foothold_search.reach_frame"), std::string::npos) << e;
  EXPECT_FALSE(go2().reach_at_touchdown) << "the paper's lift-off reach by default";
  const auto stones = FootholdSearchParams::from_config(
      config::Node::load_string(replace(text, "gait: standing_trot", "reach_frame: touchdown\n  gait: static_walk"), "planning.yaml"), "go2");
  EXPECT_TRUE(stones.reach_at_touchdown);
  EXPECT_EQ(stones.gait, Gait::kStaticWalk);
}

TEST(SuperquadricReach, MatchesTheIndependentImplementation) {
  FootholdSearchParams p = go2();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  int inside = 0;
  for (int robot = 0; robot < 2; ++robot) {
    if (robot == 1) p = FootholdSearchParams::load(scenes::planning_config_path(), "anymal_c");
    for (int i = 0; i < 20000; ++i) {
      const std::size_t leg = static_cast<std::size_t>(i % 4);
      const std::array<double, 3> q{u(rng), u(rng), u(rng) - 0.3};
      const bool a = p.reach.contains(leg, q);
      const bool b = check::in_superquadric(p, leg, Eigen::Vector3d(q[0], q[1], q[2]));
      ASSERT_EQ(a, b) << "leg " << leg << " at " << q[0] << " " << q[1] << " " << q[2];
      inside += a ? 1 : 0;
    }
  }
  EXPECT_GT(inside, 500);  // both outcomes exercised
  // The centre is inside; a semi-axis and a bit beyond is outside; legs mirror.
  p = go2();
  EXPECT_TRUE(p.reach.contains(kLF, {0.225, 0.2, -0.275}));
  EXPECT_TRUE(p.reach.contains(kRH, {-0.225, -0.2, -0.275}));
  EXPECT_FALSE(p.reach.contains(kRH, {0.225, 0.2, -0.275}));
  EXPECT_TRUE(p.reach.contains(kLF, {0.225 + 0.199, 0.2, -0.275}));
  EXPECT_FALSE(p.reach.contains(kLF, {0.225 + 0.201, 0.2, -0.275}));
  EXPECT_FALSE(p.reach.contains(kLH, {-0.225, 0.2 + 0.151, -0.275}));
}

TEST(FootholdSearch, GaitCyclesAreThePapersSwingSets) {
  for (Gait g : {Gait::kStandingTrot, Gait::kTrot, Gait::kStaticWalk}) {
    for (bool acyclic : {false, true}) {
      const SwingCycle c = swing_cycle(g, acyclic);
      const auto ref = check::gait_sets(g, acyclic);
      ASSERT_EQ(c.count, ref.size()) << to_string(g);
      for (std::size_t i = 0; i < ref.size(); ++i) EXPECT_EQ(c.sets[i], ref[i]);
    }
  }
}

// ----------------------------------------------------------------------------- oracle

struct SmallInstance {
  std::unique_ptr<msg::PlanarRegions> regions = std::make_unique<msg::PlanarRegions>();
  FootholdRequest req;
};

// 12 jittered, slightly tilted tiles in a 4 x 3 grid under a Go2; the goal a little ahead.
SmallInstance small_instance(std::uint32_t seed, double height) {
  SmallInstance s;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> j(-0.03, 0.03), tilt(-0.08, 0.08), zj(-0.02, 0.02);
  const std::array<double, 4> xs{-0.15, 0.0, 0.15, 0.30};
  const std::array<double, 3> ys{-0.14, 0.0, 0.14};
  for (double x : xs) {
    for (double y : ys) {
      scenes::add_rect(*s.regions, x + j(rng), y + j(rng), zj(rng), 0.0, 0.1, 0.1);
      auto& r = s.regions->regions[s.regions->count - 1];
      const Eigen::Vector3d n = Eigen::Vector3d(tilt(rng), tilt(rng), 1.0).normalized();
      r.normal = {n.x(), n.y(), n.z()};
    }
  }
  auto tile = [&](std::size_t col, std::size_t row) { return s.regions->regions[col * 3 + row]; };
  const std::array<std::pair<std::size_t, std::size_t>, 4> at{{{2, 2}, {2, 0}, {0, 2}, {0, 0}}};
  double mx = 0, my = 0;
  for (std::size_t leg = 0; leg < 4; ++leg) {
    const auto& r = tile(at[leg].first, at[leg].second);
    s.req.start.in_contact[leg] = true;
    s.req.start.foot[leg] = r.world_T_region.translation;
    s.req.start.region[leg] = r.id;
    mx += 0.25 * r.world_T_region.translation[0];
    my += 0.25 * r.world_T_region.translation[1];
  }
  std::uniform_real_distribution<double> dx(0.06, 0.22), dy(-0.06, 0.06);
  s.req.local_goal = scenes::pose_xy_yaw(mx + dx(rng), my + dy(rng), height, 0.0);
  return s;
}

// A* (weight 1) against exhaustive search over every constraint-satisfying stance sequence, on
// 45 random small instances in all three contact-sequence modes; the configured weighted A*
// must stay complete and within its bound of the same optimum.
TEST(FootholdSearch, CostEqualsExhaustiveSearchOnSmallInstances) {
  const double configured_weight = go2().heuristic_weight;
  ASSERT_GT(configured_weight, 1.0);
  int feasible = 0, long_plans = 0, compared = 0;
  for (std::uint32_t seed = 0; seed < 45; ++seed) {
    FootholdSearchParams p = go2();
    p.goal_tolerance = 0.04;
    p.heuristic_weight = 1.0;
    p.max_time_ms = 0;
    p.max_expansions = 1000000;
    p.max_nodes = 50000;
    p.gait = seed % 3 == 1 ? Gait::kStaticWalk : Gait::kStandingTrot;
    p.acyclic = seed % 3 == 2;
    p.acyclic_when_stuck = false;  // the search itself (the retry: AcyclicRetry... below)
    SmallInstance inst = small_instance(seed, 0.0);
    check::Torso t0;
    ASSERT_TRUE(check::nominal_torso(*inst.regions, inst.req.start, p, t0));
    inst.req.local_goal.translation[2] = t0.p.z();
    inst.req.first_phase = (seed % 6 == 0) ? 1 : -1;

    FootholdSearch search(p);
    msg::FootholdPlan plan;
    search.plan(*inst.regions, inst.req, plan);
    const check::Report rep = check::check_plan(*inst.regions, p, inst.req, plan);
    ASSERT_EQ(rep.error, "") << "seed " << seed;
    const int max_t = p.acyclic ? 3 : 4;
    const check::OracleResult o = check::exhaustive(*inst.regions, p, inst.req, max_t);
    const bool astar_found = plan.status == msg::PlanStatus::kReachedGoal;
    const double optimum = search.stats().plan_cost;
    ASSERT_NE(plan.status, msg::PlanStatus::kPartial) << "seed " << seed << ": budgets are unbounded";
    if (astar_found) {
      EXPECT_NEAR(rep.cost, search.stats().plan_cost, 1e-9) << "seed " << seed;
      const int transitions = static_cast<int>(plan.count) - 1;
      ++feasible;
      if (transitions >= 3) ++long_plans;
      if (transitions <= max_t) {
        ASSERT_TRUE(std::isfinite(o.cost)) << "seed " << seed << ": the oracle misses A*'s plan";
        EXPECT_NEAR(rep.cost, o.cost, 1e-9) << "seed " << seed;
        ++compared;
      } else {
        EXPECT_LE(rep.cost, o.cost + 1e-9) << "seed " << seed;
      }
    } else {
      EXPECT_FALSE(std::isfinite(o.cost)) << "seed " << seed << ": the oracle found a plan A* did not";
    }
    // The configured weighted A* on the same instance.
    p.heuristic_weight = configured_weight;
    FootholdSearch weighted(p);
    weighted.plan(*inst.regions, inst.req, plan);
    ASSERT_EQ(check::check_plan(*inst.regions, p, inst.req, plan).error, "") << "seed " << seed;
    EXPECT_EQ(plan.status == msg::PlanStatus::kReachedGoal, astar_found) << "seed " << seed;
    if (astar_found) {  // against A*'s optimum (the oracle's covers only plans of up to max_t transitions)
      EXPECT_LE(weighted.stats().plan_cost, configured_weight * optimum + 1e-9) << "seed " << seed;
      EXPECT_GE(weighted.stats().plan_cost, optimum - 1e-9) << "seed " << seed;
    }
  }
  std::printf("oracle: %d of 45 feasible, %d compared, %d with >= 3 transitions\n", feasible, compared, long_plans);
  EXPECT_GE(compared, 15);
  EXPECT_GE(long_plans, 3);
}

// A* (weight 1, unbounded) against the exhaustive oracle on `seeds` small instances, with the
// parameters changed by `set` per seed: the plan is valid, and its cost the oracle's optimum
// wherever the oracle's depth covers it. Returns the plans compared; `rejected_support` counts
// the searches whose support-line rule rejected a stance, `from_broken_start` the plans that
// reach the goal from a start outside the stance bounds.
int compare_with_oracle(std::uint32_t seeds, const std::function<void(FootholdSearchParams&, std::uint32_t)>& set,
                        int* rejected_support = nullptr, int* from_broken_start = nullptr) {
  int compared = 0;
  for (std::uint32_t seed = 0; seed < seeds; ++seed) {
    FootholdSearchParams p = go2();
    p.goal_tolerance = 0.04;
    p.heuristic_weight = 1.0;
    p.max_time_ms = 0;
    p.max_expansions = 1000000;
    p.acyclic_when_stuck = false;
    set(p, seed);
    SmallInstance inst = small_instance(seed, 0.0);
    check::Torso t0;
    EXPECT_TRUE(check::nominal_torso(*inst.regions, inst.req.start, p, t0));
    inst.req.local_goal.translation[2] = t0.p.z();
    FootholdSearch search(p);
    msg::FootholdPlan plan;
    search.plan(*inst.regions, inst.req, plan);
    EXPECT_EQ(check::check_plan(*inst.regions, p, inst.req, plan).error, "") << "seed " << seed;
    if (rejected_support != nullptr && search.stats().rejected_support > 0) ++*rejected_support;
    const check::OracleResult o = check::exhaustive(*inst.regions, p, inst.req, 4);
    if (from_broken_start != nullptr && plan.status == msg::PlanStatus::kReachedGoal &&
        !check::stable(p, inst.req.start, t0)) {
      ++*from_broken_start;
    }
    if (plan.status == msg::PlanStatus::kReachedGoal && plan.count <= 5) {
      EXPECT_TRUE(std::isfinite(o.cost)) << "seed " << seed;
      EXPECT_NEAR(search.stats().plan_cost, o.cost, 1e-9) << "seed " << seed;
      ++compared;
    } else if (plan.status != msg::PlanStatus::kReachedGoal) {
      EXPECT_FALSE(std::isfinite(o.cost)) << "seed " << seed << ": the oracle found a plan A* did not";
    }
  }
  return compared;
}

// reach_frame: touchdown (reach from the new stance's torso) against the same exhaustive oracle.
TEST(FootholdSearch, TouchdownReachCostEqualsExhaustiveSearch) {
  const int compared = compare_with_oracle(15, [](FootholdSearchParams& p, std::uint32_t seed) {
    p.reach_at_touchdown = true;
    p.gait = seed % 2 == 1 ? Gait::kStaticWalk : Gait::kStandingTrot;
  });
  EXPECT_GE(compared, 5);
}

// max_support_offset against the same exhaustive oracle (the checker's own rule).
TEST(FootholdSearch, SupportLineRuleEqualsExhaustiveSearch) {
  int rejected = 0;
  const int compared = compare_with_oracle(
      30,
      [](FootholdSearchParams& p, std::uint32_t seed) {
        p.max_support_offset = 0.03;
        p.acyclic = seed % 2 == 1;  // single-foot swings too: the rule passes them
      },
      &rejected);
  EXPECT_GE(compared, 5);
  EXPECT_GE(rejected, 5);
}

// Two columns of stones at 0.22 m pitch (about half the Go2's body length, the ramped stepping
// stones world's): with lift-off reach the torso sits midway between rows two apart and no foot
// can move (front: 0.44 m ahead of the 0.425 m reach; hind: at the torso, not behind it); with
// touchdown reach the static walk crosses.
TEST(FootholdSearch, StonesAtHalfABodyLengthNeedTouchdownReach) {
  auto regions = std::make_unique<msg::PlanarRegions>();
  for (int row = 0; row < 10; ++row) {
    for (const double y : {-0.14, 0.14}) scenes::add_rect(*regions, 0.22 * row, y, 0.0, 0.0, 0.1, 0.1);
  }
  auto stone = [&](int row, double y) {
    for (std::uint32_t i = 0; i < regions->count; ++i) {
      const auto& t = regions->regions[i].world_T_region.translation;
      if (std::abs(t[0] - 0.22 * row) < 1e-9 && std::abs(t[1] - y) < 1e-9) return i;
    }
    return 0u;
  };
  FootholdRequest req;
  const std::array<std::pair<int, double>, 4> feet{{{2, 0.14}, {2, -0.14}, {0, 0.14}, {0, -0.14}}};  // LF RF LH RH
  for (std::size_t leg = 0; leg < 4; ++leg) {
    const auto& g = regions->regions[stone(feet[leg].first, feet[leg].second)];
    req.start.in_contact[leg] = true;
    req.start.foot[leg] = g.world_T_region.translation;
    req.start.region[leg] = g.id;
  }
  FootholdSearchParams p = go2();
  p.gait = Gait::kStaticWalk;
  p.max_time_ms = 0;
  req.local_goal = scenes::pose_xy_yaw(1.3, 0.0, p.nominal_torso_height, 0.0);
  msg::FootholdPlan plan;
  {
    FootholdSearch liftoff(p);
    liftoff.plan(*regions, req, plan);
    EXPECT_EQ(plan.status, msg::PlanStatus::kNoPlan);
    EXPECT_EQ(plan.count, 1u) << "no first step";
  }
  p.reach_at_touchdown = true;
  FootholdSearch touchdown(p);
  touchdown.plan(*regions, req, plan);
  EXPECT_EQ(plan.status, msg::PlanStatus::kReachedGoal) << describe(touchdown.stats().outcome);
  EXPECT_EQ(check::check_plan(*regions, p, req, plan).error, "");
  EXPECT_GE(plan.count, 9u);
}

// ----------------------------------------------------------------------------- behaviour

struct Flat {
  std::unique_ptr<scenes::Scene> sc = scenes::flat_ground();
  FootholdSearchParams p = go2();
  FootholdRequest req;
  Flat() {
    p.max_time_ms = 0;
    req.start = sc->start;
    req.local_goal = scenes::pose_xy_yaw(0.9, 0.0, p.nominal_torso_height, 0.0);
  }
};

TEST(FootholdSearch, ReachesALocalGoalOnFlatGroundInEveryGait) {
  for (int mode = 0; mode < 4; ++mode) {
    Flat f;
    f.p.gait = mode == 1 ? Gait::kTrot : mode == 2 ? Gait::kStaticWalk : Gait::kStandingTrot;
    f.p.acyclic = mode == 3;
    f.p.max_expansions = 100000;  // a capability test: the static walk takes four times the transitions
    f.p.max_nodes = 400000;
    FootholdSearch s(f.p);
    msg::FootholdPlan plan;
    s.plan(f.sc->regions, f.req, plan);
    EXPECT_EQ(plan.status, msg::PlanStatus::kReachedGoal) << "mode " << mode << ": " << describe(s.stats().outcome)
                                                          << " after " << s.stats().expansions << " expansions";
    const check::Report rep = check::check_plan(f.sc->regions, f.p, f.req, plan);
    EXPECT_EQ(rep.error, "") << "mode " << mode;
    EXPECT_LE(rep.goal_distance, f.p.goal_tolerance);
  }
}

// The flat scene's tiles pitched up a 10 deg slope along x (each tile about its own centre, at
// the slope's height there); the start feet on their tiles' centres.
TEST(FootholdSearch, TorsoStandsOverItsFeetOnASlope) {
  const double slope = 10.0 * M_PI / 180.0;
  for (const bool over_feet : {true, false}) {
    Flat f;
    f.p.torso_over_feet = over_feet;
    msg::PlanarRegions& r = f.sc->regions;
    const Eigen::Quaterniond pitch(Eigen::AngleAxisd(-slope, Eigen::Vector3d::UnitY()));
    for (std::uint32_t i = 0; i < r.count; ++i) {
      auto& g = r.regions[i];
      g.world_T_region.translation[2] = std::tan(slope) * g.world_T_region.translation[0];
      g.world_T_region.rotation = {pitch.w(), pitch.x(), pitch.y(), pitch.z()};
      g.normal = {-std::sin(slope), 0.0, std::cos(slope)};
    }
    for (std::size_t leg = 0; leg < 4; ++leg) {
      f.req.start.foot[leg] = r.regions[static_cast<std::size_t>(scenes::region_index(r, f.req.start.region[leg]))].world_T_region.translation;
    }
    f.req.local_goal.translation[2] = std::tan(slope) * f.req.local_goal.translation[0] + f.p.nominal_torso_height;
    FootholdSearch s(f.p);
    msg::FootholdPlan plan;
    s.plan(r, f.req, plan);
    ASSERT_EQ(plan.status, msg::PlanStatus::kReachedGoal) << describe(s.stats().outcome);
    ASSERT_GE(plan.count, 3u);
    EXPECT_EQ(check::check_plan(r, f.p, f.req, plan).error, "");
    for (std::uint32_t k = 0; k < plan.count; ++k) {
      const msg::Stance& st = plan.stances[k];
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      for (std::size_t leg = 0; leg < 4; ++leg) mean += 0.25 * Eigen::Vector3d(st.foot[leg][0], st.foot[leg][1], st.foot[leg][2]);
      const double dx = st.torso.translation[0] - mean.x(), dy = st.torso.translation[1] - mean.y();
      // Along gravity: above the mean foot. Along the normal (the paper): h_nom sin(slope) downhill.
      EXPECT_NEAR(dx, over_feet ? 0.0 : -f.p.nominal_torso_height * std::sin(slope), 1e-6) << "stance " << k;
      EXPECT_NEAR(dy, 0.0, 1e-6) << "stance " << k;
    }
  }
}

TEST(FootholdSearch, RequestedFirstPhaseIsHonoured) {
  for (int phase = 0; phase < 2; ++phase) {
    Flat f;
    f.req.first_phase = phase;
    FootholdSearch s(f.p);
    msg::FootholdPlan plan;
    s.plan(f.sc->regions, f.req, plan);
    ASSERT_GE(plan.count, 2u);
    const check::Report rep = check::check_plan(f.sc->regions, f.p, f.req, plan);
    EXPECT_EQ(rep.error, "");
    EXPECT_EQ(rep.first_phase, phase);
  }
}

TEST(FootholdSearch, BudgetsGiveTheBestPartialPlanAndSaySo) {
  Flat f;
  f.req.local_goal = scenes::pose_xy_yaw(2.0, 0.0, f.p.nominal_torso_height, 0.0);
  f.p.max_expansions = 6;
  FootholdSearch s(f.p);
  msg::FootholdPlan plan;
  s.plan(f.sc->regions, f.req, plan);
  EXPECT_EQ(plan.status, msg::PlanStatus::kPartial);
  EXPECT_EQ(s.stats().outcome, FootholdOutcome::kExpansionBudget);
  EXPECT_NE(std::string(describe(s.stats().outcome)).find("partial"), std::string::npos);
  const check::Report rep = check::check_plan(f.sc->regions, f.p, f.req, plan);
  EXPECT_EQ(rep.error, "");
  check::Torso t0;
  check::nominal_torso(f.sc->regions, f.req.start, f.p, t0);
  const double start_distance = (t0.p - Eigen::Vector3d(2.0, 0.0, f.p.nominal_torso_height)).norm();
  EXPECT_GE(plan.count, 2u);
  EXPECT_LT(rep.goal_distance, start_distance - 0.05) << "the partial plan makes progress";

  // Node storage.
  f.p.max_expansions = 100000;
  f.p.max_nodes = 64;
  FootholdSearch small(f.p);
  small.plan(f.sc->regions, f.req, plan);
  EXPECT_EQ(plan.status, msg::PlanStatus::kPartial);
  EXPECT_EQ(small.stats().outcome, FootholdOutcome::kNodeCapacity);
  EXPECT_EQ(check::check_plan(f.sc->regions, f.p, f.req, plan).error, "");

  // Wall clock: a tiny budget stops the search (the outcome depends on the machine's speed).
  f.p.max_nodes = 200000;
  f.p.max_time_ms = 1e-3;
  FootholdSearch timed(f.p);
  timed.plan(f.sc->regions, f.req, plan);
  EXPECT_EQ(plan.status, msg::PlanStatus::kPartial);
  EXPECT_EQ(timed.stats().outcome, FootholdOutcome::kTimeBudget);
}

TEST(FootholdSearch, StartAlreadyAtTheGoalAndBadInputs) {
  Flat f;
  FootholdSearch s(f.p);
  msg::FootholdPlan plan;
  check::Torso t0;
  check::nominal_torso(f.sc->regions, f.req.start, f.p, t0);
  f.req.local_goal.translation = {t0.p.x() + 0.1, t0.p.y(), t0.p.z()};
  s.plan(f.sc->regions, f.req, plan);
  EXPECT_EQ(plan.status, msg::PlanStatus::kReachedGoal);
  EXPECT_EQ(plan.count, 1u);

  FootholdRequest bad = f.req;
  bad.start.in_contact[2] = false;
  s.plan(f.sc->regions, bad, plan);
  EXPECT_EQ(plan.status, msg::PlanStatus::kNoPlan);
  EXPECT_EQ(plan.count, 0u);
  EXPECT_EQ(s.stats().outcome, FootholdOutcome::kBadStart);

  auto empty = std::make_unique<msg::PlanarRegions>();
  s.plan(*empty, f.req, plan);
  EXPECT_EQ(plan.status, msg::PlanStatus::kNoPlan);
  EXPECT_EQ(s.stats().outcome, FootholdOutcome::kNoRegions);
}

TEST(FootholdSearch, NonSteppableRegionsAreNeverUsed) {
  Flat f;
  // Mark a band across the straight line non-steppable except two lanes at the sides.
  for (std::uint32_t i = 0; i < f.sc->regions.count; ++i) {
    auto& r = f.sc->regions.regions[i];
    const double x = r.world_T_region.translation[0], y = r.world_T_region.translation[1];
    if (x > 0.35 && x < 0.55 && std::abs(y) < 0.25) r.label = msg::Steppability::kNonPassable;
  }
  f.p.max_expansions = 400000;
  f.p.max_nodes = 400000;  // a sideways detour through a lane: a wide search
  FootholdSearch s(f.p);
  msg::FootholdPlan plan;
  s.plan(f.sc->regions, f.req, plan);
  ASSERT_EQ(plan.status, msg::PlanStatus::kReachedGoal) << describe(s.stats().outcome);
  EXPECT_EQ(check::check_plan(f.sc->regions, f.p, f.req, plan).error, "");  // checks labels
}

// Touchdowns of the plan (stances after the first) on any of the regions `ids`.
int touchdowns_on(const msg::FootholdPlan& plan, const std::vector<std::uint32_t>& ids) {
  int n = 0;
  for (std::uint32_t k = 1; k < plan.count; ++k) {
    for (std::size_t leg = 0; leg < 4; ++leg) {
      if (std::find(ids.begin(), ids.end(), plan.stances[k].region[leg]) != ids.end()) ++n;
    }
  }
  return n;
}

// Plans across the flat tiles, where a band of regions (ids) lies across the straight line, and
// checks the plan independently: with a clearance bound on, no touchdown is on the band and the
// search counts the rejections; with it off, the band is used.
void expect_band_kept_off(Flat& f, const std::vector<std::uint32_t>& ids, bool bounded) {
  f.p.max_expansions = 50000;
  FootholdSearch s(f.p);
  msg::FootholdPlan plan;
  s.plan(f.sc->regions, f.req, plan);
  ASSERT_EQ(plan.status, msg::PlanStatus::kReachedGoal) << describe(s.stats().outcome);
  EXPECT_EQ(check::check_plan(f.sc->regions, f.p, f.req, plan).error, "");  // checks the clearance
  if (bounded) {
    EXPECT_EQ(touchdowns_on(plan, ids), 0);
    EXPECT_GT(s.stats().rejected_clearance, 0u);
  } else {
    EXPECT_GT(touchdowns_on(plan, ids), 0) << "the band lies across the straight line: without the bound it is used";
  }
}

// One feasibility model with the swing TO: a touchdown region whose pose lies closer to its
// boundary than min_clearance (the TO's margin) is never planned on.
TEST(FootholdSearch, RegionsTooSmallForTheClearanceAreNeverUsed) {
  auto narrow_band = [](Flat& f) {
    std::vector<std::uint32_t> ids;
    for (std::uint32_t i = 0; i < f.sc->regions.count; ++i) {
      auto& r = f.sc->regions.regions[i];
      const double x = r.world_T_region.translation[0], y = r.world_T_region.translation[1];
      if (x > 0.35 && x < 0.45 && std::abs(y) < 0.3) {
        for (std::size_t v = 0; v < r.n_vertices; ++v) r.boundary[v][0] *= 0.4;  // 0.1 m -> 0.04 m deep
        ids.push_back(r.id);
      }
    }
    return ids;
  };
  for (const double clearance : {0.0, 0.03}) {
    Flat f;
    const auto ids = narrow_band(f);
    ASSERT_GE(ids.size(), 5u);
    f.p.min_clearance = clearance;
    expect_band_kept_off(f, ids, clearance > 0.0);
  }
}

// min_edge_clearance (ours): a region whose pose lies nearer its real edges than the foot's
// radius (a barrier's crown, a level strip a few cm wide) is never a touchdown; regions whose
// real edges are far, or unknown (the boundary's clearance stands in), still are. The checker's
// independent rule agrees.
TEST(FootholdSearch, RegionsNearerTheirRealEdgesThanTheFootAreNeverUsed) {
  for (const double bound : {0.0, 0.03}) {
    Flat f;
    std::vector<std::uint32_t> ids;
    for (std::uint32_t i = 0; i < f.sc->regions.count; ++i) {
      auto& r = f.sc->regions.regions[i];
      const double x = r.world_T_region.translation[0];
      const bool crown = x > 0.35 && x < 0.45;
      r.edge_clearance = crown ? 0.02 : (i % 2 == 0 ? 0.5 : -1.0);
      if (crown) ids.push_back(r.id);
    }
    ASSERT_GE(ids.size(), 5u);
    f.p.min_edge_clearance = bound;
    expect_band_kept_off(f, ids, bound > 0.0);
  }
  // The checker names the rule: the same plan made without the bound fails it with the bound.
  Flat f;
  for (std::uint32_t i = 0; i < f.sc->regions.count; ++i) f.sc->regions.regions[i].edge_clearance = 0.02;
  f.p.max_expansions = 50000;
  FootholdSearch s(f.p);
  msg::FootholdPlan plan;
  s.plan(f.sc->regions, f.req, plan);
  ASSERT_EQ(plan.status, msg::PlanStatus::kReachedGoal);
  f.p.min_edge_clearance = 0.03;
  EXPECT_NE(check::check_plan(f.sc->regions, f.p, f.req, plan).error.find("min_edge_clearance"), std::string::npos);
}

// clearance_cost (ours): a touchdown near its region's real edges costs more. On the tiles, a band
// across the way whose regions say their real edge is at their origin is stepped over where the
// cost applies and stepped on where it does not; the checker's independent edge weight agrees.
TEST(FootholdSearch, ClearanceCostKeepsTouchdownsOffRealEdges) {
  std::vector<std::uint32_t> ids;
  for (const double cost : {0.0, 2.0}) {
    Flat f;
    ids.clear();
    for (std::uint32_t i = 0; i < f.sc->regions.count; ++i) {
      auto& r = f.sc->regions.regions[i];
      const double x = r.world_T_region.translation[0];
      r.edge_clearance = (x > 0.35 && x < 0.45) ? 0.0 : 0.5;
      if (x > 0.35 && x < 0.45) ids.push_back(r.id);
    }
    ASSERT_GE(ids.size(), 5u);
    f.p.preferred_clearance = 0.08;
    f.p.clearance_cost = cost;
    f.p.max_expansions = 50000;
    FootholdSearch s(f.p);
    msg::FootholdPlan plan;
    s.plan(f.sc->regions, f.req, plan);
    ASSERT_EQ(plan.status, msg::PlanStatus::kReachedGoal) << describe(s.stats().outcome);
    const check::Report rep = check::check_plan(f.sc->regions, f.p, f.req, plan);
    ASSERT_EQ(rep.error, "");
    EXPECT_NEAR(rep.cost, s.stats().plan_cost, 1e-9);
    if (cost > 0.0) {
      EXPECT_EQ(touchdowns_on(plan, ids), 0);
    } else {
      EXPECT_GT(touchdowns_on(plan, ids), 0) << "the band lies across the straight line: without the cost it is used";
    }
  }
}

// The same cost against the exhaustive oracle (the small instances' regions lack the field: the
// boundary's clearance, 0.05 m on their 0.1 m squares, stands in).
TEST(FootholdSearch, ClearanceCostEqualsExhaustiveSearch) {
  const int compared = compare_with_oracle(30, [](FootholdSearchParams& p, std::uint32_t seed) {
    p.preferred_clearance = 0.08;
    p.clearance_cost = 1.0;
    p.acyclic = seed % 2 == 1;
  });
  EXPECT_GE(compared, 5);
}

// The stance and yaw costs (ours) keep the plan's stances near the ideal stance and its heading
// steady, where the paper's torso distance alone lets equal-cost shapes wander.
TEST(FootholdSearch, StanceAndYawCostsKeepTheStanceNearTheIdealOne) {
  auto worst = [](const FootholdSearchParams& p, const msg::PlanarRegions& r, const msg::FootholdPlan& plan,
                  double& dev, double& yaw) {
    dev = 0.0;
    yaw = 0.0;
    for (std::uint32_t k = 1; k < plan.count; ++k) {
      check::Torso t;
      ASSERT_TRUE(check::nominal_torso(r, plan.stances[k], p, t));
      for (std::size_t leg = 0; leg < 4; ++leg) {
        const Eigen::Vector3d d = Eigen::Vector3d(plan.stances[k].foot[leg][0], plan.stances[k].foot[leg][1],
                                                  plan.stances[k].foot[leg][2]) - t.p;
        const double iy = (leg % 2 == 0 ? 0.5 : -0.5) * p.stance.width;
        dev = std::max(dev, std::abs(t.y.dot(d) - iy));
      }
      yaw = std::max(yaw, std::abs(std::atan2(t.x.y(), t.x.x())));
    }
  };
  double dev_paper = 0, yaw_paper = 0, dev_ours = 0, yaw_ours = 0;
  for (const bool ours : {false, true}) {
    Flat f;
    if (!ours) f.p.stance_cost = f.p.yaw_cost = f.p.sync_cost = 0.0;
    ASSERT_GT(go2().stance_cost, 0.0);
    ASSERT_GT(go2().yaw_cost, 0.0);
    f.p.max_expansions = 50000;
    FootholdSearch s(f.p);
    msg::FootholdPlan plan;
    s.plan(f.sc->regions, f.req, plan);
    ASSERT_EQ(plan.status, msg::PlanStatus::kReachedGoal) << describe(s.stats().outcome);
    const check::Report rep = check::check_plan(f.sc->regions, f.p, f.req, plan);
    ASSERT_EQ(rep.error, "");
    EXPECT_NEAR(rep.cost, s.stats().plan_cost, 1e-9);  // the checker's independent edge weight
    worst(f.p, f.sc->regions, plan, ours ? dev_ours : dev_paper, ours ? yaw_ours : yaw_paper);
  }
  std::printf("largest sideways foot offset from the ideal stance: %.3f m (paper's weight) -> %.3f m (ours); heading %.3f -> %.3f rad\n",
              dev_paper, dev_ours, yaw_paper, yaw_ours);
  EXPECT_LT(dev_ours, dev_paper);
  EXPECT_LE(dev_ours, 0.06);  // tiles of 0.1 m: a foot lands on a tile next to its ideal place
  EXPECT_LE(yaw_ours, 0.15);
}

// Plans on the flat scene with f's parameters: the plan reaches the local goal and the checker
// accepts it.
void plan_checked(const Flat& f, FootholdSearch& s, msg::FootholdPlan& plan) {
  s.plan(f.sc->regions, f.req, plan);
  ASSERT_EQ(plan.status, msg::PlanStatus::kReachedGoal) << describe(s.stats().outcome);
  EXPECT_EQ(check::check_plan(f.sc->regions, f.p, f.req, plan).error, "");
}

// max_heading_error: every stance's nominal heading within the bound of the local goal's yaw (0
// here, as the start's). With the paper's edge weight (no stance, yaw or sync cost) the plan on
// the tiles wanders 0.14 rad (the test above); bounded at 0.05 rad it may not, and the checker
// (which applies the same rule independently) accepts the plan.
TEST(FootholdSearch, HeadingStaysWithinItsBoundOfTheLocalGoalsYaw) {
  double worst[2] = {0.0, 0.0};
  for (const bool bounded : {false, true}) {
    Flat f;
    f.p.stance_cost = f.p.yaw_cost = f.p.sync_cost = 0.0;
    f.p.max_heading_error = bounded ? 0.05 : 0.0;
    f.p.max_expansions = 50000;
    FootholdSearch s(f.p);
    msg::FootholdPlan plan;
    plan_checked(f, s, plan);
    ASSERT_FALSE(HasFatalFailure());
    for (std::uint32_t k = 0; k < plan.count; ++k) {
      check::Torso t;
      ASSERT_TRUE(check::nominal_torso(f.sc->regions, plan.stances[k], f.p, t));
      worst[bounded] = std::max(worst[bounded], std::abs(std::atan2(t.x.y(), t.x.x())));
    }
    if (bounded) {
      EXPECT_GT(s.stats().rejected_heading, 0u);
    }
  }
  std::printf("largest stance heading off the local goal's: %.3f rad unbounded, %.3f rad bounded at 0.05\n", worst[0],
              worst[1]);
  EXPECT_GT(worst[0], 0.05);
  EXPECT_LE(worst[1], 0.05 + 1e-9);
}

// The largest distance of a torso from its stance feet's line over a plan's two-foot swings.
double worst_support_offset(const msg::PlanarRegions& regions, const FootholdSearchParams& p, const msg::FootholdPlan& plan) {
  double worst = 0.0;
  for (std::uint32_t k = 1; k < plan.count; ++k) {
    const msg::Stance& a = plan.stances[k - 1];
    const msg::Stance& b = plan.stances[k];
    unsigned moved = 0;
    for (std::size_t leg = 0; leg < 4; ++leg) {
      if (a.region[leg] != b.region[leg]) moved |= 1u << leg;
    }
    check::Torso ta, tb;
    EXPECT_TRUE(check::nominal_torso(regions, a, p, ta));
    EXPECT_TRUE(check::nominal_torso(regions, b, p, tb));
    worst = std::max({worst, check::support_offset(a, moved, ta.p), check::support_offset(a, moved, tb.p)});
  }
  return worst;
}

// max_support_offset: in each two-foot swing both nominal torsos lie within the bound of the line
// through the two stance feet (the plan checker applies the rule independently).
TEST(FootholdSearch, TorsosOfADiagonalSwingStayNearTheStanceFeetsLine) {
  constexpr double kBound = 0.015;
  double worst[2] = {0.0, 0.0};
  for (const bool bounded : {false, true}) {
    Flat f;
    f.p.max_support_offset = bounded ? kBound : 0.0;
    f.p.max_expansions = 50000;
    FootholdSearch s(f.p);
    msg::FootholdPlan plan;
    plan_checked(f, s, plan);
    ASSERT_FALSE(HasFatalFailure());
    worst[bounded] = worst_support_offset(f.sc->regions, f.p, plan);
    if (bounded) {
      EXPECT_GT(s.stats().rejected_support, 0u);
    }
  }
  std::printf("largest torso offset from a diagonal support line: %.3f m unbounded, %.3f m bounded at %.3f\n", worst[0],
              worst[1], kBound);
  EXPECT_GT(worst[0], kBound);
  EXPECT_LE(worst[1], kBound + 1e-9);
}

// The flat walk planned with a stance rule off and on (set(p, on)), and measure(plan) of each;
// from a start with its feet start_half_width either side of the centre line where it is set.
using PlanMeasure = std::function<double(const msg::PlanarRegions&, const FootholdSearchParams&, const msg::FootholdPlan&)>;
std::array<double, 2> flat_walk_off_and_on(const std::function<void(FootholdSearchParams&, bool)>& set,
                                           const PlanMeasure& measure, double start_half_width = 0.0) {
  std::array<double, 2> m{0.0, 0.0};
  for (const bool on : {false, true}) {
    Flat f;
    if (start_half_width > 0.0) f.req.start = scenes::snap_stance(f.sc->regions, 0.0, 0.0, 0.0, 0.175, start_half_width);
    f.p.max_expansions = 50000;
    set(f.p, on);
    FootholdSearch s(f.p);
    msg::FootholdPlan plan;
    plan_checked(f, s, plan);
    if (::testing::Test::HasFatalFailure()) return m;
    m[on ? 1 : 0] = measure(f.sc->regions, f.p, plan);
  }
  return m;
}

// The front and hind pairs' offsets (left minus right foot) along the stance's heading x and its
// side y, for the stances of a plan from first on.
template <typename Visit>
void for_each_pair_offset(const msg::PlanarRegions& regions, const FootholdSearchParams& p, const msg::FootholdPlan& plan,
                          std::uint32_t first, Visit&& visit) {
  for (std::uint32_t k = first; k < plan.count; ++k) {
    const msg::Stance& st = plan.stances[k];
    check::Torso t;
    EXPECT_TRUE(check::nominal_torso(regions, st, p, t));
    const auto foot = [&](std::size_t leg) { return Eigen::Vector3d(st.foot[leg][0], st.foot[leg][1], st.foot[leg][2]); };
    for (const Eigen::Vector3d& d : {Eigen::Vector3d(foot(0) - foot(1)), Eigen::Vector3d(foot(2) - foot(3))}) {
      visit(t.x.dot(d), t.y.dot(d));
    }
  }
}

// stance.max_shear: no stance's left feet lead or trail their right neighbours by more than the
// bound, relative to l_ideal (the plan checker applies it independently).
TEST(FootholdSearch, StanceShearStaysWithinItsBound) {
  constexpr double kBound = 0.15;
  const auto worst = flat_walk_off_and_on(
      [](FootholdSearchParams& p, bool on) {
        p.stance.max_shear = on ? kBound : 0.0;
        p.max_heading_error = 0.0;  // on 0.1 m tiles a trot keeps 0.05 m of shear only by turning
      },
      [](const msg::PlanarRegions& regions, const FootholdSearchParams& p, const msg::FootholdPlan& plan) {
        double w = 0.0;
        for_each_pair_offset(regions, p, plan, 0, [&](double along, double) { w = std::max(w, std::abs(along)); });
        return w / p.stance.length;
      });
  ASSERT_FALSE(HasFatalFailure());
  std::printf("largest stance shear: %.3f l_ideal unbounded, %.3f bounded at %.3f\n", worst[0], worst[1], kBound);
  EXPECT_GT(worst[0], kBound);
  EXPECT_LT(worst[1], kBound + 1e-9);
}

// stance.max_narrowing: from a start 0.30 m wide, with w_ideal 0.23 m, a stance cost of 1 draws
// the feet onto the tiles 0.20 m apart (0.87 w_ideal); bounded at 0.1 no stance is narrower than
// 0.9 w_ideal, though wider ones keep max_width_error (the plan checker applies both
// independently).
TEST(FootholdSearch, StanceNarrowingStaysWithinItsBound) {
  constexpr double kNarrowing = 0.1;
  const auto narrowest = flat_walk_off_and_on(
      [](FootholdSearchParams& p, bool on) {
        p.stance.width = 0.23;
        p.stance_cost = 1.0;
        const double narrowing = kNarrowing;  // read, not bound to a reference: no capture needed
        p.stance.max_narrowing = on ? std::optional<double>(narrowing) : std::nullopt;
      },
      [](const msg::PlanarRegions& regions, const FootholdSearchParams& p, const msg::FootholdPlan& plan) {
        double n = INFINITY;
        for_each_pair_offset(regions, p, plan, 0, [&](double, double side) { n = std::min(n, side); });
        return n / p.stance.width;
      },
      0.15);
  ASSERT_FALSE(HasFatalFailure());
  std::printf("narrowest stance: %.3f w_ideal with max_width_error %.2f, %.3f with max_narrowing %.2f\n", narrowest[0],
              Flat().p.stance.max_width_error, narrowest[1], kNarrowing);
  EXPECT_LT(narrowest[0], 1.0 - kNarrowing);
  EXPECT_GT(narrowest[1], 1.0 - kNarrowing - 1e-9);
}

TEST(FootholdSearch, StanceNarrowingRuleEqualsExhaustiveSearch) {
  const int compared = compare_with_oracle(30, [](FootholdSearchParams& p, std::uint32_t seed) {
    p.stance.max_narrowing = 0.15;
    p.gait = seed % 2 == 1 ? Gait::kStaticWalk : Gait::kStandingTrot;
  });
  EXPECT_GE(compared, 5);
}

TEST(FootholdSearch, StanceShearRuleEqualsExhaustiveSearch) {
  const int compared = compare_with_oracle(40, [](FootholdSearchParams& p, std::uint32_t seed) {
    p.stance.max_shear = 0.5;
    p.gait = seed % 2 == 1 ? Gait::kStaticWalk : Gait::kStandingTrot;
  });
  EXPECT_GE(compared, 5);
}

// A start the robot already stands in with its front and hind pairs 0.60 m apart (w_ideal 0.25,
// bound 0.375) and 0.60 m long (l_ideal 0.35, bound 0.525), as an executed stance can be: the
// search may not turn it away (the stalls of docs/benchmark.md). It walks to the goal, the
// lengths come back inside their bound, and no stance on the way breaks a bound further than the
// stance before it did (the checker's own rule).
TEST(FootholdSearch, StartOutsideTheStanceBoundsIsNoStall) {
  Flat f;
  f.req.start = scenes::snap_stance(f.sc->regions, 0.0, 0.0, 0.0, 0.30, 0.30);
  f.p.max_expansions = 50000;
  FootholdSearch s(f.p);
  msg::FootholdPlan plan;
  plan_checked(f, s, plan);
  ASSERT_FALSE(HasFatalFailure());
  const auto width = [](const msg::Stance& st, std::size_t a, std::size_t b) { return st.foot[a][1] - st.foot[b][1]; };
  const auto length = [](const msg::Stance& st, std::size_t a, std::size_t b) { return st.foot[a][0] - st.foot[b][0]; };
  const msg::Stance& first = plan.stances[0];
  const msg::Stance& last = plan.stances[plan.count - 1];
  std::printf("front width %.3f -> %.3f m, left length %.3f -> %.3f m over %u stances\n", width(first, 0, 1),
              width(last, 0, 1), length(first, 0, 2), length(last, 0, 2), plan.count);
  const double w_max = (1.0 + f.p.stance.max_width_error) * f.p.stance.width;
  const double l_max = (1.0 + f.p.stance.max_length_error) * f.p.stance.length;
  EXPECT_GT(width(first, 0, 1), w_max);
  EXPECT_GT(length(first, 0, 2), l_max);
  for (std::uint32_t k = 1; k < plan.count; ++k) {
    EXPECT_LE(width(plan.stances[k], 0, 1), width(plan.stances[k - 1], 0, 1) + 1e-9) << "stance " << k;
    EXPECT_LE(width(plan.stances[k], 2, 3), width(plan.stances[k - 1], 2, 3) + 1e-9) << "stance " << k;
  }
  EXPECT_LT(width(last, 0, 1), width(first, 0, 1));
  EXPECT_LT(length(last, 0, 2), l_max);
  EXPECT_LT(length(last, 1, 3), l_max);
  EXPECT_GT(s.stats().rejected_stability, 0u);  // successors wider still are turned away
}

// The same rule against the exhaustive oracle, from starts half of which break the width bound
// (0.22-0.34 m stances on tiles 0.14 m apart across, w_ideal 0.25 m, bound 0.0375 m).
TEST(FootholdSearch, StanceBoundsFromABrokenStartEqualExhaustiveSearch) {
  int from_broken_start = 0;
  const int compared = compare_with_oracle(
      60,
      [](FootholdSearchParams& p, std::uint32_t seed) {
        p.stance.max_width_error = 0.15;
        p.gait = seed % 2 == 1 ? Gait::kStaticWalk : Gait::kStandingTrot;
      },
      nullptr, &from_broken_start);
  EXPECT_GE(compared, 4);
  EXPECT_GE(from_broken_start, 4);
}

TEST(FootholdSearch, StepUsesTheBaseStateAndTheTorsoPath) {
  Flat f;
  FootholdSearch s(f.p);
  msg::BaseState state;
  state.valid = true;
  state.t_sample = 42;
  // Feet a little off the tile centres, still on the tiles.
  for (std::size_t leg = 0; leg < 4; ++leg) {
    state.foot_position[leg] = f.sc->start.foot[leg];
    state.foot_position[leg][0] += 0.02;
    state.foot_position[leg][1] -= 0.01;
    state.contact[leg] = true;
  }
  const msg::Stance st = s.start_stance(f.sc->regions, state);
  for (std::size_t leg = 0; leg < 4; ++leg) {
    EXPECT_EQ(st.region[leg], f.sc->start.region[leg]);
    EXPECT_EQ(st.foot[leg], state.foot_position[leg]);  // the measured position is kept (foot radius 0)
  }
  msg::TorsoPath torso;
  torso.valid = true;
  torso.count = 1;
  torso.local_goal = f.req.local_goal;
  torso.t_sample = 40;
  const msg::FootholdPlan& plan = s.step(f.sc->regions, state, torso);
  EXPECT_EQ(plan.status, msg::PlanStatus::kReachedGoal);
  EXPECT_EQ(plan.t_sample, 42);
  FootholdRequest req;
  req.start = st;
  req.local_goal = torso.local_goal;
  EXPECT_EQ(check::check_plan(f.sc->regions, f.p, req, plan).error, "");

  torso.valid = false;
  EXPECT_EQ(s.step(f.sc->regions, state, torso).status, msg::PlanStatus::kNoPlan);
  EXPECT_EQ(s.stats().outcome, FootholdOutcome::kNoLocalGoal);
  state.valid = false;
  torso.valid = true;
  EXPECT_EQ(s.step(f.sc->regions, state, torso).count, 0u);
  EXPECT_EQ(s.stats().outcome, FootholdOutcome::kBadStart);

  // Measured feet are sphere centres; footholds are contact points: with the robot's foot radius
  // the start stance lies on the regions, as every planned foothold does (a start stance 3 cm
  // high put the swing TO's stance legs 3 cm above the real feet, and its IK out of reach).
  FootholdSearchParams pr = f.p;
  pr.foot_radius = 0.03;
  FootholdSearch sr(pr);
  msg::BaseState lifted = state;
  lifted.valid = true;
  for (std::size_t leg = 0; leg < 4; ++leg) lifted.foot_position[leg][2] += 0.03;
  const msg::Stance sc = sr.start_stance(f.sc->regions, lifted);
  for (std::size_t leg = 0; leg < 4; ++leg) {
    EXPECT_EQ(sc.region[leg], f.sc->start.region[leg]);
    EXPECT_NEAR(sc.foot[leg][2], state.foot_position[leg][2], 1e-12) << "contact point on the region";
    EXPECT_EQ(sc.foot[leg][0], state.foot_position[leg][0]);
  }
}

// Receding plans: a continuation starts at the executed plan's last stance (its feet where the
// reference leaves them, on the regions of the newer region message, whatever their ids), goes
// on with the swing set after the last step, and says which request it answers.
TEST(FootholdSearch, ContinuationPlansOnFromTheLastStanceWithTheNextSwingSet) {
  for (int first = 0; first < 2; ++first) {
    Flat f;
    FootholdSearch s(f.p);
    msg::FootholdPlan head;
    f.req.first_phase = first;
    f.req.local_goal = scenes::pose_xy_yaw(0.45, 0.0, f.p.nominal_torso_height, 0.0);
    s.plan(f.sc->regions, f.req, head);
    ASSERT_GE(head.count, 3u) << describe(s.stats().outcome);
    const msg::Stance& before = head.stances[head.count - 2];
    const msg::Stance& end = head.stances[head.count - 1];

    msg::PlanarRegions renumbered = f.sc->regions;  // the next region message: other ids
    for (std::uint32_t i = 0; i < renumbered.count; ++i) renumbered.regions[i].id += 1000;
    msg::ReplanRequest q;
    q.t_sample = 77;
    q.cause = msg::ReplanCause::kReferenceCompleted;
    q.continuation = true;
    q.before = before;
    q.end = end;
    msg::TorsoPath torso;
    torso.valid = true;
    torso.count = 1;
    torso.t_sample = 70;
    torso.local_goal = scenes::pose_xy_yaw(0.9, 0.0, f.p.nominal_torso_height, 0.0);
    const msg::FootholdPlan& tail = s.continue_from(renumbered, q, torso);
    EXPECT_EQ(tail.continues, 77);
    ASSERT_GE(tail.count, 2u) << describe(s.stats().outcome);
    EXPECT_EQ(tail.status, msg::PlanStatus::kReachedGoal);
    for (std::size_t leg = 0; leg < 4; ++leg) {
      EXPECT_EQ(tail.stances[0].foot[leg], end.foot[leg]) << "leg " << leg;
      EXPECT_EQ(tail.stances[0].region[leg], end.region[leg] + 1000) << "leg " << leg;
    }
    // The last step of the head moved one diagonal; the continuation's first moves the other.
    const int next = s.phase_after(before, end);
    ASSERT_GE(next, 0);
    EXPECT_EQ(next, (s.phase_after(head.stances[head.count - 3], before) + 1) % 2);
    FootholdRequest req;
    req.start = tail.stances[0];
    req.local_goal = torso.local_goal;
    const check::Report rep = check::check_plan(renumbered, f.p, req, tail);
    EXPECT_EQ(rep.error, "");
    EXPECT_EQ(rep.first_phase, next);
    // A plan from the measured state is no continuation.
    msg::BaseState state;
    state.valid = true;
    for (std::size_t leg = 0; leg < 4; ++leg) state.foot_position[leg] = end.foot[leg];
    EXPECT_EQ(s.step(renumbered, state, torso).continues, 0);
    // A foot on floor the newer regions no longer hold: no continuation (the robot stops and plans
    // from where it stands), and the answer still names the request.
    msg::ReplanRequest off = q;
    off.end.foot[2][0] -= 5.0;
    const msg::FootholdPlan& none = s.continue_from(renumbered, off, torso);
    EXPECT_EQ(none.count, 0u);
    EXPECT_EQ(none.status, msg::PlanStatus::kNoPlan);
    EXPECT_EQ(none.continues, 77);
    EXPECT_EQ(s.stats().outcome, FootholdOutcome::kBadStart);
  }
}

// A Go2 stance on four 0.1 m tiles with one more tile, 0.1 m ahead of LH: no diagonal pair has a
// touchdown for both its feet, so the gait's cycle has no successor; LH alone can step.
struct OneFreeTile {
  msg::PlanarRegions regions{};
  FootholdSearchParams p = go2();
  FootholdRequest req;
  std::uint32_t free_tile = 0;
  OneFreeTile() {
    p.max_time_ms = 0;
    p.stuck_time = 0.0;  // retry at once (the wait: AcyclicRetryWaitsForTheSameStartToStayStuck)
    const double hl = 0.5 * p.stance.length, hw = 0.5 * p.stance.width;
    for (const double x : {hl, -hl})
      for (const double y : {hw, -hw}) scenes::add_rect(regions, x, y, 0.0, 0.0, 0.1, 0.1);
    free_tile = scenes::add_rect(regions, -hl + 0.1, hw, 0.0, 0.0, 0.1, 0.1);
    req.start = scenes::snap_stance(regions, 0.0, 0.0, 0.0, hl, hw);
    req.local_goal = scenes::pose_xy_yaw(1.0, 0.0, p.nominal_torso_height, 0.0);
  }
};

TEST(FootholdSearch, AcyclicRetryStepsOneFootWhereTheGaitsCycleIsStuck) {
  OneFreeTile f;
  f.p.acyclic_when_stuck = false;
  FootholdSearch cyclic(f.p);
  msg::FootholdPlan plan;
  cyclic.plan(f.regions, f.req, plan);
  ASSERT_EQ(plan.count, 1u) << "the scene must leave the gait's cycle no successor";
  EXPECT_EQ(cyclic.stats().outcome, FootholdOutcome::kExhausted);
  EXPECT_FALSE(cyclic.stats().acyclic_retry);

  f.p.acyclic_when_stuck = true;
  FootholdSearch retry(f.p);
  retry.plan(f.regions, f.req, plan);
  ASSERT_EQ(plan.count, 2u) << describe(retry.stats().outcome);
  EXPECT_TRUE(retry.stats().acyclic_retry);
  EXPECT_EQ(plan.stances[1].region[kLH], f.free_tile);
  for (const std::size_t leg : {kLF, kRF, kRH}) EXPECT_EQ(plan.stances[1].region[leg], plan.stances[0].region[leg]);
  // Valid as an acyclic plan, and the acyclic optimum (the exhaustive oracle) toward the goal.
  FootholdSearchParams acyclic = f.p;
  acyclic.acyclic = true;
  EXPECT_EQ(check::check_plan(f.regions, acyclic, f.req, plan).error, "");
  EXPECT_EQ(check::check_plan(f.regions, f.p, f.req, plan).error, "");  // the checker allows the retry
  FootholdSearchParams strict = f.p;
  strict.acyclic_when_stuck = false;
  EXPECT_NE(check::check_plan(f.regions, strict, f.req, plan).error, "");
  EXPECT_TRUE(retry.params().acyclic_when_stuck && !retry.params().acyclic);  // the retry leaves the mode as it was

  // A continuation's requested phase is not retried (the robot stops and plans from its stance).
  for (const int phase : {0, 1}) {
    FootholdRequest cont = f.req;
    cont.first_phase = phase;
    retry.plan(f.regions, cont, plan);
    EXPECT_EQ(plan.count, 1u) << "phase " << phase;
    EXPECT_FALSE(retry.stats().acyclic_retry) << "phase " << phase;
  }

  // The next plan, with the free tile taken, finds the cycle stuck again and retries again; on
  // flat ground the cycle has successors and no retry happens.
  Flat flat;
  flat.p.acyclic_when_stuck = true;
  FootholdSearch on_flat(flat.p);
  on_flat.plan(flat.sc->regions, flat.req, plan);
  EXPECT_FALSE(on_flat.stats().acyclic_retry);
  flat.p.acyclic_when_stuck = false;
  msg::FootholdPlan plain;
  FootholdSearch(flat.p).plan(flat.sc->regions, flat.req, plain);
  EXPECT_EQ(plan.count, plain.count);
  EXPECT_EQ(plan.stances[plan.count - 1].foot, plain.stances[plain.count - 1].foot);
}

// The retry waits until the gait's cycle has led nowhere from the same start for stuck_time (on
// the regions' t_sample); a start that moved, or a plan that leads on, starts the wait again.
TEST(FootholdSearch, AcyclicRetryWaitsForTheSameStartToStayStuck) {
  OneFreeTile f;
  f.p.stuck_time = 1.0;
  FootholdSearch s(f.p);
  msg::FootholdPlan plan;
  auto plan_at = [&](double t, const FootholdRequest& req) {
    f.regions.t_sample = static_cast<TimeNs>(t * 1e9);
    s.plan(f.regions, req, plan);
    return s.stats().acyclic_retry;
  };
  EXPECT_FALSE(plan_at(10.0, f.req));
  EXPECT_DOUBLE_EQ(s.stats().stuck_for, 0.0);
  EXPECT_FALSE(plan_at(10.5, f.req));
  EXPECT_NEAR(s.stats().stuck_for, 0.5, 1e-9);
  EXPECT_EQ(plan.count, 1u);
  EXPECT_TRUE(plan_at(11.0, f.req));
  EXPECT_EQ(plan.count, 2u);
  EXPECT_TRUE(plan_at(11.1, f.req));  // still the same start: retried again
  // The start moved by more than the robot's own sway: the wait starts again.
  FootholdRequest moved = f.req;
  moved.start.foot[kRF][0] += 0.03;
  EXPECT_FALSE(plan_at(11.2, moved));
  EXPECT_DOUBLE_EQ(s.stats().stuck_for, 0.0);
  EXPECT_FALSE(plan_at(12.1, moved));
  EXPECT_TRUE(plan_at(12.2, moved));
  // A continuation's requested phase neither retries nor restarts the wait.
  FootholdRequest cont = moved;
  cont.first_phase = 0;
  EXPECT_FALSE(plan_at(12.3, cont));
  EXPECT_TRUE(plan_at(12.4, moved));
}

// The retry spends what the first search left of the expansion budget: one bound for both.
TEST(FootholdSearch, AcyclicRetryStaysWithinTheExpansionBudget) {
  OneFreeTile f;
  f.p.acyclic_when_stuck = true;
  f.p.max_expansions = 1;  // the cyclic search expands the start and spends it all
  FootholdSearch s(f.p);
  msg::FootholdPlan plan;
  s.plan(f.regions, f.req, plan);
  EXPECT_TRUE(s.stats().acyclic_retry);
  EXPECT_EQ(plan.count, 1u);
  EXPECT_EQ(s.stats().expansions, 1u);
  EXPECT_EQ(s.stats().outcome, FootholdOutcome::kExpansionBudget);
}

TEST(FootholdSearch, SwitchingGaitAndAcyclicAtRunTime) {
  Flat f;
  FootholdSearch s(f.p);
  msg::FootholdPlan plan;
  s.set_gait(Gait::kStaticWalk);
  f.p.gait = Gait::kStaticWalk;
  s.plan(f.sc->regions, f.req, plan);
  EXPECT_EQ(check::check_plan(f.sc->regions, f.p, f.req, plan).error, "");
  s.set_acyclic(true);
  f.p.acyclic = true;
  s.plan(f.sc->regions, f.req, plan);
  EXPECT_EQ(check::check_plan(f.sc->regions, f.p, f.req, plan).error, "");
  EXPECT_TRUE(s.params().acyclic);
}

bool same_plan(const msg::FootholdPlan& a, const msg::FootholdPlan& b) {
  if (a.status != b.status || a.count != b.count) return false;
  for (std::uint32_t k = 0; k < a.count; ++k) {
    if (a.stances[k].foot != b.stances[k].foot || a.stances[k].region != b.stances[k].region ||
        a.stances[k].torso.translation != b.stances[k].torso.translation ||
        a.stances[k].torso.rotation != b.stances[k].torso.rotation) {
      return false;
    }
  }
  return true;
}

// Same inputs, same outputs: nothing of an earlier plan leaks into the next (LET determinism).
TEST(FootholdSearch, DeterministicAcrossCallsAndInstances) {
  const auto stones = scenes::sparse_stones_300(1);
  const auto flat = scenes::flat_ground();
  FootholdSearchParams p = go2();
  p.max_time_ms = 0;
  FootholdRequest a, b;
  a.start = stones->start;
  a.local_goal = scenes::pose_xy_yaw(1.7, 0.0, 0.325, 0.0);
  b.start = flat->start;
  b.local_goal = scenes::pose_xy_yaw(1.2, 0.3, 0.325, 0.0);
  FootholdSearch s1(p), s2(p);
  auto p1 = std::make_unique<msg::FootholdPlan>(), p2 = std::make_unique<msg::FootholdPlan>(),
       p3 = std::make_unique<msg::FootholdPlan>();
  s1.plan(stones->regions, a, *p1);
  const FootholdSearchStats st1 = s1.stats();
  s1.plan(flat->regions, b, *p3);
  s2.plan(flat->regions, b, *p2);
  EXPECT_TRUE(same_plan(*p2, *p3));
  s1.plan(stones->regions, a, *p2);
  EXPECT_TRUE(same_plan(*p1, *p2));
  EXPECT_EQ(s1.stats().expansions, st1.expansions);
  EXPECT_EQ(s1.stats().nodes, st1.nodes);
  EXPECT_EQ(s1.stats().candidates, st1.candidates);
  std::printf("stones: %u expansions, %u families, %llu candidates\n", st1.expansions, st1.nodes,
              static_cast<unsigned long long>(st1.candidates));
}

TEST(FootholdSearch, NoHeapAllocationPerPlan) {
  Flat f;
  f.p.max_time_ms = 5.0;  // the clock path too
  FootholdSearch s(f.p);
  auto plan = std::make_unique<msg::FootholdPlan>();
  const auto stones = scenes::sparse_stones_300(1);
  FootholdRequest stones_req;
  stones_req.start = stones->start;
  stones_req.local_goal = scenes::pose_xy_yaw(1.7, 0.0, f.p.nominal_torso_height, 0.0);
  msg::BaseState state;
  state.valid = true;
  for (std::size_t leg = 0; leg < 4; ++leg) state.foot_position[leg] = f.sc->start.foot[leg];
  msg::TorsoPath torso;
  torso.valid = true;
  torso.local_goal = f.req.local_goal;
  const auto stuck = std::make_unique<OneFreeTile>();
  ASSERT_TRUE(f.p.acyclic_when_stuck);

  testing::AllocationCounter c;
  s.plan(f.sc->regions, f.req, *plan);             // reached
  s.plan(stones->regions, stones_req, *plan);       // another scene
  f.req.local_goal = scenes::pose_xy_yaw(3.0, 0.0, 0.3, 0.0);
  s.plan(f.sc->regions, f.req, *plan);             // partial (budget)
  s.step(f.sc->regions, state, torso);
  s.plan(stuck->regions, stuck->req, *plan);        // the wait for the acyclic retry starts
  stuck->regions.t_sample += static_cast<TimeNs>(f.p.stuck_time * 1e9);
  s.plan(stuck->regions, stuck->req, *plan);        // the acyclic retry
  EXPECT_TRUE(s.stats().acyclic_retry);
  EXPECT_EQ(c.count(), 0u);
}

}  // namespace
}  // namespace quadpips::planning
