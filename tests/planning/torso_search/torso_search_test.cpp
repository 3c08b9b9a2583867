// Torso search: configuration, optimality against Dijkstra on an explicitly built graph (the
// test's own construction of paper Sec. V-B's nodes and edges), edge limits along every path,
// local radius, unreachable goals, budgets, truncation and zero heap allocation per plan.
#include "planning/torso_search/torso_search.hpp"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <numbers>
#include <queue>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "common/config/config.hpp"
#include "common/testing/alloc_counter.hpp"
#include "tests/planning/scenes/scenes.hpp"

namespace quadpips::planning {
namespace {

constexpr double kPi = std::numbers::pi;

TorsoSearchParams go2() {
  TorsoSearchParams p = TorsoSearchParams::load(scenes::planning_config_path(), "go2");
  p.max_time_ms = 0;  // deterministic
  return p;
}

double wrap(double a) { return std::remainder(a, 2.0 * kPi); }

double yaw_of(const msg::PoseData& p) {
  const Eigen::Quaterniond q(p.rotation[0], p.rotation[1], p.rotation[2], p.rotation[3]);
  const Eigen::Matrix3d r = q.normalized().toRotationMatrix();
  return std::atan2(r(1, 0), r(0, 0));
}
Eigen::Vector3d pos_of(const msg::PoseData& p) {
  return Eigen::Vector3d(p.translation[0], p.translation[1], p.translation[2]);
}

std::string load_error(const std::string& text) {
  try {
    TorsoSearchParams::from_config(config::Node::load_string(text, "planning.yaml"), "go2");
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(TorsoSearchConfig, ReadsTheAuthorsNumbers) {
  const TorsoSearchParams p = TorsoSearchParams::load(scenes::planning_config_path(), "go2");
  EXPECT_NEAR(p.yaw_step, kPi / 8, 1e-7);
  EXPECT_DOUBLE_EQ(p.node_spacing, 0.25);
  EXPECT_DOUBLE_EQ(p.local_search_radius, 1.25);
  EXPECT_DOUBLE_EQ(p.nominal_torso_height, 0.325);
  EXPECT_GT(p.max_time_ms, 0.0);
  const TorsoSearchParams a = TorsoSearchParams::load(scenes::planning_config_path(), "anymal_c");
  EXPECT_DOUBLE_EQ(a.nominal_torso_height, 0.578);  // the robot YAML's nominal base height

  std::ifstream f(scenes::planning_config_path());
  std::stringstream s;
  s << f.rdbuf();
  const std::string text = s.str();
  EXPECT_EQ(load_error(text), "");
  std::string bad = text;
  bad.replace(bad.find("yaw_weight:"), 11, "yaw_wieght:");
  std::string e = load_error(bad);
  EXPECT_NE(e.find("torso_search.yaw_wieght"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key"), std::string::npos) << e;
  bad = text;
  bad.replace(bad.find("node_spacing: 0.25"), 18, "node_spacing: -0.1");
  e = load_error(bad);
  EXPECT_NE(e.find("robots.go2.torso_search.node_spacing"), std::string::npos) << e;
  EXPECT_NE(e.find("planning.yaml:"), std::string::npos) << e;
}

// ----------------------------------------------------------------------------- oracle

// The torso graph built explicitly (every node pair tested), and Dijkstra over it.
struct Oracle {
  struct Node {
    Eigen::Vector3d p;
    double yaw;
  };
  std::vector<Node> nodes;  // the start is node 0
  double cost = std::numeric_limits<double>::infinity();
  std::size_t goal = 0;

  Oracle(const msg::PlanarRegions& r, const TorsoSearchParams& p, const msg::PoseData& start,
         const msg::GoalCommand& goal_cmd) {
    nodes.push_back({pos_of(start), yaw_of(start)});
    const auto n_yaw = static_cast<int>(std::lround(2 * kPi / p.yaw_step));
    std::vector<Eigen::Vector3d> kept;
    for (std::uint32_t i = 0; i < r.count; ++i) {
      const auto& g = r.regions[i];
      if (g.label != msg::Steppability::kSteppable) continue;
      const Eigen::Vector3d n = Eigen::Vector3d(g.normal[0], g.normal[1], g.normal[2]).normalized();
      const Eigen::Vector3d c(g.world_T_region.translation[0], g.world_T_region.translation[1],
                              g.world_T_region.translation[2]);
      if (p.local_search_radius > 0 && (c - pos_of(start)).head<2>().norm() > p.local_search_radius) continue;
      const Eigen::Vector3d lifted = c + p.nominal_torso_height * n;
      bool merged = false;
      for (const auto& k : kept) merged = merged || (k - lifted).norm() < p.node_spacing;
      if (merged) continue;
      kept.push_back(lifted);
      const double yaw0 = yaw_of(g.world_T_region);
      for (int k = 0; k < n_yaw; ++k) nodes.push_back({lifted, wrap(yaw0 + k * p.yaw_step)});
    }
    if (nodes.size() == 1) return;
    // Goal node: nearest the goal in xy distance + weighted yaw difference.
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 1; i < nodes.size(); ++i) {
      const double d = std::hypot(nodes[i].p.x() - goal_cmd.x, nodes[i].p.y() - goal_cmd.y) +
                       p.yaw_weight * std::abs(wrap(nodes[i].yaw - goal_cmd.yaw));
      if (d < best - 1e-12) {
        best = d;
        goal = i;
      }
    }
    // Dijkstra.
    std::vector<double> dist(nodes.size(), std::numeric_limits<double>::infinity());
    using Item = std::pair<double, std::size_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> q;
    dist[0] = 0;
    q.push({0.0, 0});
    while (!q.empty()) {
      const auto [d, u] = q.top();
      q.pop();
      if (d > dist[u]) continue;
      for (std::size_t v = 1; v < nodes.size(); ++v) {
        if (v == u) continue;
        const double e = (nodes[v].p - nodes[u].p).norm();
        const double dy = std::abs(wrap(nodes[v].yaw - nodes[u].yaw));
        if (e > p.max_edge_distance || dy > p.max_yaw_difference + 1e-9) continue;
        const double nd = d + e + p.yaw_weight * dy;
        if (nd < dist[v]) {
          dist[v] = nd;
          q.push({nd, v});
        }
      }
    }
    cost = dist[goal];
  }
};

// Random regions: flat tiles at varied heights and yaws, in a 2 x 1.2 m field.
std::unique_ptr<msg::PlanarRegions> random_regions(std::uint32_t seed, int count) {
  auto r = std::make_unique<msg::PlanarRegions>();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> x(0.0, 2.0), y(-0.6, 0.6), z(-0.05, 0.05), yaw(-kPi, kPi);
  for (int i = 0; i < count; ++i) scenes::add_rect(*r, x(rng), y(rng), z(rng), yaw(rng), 0.1, 0.1);
  return r;
}

TEST(TorsoSearch, CostEqualsDijkstraOnTheExplicitGraph) {
  int reached = 0, unreachable = 0, over_goals = 0;
  for (std::uint32_t seed = 0; seed < 40; ++seed) {
    TorsoSearchParams p = go2();
    p.local_search_radius = seed % 2 == 0 ? 0.0 : 1.5;
    p.node_spacing = seed % 3 == 0 ? 0.0 : 0.15;
    p.yaw_weight = seed % 4 == 0 ? 0.3 : 1.0;
    const auto regions = random_regions(seed, 24 + static_cast<int>(seed % 20));
    const msg::PoseData start = scenes::pose_xy_yaw(0.0, 0.0, 0.3, 0.1 * seed - 2.0);
    msg::GoalCommand goal;
    goal.active = true;
    goal.x = 2.0;
    goal.y = 0.2;
    goal.yaw = 0.5 * seed;
    TorsoSearch s(p);
    msg::TorsoPath path;
    s.plan(*regions, start, goal, path);
    const Oracle o(*regions, p, start, goal);
    if (std::isfinite(o.cost)) {
      ++reached;
      ASSERT_TRUE(s.stats().status == TorsoSearchStatus::kReachedGoal ||
                  s.stats().status == TorsoSearchStatus::kLocalGoal)
          << "seed " << seed << ": " << to_string(s.stats().status);
      EXPECT_NEAR(s.stats().path_cost, o.cost, 1e-9) << "seed " << seed;
      // q_LG: the goal node, or over the goal itself where the goal lies on the goal node's region.
      const bool over_goal = path.reached_goal && std::hypot(path.local_goal.translation[0] - goal.x,
                                                             path.local_goal.translation[1] - goal.y) < 1e-9;
      over_goals += over_goal ? 1 : 0;
      if (!over_goal) {
        EXPECT_LT((pos_of(path.local_goal) - o.nodes[o.goal].p).norm(), 1e-9) << "seed " << seed;
      }
      // The returned poses realise that cost (flat regions: the pose yaw is the node yaw).
      double c = 0;
      for (std::uint32_t i = 1; i < path.count; ++i) {
        const Eigen::Vector3d at = i + 1 == path.count ? o.nodes[o.goal].p : pos_of(path.poses[i]);
        c += (at - pos_of(path.poses[i - 1])).norm() + p.yaw_weight * std::abs(wrap(yaw_of(path.poses[i]) - yaw_of(path.poses[i - 1])));
      }
      EXPECT_NEAR(c, o.cost, 1e-6) << "seed " << seed;
    } else {
      ++unreachable;
      EXPECT_TRUE(s.stats().status == TorsoSearchStatus::kGoalUnreachable ||
                  s.stats().status == TorsoSearchStatus::kNoNodes)
          << "seed " << seed << ": " << to_string(s.stats().status);
      EXPECT_FALSE(path.reached_goal);
    }
  }
  std::printf("torso oracle: %d reached (%d ending over the goal), %d unreachable\n", reached, over_goals, unreachable);
  EXPECT_GE(reached, 15);
  EXPECT_GE(unreachable, 2);
}

// ----------------------------------------------------------------------------- behaviour

void expect_edges_within_limits(const msg::TorsoPath& path, const TorsoSearchParams& p) {
  for (std::uint32_t i = 1; i < path.count; ++i) {
    EXPECT_LE((pos_of(path.poses[i]) - pos_of(path.poses[i - 1])).norm(), p.max_edge_distance + 1e-9) << i;
    EXPECT_LE(std::abs(wrap(yaw_of(path.poses[i]) - yaw_of(path.poses[i - 1]))), p.max_yaw_difference + 1e-6) << i;
  }
}

TEST(TorsoSearch, FlatGroundPathIsStraightAndEndsInsideTheLocalRadius) {
  const auto sc = scenes::flat_ground();
  const TorsoSearchParams p = go2();
  TorsoSearch s(p);
  msg::TorsoPath path;
  s.plan(sc->regions, sc->start_torso, sc->goal, path);
  ASSERT_TRUE(path.valid);
  EXPECT_EQ(s.stats().status, TorsoSearchStatus::kLocalGoal);  // the goal lies 1.8 m away
  EXPECT_FALSE(path.reached_goal);
  EXPECT_EQ(path.poses[0].translation, sc->start_torso.translation);
  const Eigen::Vector3d lg = pos_of(path.local_goal);
  EXPECT_LE(lg.head<2>().norm(), p.local_search_radius + 1e-9);
  EXPECT_GT(lg.x(), 1.0);
  EXPECT_NEAR(lg.z(), p.nominal_torso_height, 1e-9);
  for (std::uint32_t i = 1; i < path.count; ++i) {
    EXPECT_LT(std::abs(path.poses[i].translation[1]), 0.15);
    EXPECT_LT(std::abs(yaw_of(path.poses[i])), 1e-9);
    EXPECT_GT(path.poses[i].translation[0], path.poses[i - 1].translation[0]);
  }
  expect_edges_within_limits(path, p);

  // Every region in range: the goal itself.
  TorsoSearchParams all = p;
  all.local_search_radius = 0;
  TorsoSearch s2(all);
  s2.plan(sc->regions, sc->start_torso, sc->goal, path);
  EXPECT_EQ(s2.stats().status, TorsoSearchStatus::kReachedGoal);
  EXPECT_TRUE(path.reached_goal);
  EXPECT_LT(std::hypot(path.local_goal.translation[0] - sc->goal.x, path.local_goal.translation[1] - sc->goal.y),
            sc->goal.radius);
}

// The goal node stands for its regions by one centroid, near the goal but not at it: the path
// ends over the goal, on the plane of the goal node's torso, whether or not a region under the
// goal was seen (the robot stood 0.33 m from a rubble goal, every plan 'reached').
TEST(TorsoSearch, EndsOverTheGoalNotOverTheGoalNodesCentroid) {
  const TorsoSearchParams p = go2();
  for (const double size : {0.5, 0.3}) {
    auto r = std::make_unique<msg::PlanarRegions>();
    scenes::add_rect(*r, 0.0, 0.0, 0.0, 0.0, 0.3, 0.3);      // under the start
    scenes::add_rect(*r, 0.35, 0.0, 0.02, 0.0, size, size);  // the goal platform: x 0.1..0.6 or 0.2..0.5
    msg::GoalCommand goal;
    goal.active = true;
    goal.x = 0.55;
    goal.y = 0.1;
    goal.radius = 0.25;  // the platform's centroid is 0.224 m from the goal
    TorsoSearch s(p);
    msg::TorsoPath path;
    s.plan(*r, scenes::pose_xy_yaw(0.0, 0.0, p.nominal_torso_height, 0.0), goal, path);
    ASSERT_EQ(s.stats().status, TorsoSearchStatus::kReachedGoal) << size;
    ASSERT_TRUE(path.reached_goal);
    const Eigen::Vector3d lg = pos_of(path.local_goal);
    EXPECT_NEAR(lg.x(), 0.55, 1e-9);
    EXPECT_NEAR(lg.y(), 0.1, 1e-9);
    EXPECT_NEAR(lg.z(), 0.02 + p.nominal_torso_height, 1e-9);
    EXPECT_EQ(path.poses[path.count - 1].translation, path.local_goal.translation);
  }
  // Beyond the radius but one edge (0.40 m) from the nearest node: reached, over the goal; two
  // edges away: not reached, q_LG stays on the node.
  auto r = std::make_unique<msg::PlanarRegions>();
  scenes::add_rect(*r, 0.0, 0.0, 0.0, 0.0, 0.3, 0.3);
  scenes::add_rect(*r, 0.35, 0.0, 0.02, 0.0, 0.3, 0.3);
  for (const double x : {0.70, 0.80}) {
    msg::GoalCommand far;
    far.active = true;
    far.x = x;
    TorsoSearch s(p);
    msg::TorsoPath path;
    s.plan(*r, scenes::pose_xy_yaw(0.0, 0.0, p.nominal_torso_height, 0.0), far, path);
    EXPECT_EQ(path.reached_goal, x < 0.75) << x;
    EXPECT_NEAR(path.local_goal.translation[0], x < 0.75 ? x : 0.35, 1e-9) << x;
  }
}

TEST(TorsoSearch, NoNodeWhereItsNominalStanceHangsOverThePit) {
  // ANYmal C's nominal stance (0.79 x 0.60 m) on a 0.9 m wide platform with a 0.25 m ledge along
  // its left side (y 0.45..0.7), the goal ahead and a little left: the ledge's nodes are nearer
  // the goal, but their outer feet would stand 0.175 m beyond the ledge, over nothing.
  TorsoSearchParams p = TorsoSearchParams::load(scenes::planning_config_path(), "anymal_c");
  p.max_time_ms = 0;
  ASSERT_GT(p.stance_fit_radius, 0.0);
  ASSERT_NEAR(p.stance_half_width, 0.30, 1e-9);
  auto r = std::make_unique<msg::PlanarRegions>();
  // The ledge first: merging keeps the first region of a cluster (the platform's row at y 0.3
  // lies within the node spacing of it), as the perceived ledge won on the ramped beam.
  for (double x = 0.0; x <= 1.5 + 1e-9; x += 0.3) scenes::add_rect(*r, x, 0.575, 0.0, 0.0, 0.3, 0.25);
  scenes::add_tiles(*r, 0.0, 1.5, -0.3, 0.3, 0.0, 0.3);  // the platform: x -0.15..1.65, y -0.45..0.45
  msg::GoalCommand goal;
  goal.active = true;
  goal.x = 5.0;
  goal.y = 0.7;
  goal.radius = 0.25;
  const msg::PoseData start = scenes::pose_xy_yaw(0.0, 0.0, p.nominal_torso_height, 0.0);
  for (const double radius : {0.0, p.stance_fit_radius}) {
    TorsoSearchParams q = p;
    q.stance_fit_radius = radius;
    TorsoSearch s(q);
    msg::TorsoPath path;
    s.plan(*r, start, goal, path);
    ASSERT_TRUE(path.valid) << radius;
    const double y = pos_of(path.local_goal).y();
    if (radius == 0.0) {
      EXPECT_NEAR(y, 0.575, 1e-9);  // the paper's search heads for the ledge
      EXPECT_EQ(s.stats().unfit, 0u);
    } else {
      EXPECT_LT(y, 0.3 + 1e-9);     // the stance fits only over the platform
      EXPECT_GT(s.stats().unfit, 0u);
    }
  }
  // Nothing fits anywhere (a view of stones too small for any stance): the test stands aside.
  auto stones = std::make_unique<msg::PlanarRegions>();
  scenes::add_rect(*stones, 0.4, 0.0, 0.0, 0.0, 0.1, 0.1);
  scenes::add_rect(*stones, 0.8, 0.0, 0.0, 0.0, 0.1, 0.1);
  TorsoSearch s(p);
  msg::TorsoPath path;
  s.plan(*stones, start, goal, path);
  EXPECT_TRUE(path.valid);
  EXPECT_EQ(s.stats().unfit, 0u);
}

TEST(TorsoSearch, TurnsInStepsTowardAGoalYaw) {
  const auto sc = scenes::flat_ground();
  TorsoSearchParams p = go2();
  p.local_search_radius = 0;
  TorsoSearch s(p);
  msg::GoalCommand goal = sc->goal;
  goal.x = 0.8;
  goal.yaw = kPi / 2;
  msg::TorsoPath path;
  s.plan(sc->regions, sc->start_torso, goal, path);
  ASSERT_EQ(s.stats().status, TorsoSearchStatus::kReachedGoal);
  EXPECT_NEAR(yaw_of(path.local_goal), kPi / 2, 1e-9);
  EXPECT_GE(path.count, 5u);  // 4 yaw steps of pi/8 at least
  expect_edges_within_limits(path, p);
}

TEST(TorsoSearch, GoalAcrossAGapIsUnreachable) {
  const auto sc = scenes::gap();
  TorsoSearchParams p = go2();
  p.local_search_radius = 0;
  TorsoSearch s(p);
  msg::TorsoPath path;
  s.plan(sc->regions, sc->start_torso, sc->goal, path);
  EXPECT_EQ(s.stats().status, TorsoSearchStatus::kGoalUnreachable);
  EXPECT_FALSE(path.reached_goal);
  EXPECT_NE(std::string(to_string(s.stats().status)).find("unreachable"), std::string::npos);
  for (std::uint32_t i = 0; i < path.count; ++i) EXPECT_LT(path.poses[i].translation[0], 0.5);
  // With a gap narrower than d_max_torso the torso search would bridge it: the limit matters.
  p.max_edge_distance = 0.8;
  TorsoSearch bridge(p);
  bridge.plan(sc->regions, sc->start_torso, sc->goal, path);
  EXPECT_EQ(bridge.stats().status, TorsoSearchStatus::kReachedGoal);
}

TEST(TorsoSearch, BudgetInactiveGoalAndNoRegions) {
  const auto sc = scenes::flat_ground();
  TorsoSearchParams p = go2();
  p.max_expansions = 3;
  TorsoSearch s(p);
  msg::TorsoPath path;
  s.plan(sc->regions, sc->start_torso, sc->goal, path);
  EXPECT_EQ(s.stats().status, TorsoSearchStatus::kBudgetExhausted);
  EXPECT_TRUE(path.valid);  // the best partial path
  EXPECT_GE(path.count, 2u);

  msg::GoalCommand off = sc->goal;
  off.active = false;
  s.plan(sc->regions, sc->start_torso, off, path);
  EXPECT_EQ(s.stats().status, TorsoSearchStatus::kNoGoal);
  EXPECT_FALSE(path.valid);

  auto empty = std::make_unique<msg::PlanarRegions>();
  s.plan(*empty, sc->start_torso, sc->goal, path);
  EXPECT_EQ(s.stats().status, TorsoSearchStatus::kNoNodes);
  EXPECT_FALSE(path.valid);

  // Non-steppable regions make no nodes.
  auto marked = std::make_unique<msg::PlanarRegions>(sc->regions);
  for (std::uint32_t i = 0; i < marked->count; ++i) marked->regions[i].label = msg::Steppability::kPassable;
  s.plan(*marked, sc->start_torso, sc->goal, path);
  EXPECT_EQ(s.stats().status, TorsoSearchStatus::kNoNodes);

  msg::BaseState state;
  state.valid = false;
  EXPECT_FALSE(s.step(sc->regions, state, sc->goal).valid);
  EXPECT_EQ(s.stats().status, TorsoSearchStatus::kInvalidState);
}

TEST(TorsoSearch, LongPathsAreTruncatedToTheMessage) {
  auto r = std::make_unique<msg::PlanarRegions>();
  for (int i = 0; i < 120; ++i) scenes::add_rect(*r, 0.1 * i, 0.0, 0.0, 0.0, 0.1, 0.1);
  TorsoSearchParams p = go2();
  p.local_search_radius = 0;
  p.node_spacing = 0;
  p.max_edge_distance = 0.12;
  TorsoSearch s(p);
  msg::GoalCommand goal;
  goal.active = true;
  goal.x = 11.9;
  msg::TorsoPath path;
  s.plan(*r, scenes::pose_xy_yaw(0.0, 0.0, 0.325, 0.0), goal, path);
  EXPECT_EQ(s.stats().status, TorsoSearchStatus::kReachedGoal);
  EXPECT_TRUE(s.stats().truncated);
  EXPECT_EQ(path.count, msg::kMaxTorsoPath);
  EXPECT_FALSE(path.reached_goal);  // q_LG is the last pose kept, not the goal
  EXPECT_LT(path.local_goal.translation[0], 7.0);
}

TEST(TorsoSearch, StepAndNoHeapAllocationPerPlan) {
  const auto flat = scenes::flat_ground();
  const auto stones = scenes::sparse_stones_300(1);
  const auto gap = scenes::gap();
  TorsoSearchParams p = go2();
  p.max_time_ms = 5.0;  // the clock path too
  p.stance_fit_radius = 0.1;  // and the stance-fit test
  TorsoSearch s(p);
  msg::BaseState state;
  state.valid = true;
  state.t_sample = 7;
  state.world_T_base = flat->start_torso;
  msg::TorsoPath path;
  testing::AllocationCounter c;
  const msg::TorsoPath& out = s.step(flat->regions, state, flat->goal);
  const bool valid = out.valid;
  const auto t = out.t_sample;
  s.plan(stones->regions, stones->start_torso, stones->goal, path);
  s.plan(gap->regions, gap->start_torso, gap->goal, path);
  EXPECT_EQ(c.count(), 0u);
  EXPECT_TRUE(valid);
  EXPECT_EQ(t, 7);
}

}  // namespace
}  // namespace quadpips::planning
