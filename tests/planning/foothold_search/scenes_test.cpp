// The torso and foothold searches together on the synthetic scenes of the issue: flat ground,
// stepping stones with a given feasible path, a gap too wide to cross, a winding beam, and the
// parallel beams of the paper's ANYmal C demonstration. Every plan is checked by the independent
// checker (plan_checker.hpp); views are written as PNGs into a temporary directory.
#include <gtest/gtest.h>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wsign-conversion"
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wdouble-promotion"
#pragma GCC diagnostic ignored "-Wshadow"
#include <opencv2/imgcodecs.hpp>
#pragma GCC diagnostic pop

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "common/math/se3.hpp"
#include "planning/foothold_search/foothold_search.hpp"
#include "planning/foothold_search/plan_view.hpp"
#include "planning/torso_search/torso_search.hpp"
#include "tests/planning/foothold_search/plan_checker.hpp"
#include "tests/planning/scenes/scenes.hpp"

namespace quadpips::planning {
namespace {

constexpr double kPi = std::numbers::pi;

double yaw_of(const msg::PoseData& p) {
  return math::yaw_of(math::Quat(p.rotation[0], p.rotation[1], p.rotation[2], p.rotation[3]));
}

std::filesystem::path view_dir() {
  const auto d = std::filesystem::temp_directory_path() / "quadpips_planning_views";
  std::filesystem::create_directories(d);
  return d;
}

// Receding-horizon walk, as the executive runs it: torso search from the current torso to the
// goal (q_LG), foothold search from the current stance to q_LG, every plan checked, the robot
// "executes" the whole plan, repeat.
struct Walk {
  std::vector<msg::Stance> stances;  // the start, then every planned stance in order
  std::vector<msg::FootholdPlan> plans;
  std::vector<FootholdOutcome> outcomes;
  msg::TorsoPath first_torso{};
  bool reached = false;
  std::string error;
};

Walk walk(const scenes::Scene& sc, const TorsoSearchParams& tp, const FootholdSearchParams& fp, int max_cycles) {
  Walk w;
  TorsoSearch torso(tp);
  FootholdSearch feet(fp);
  msg::Stance current = sc.start;
  msg::PoseData torso_pose = sc.start_torso;
  w.stances.push_back(current);
  for (int cycle = 0; cycle < max_cycles; ++cycle) {
    msg::TorsoPath path;
    torso.plan(sc.regions, torso_pose, sc.goal, path);
    if (cycle == 0) w.first_torso = path;
    if (!path.valid) {
      w.error = std::string("torso search: ") + to_string(torso.stats().status);
      return w;
    }
    FootholdRequest req;
    req.start = current;
    req.local_goal = path.local_goal;
    // Continue the gait where the last plan left it.
    if (!w.plans.empty() && w.plans.back().count >= 2 && !fp.acyclic) {
      const auto& last = w.plans.back();
      const auto cyc = swing_cycle(fp.gait, false);
      unsigned m = 0;
      for (std::size_t leg = 0; leg < 4; ++leg) {
        if (last.stances[last.count - 1].region[leg] != last.stances[last.count - 2].region[leg]) m |= 1u << leg;
      }
      for (std::uint8_t i = 0; i < cyc.count; ++i) {
        if (cyc.sets[i] == m) req.first_phase = (i + 1) % cyc.count;
      }
    }
    msg::FootholdPlan plan;
    feet.plan(sc.regions, req, plan);
    w.outcomes.push_back(feet.stats().outcome);
    const check::Report rep = check::check_plan(sc.regions, fp, req, plan);
    if (!rep.error.empty()) {
      w.error = "cycle " + std::to_string(cycle) + ": " + rep.error;
      return w;
    }
    w.plans.push_back(plan);
    for (std::uint32_t k = 1; k < plan.count; ++k) w.stances.push_back(plan.stances[k]);
    if (plan.count < 2) {
      w.error = std::string("no progress: ") + describe(feet.stats().outcome);
      return w;
    }
    current = plan.stances[plan.count - 1];
    torso_pose = current.torso;
    const double dx = torso_pose.translation[0] - sc.goal.x, dy = torso_pose.translation[1] - sc.goal.y;
    if (std::hypot(dx, dy) <= sc.goal.radius) {
      w.reached = true;
      return w;
    }
  }
  w.error = "goal not reached in the cycles allowed";
  return w;
}

std::string write_view(const scenes::Scene& sc, const msg::TorsoPath* t, const msg::FootholdPlan* p,
                       const FootholdSearchParams& fp, const std::string& suffix = "") {
  PlanViewStyle st;
  st.hip = fp.hip;
  st.title = sc.name + suffix;
  const auto file = view_dir() / (sc.name + suffix + ".png");
  const std::string err = write_plan_view(file.string(), sc.regions, t, p, st);
  EXPECT_EQ(err, "");
  std::printf("view: %s\n", file.c_str());
  return file.string();
}

struct Params {
  TorsoSearchParams torso;
  FootholdSearchParams feet;
};
// The configured parameters, without the wall clock (tests must not depend on machine speed).
// The configured planners with a generous search budget: these scenes test what the planner can
// find, not what it finds in one 50 ms release (the loop re-plans and walks on partial plans).
Params params_for(const std::string& robot) {
  const std::string cfg = scenes::planning_config_path();
  Params p{TorsoSearchParams::load(cfg, robot), FootholdSearchParams::load(cfg, robot)};
  p.torso.max_time_ms = 0;
  p.feet.max_time_ms = 0;
  p.feet.max_expansions = 100000;
  p.feet.max_nodes = 400000;
  return p;
}

bool on_region(const msg::PlanarRegions& r, std::uint32_t id) { return scenes::region_index(r, id) >= 0; }

// Views of a walk: one PNG per plan (the torso path of the first), file names returned.
std::vector<std::string> write_walk_views(const scenes::Scene& sc, const Walk& w, const FootholdSearchParams& fp) {
  std::vector<std::string> files;
  for (std::size_t i = 0; i < w.plans.size(); ++i) {
    files.push_back(write_view(sc, i == 0 ? &w.first_torso : nullptr, &w.plans[i], fp, "_plan" + std::to_string(i)));
  }
  return files;
}

void print_walk(const Walk& w) {
  std::printf("walk: reached %d, %zu stances, %zu plans:", w.reached ? 1 : 0, w.stances.size(), w.plans.size());
  for (std::size_t i = 0; i < w.plans.size(); ++i) {
    std::printf(" [%u stances: %s]", w.plans[i].count, describe(w.outcomes[i]));
  }
  std::printf("\n");
}

TEST(PlanningScenes, FlatGroundWalksStraightToTheGoal) {
  const auto sc = scenes::flat_ground();
  const Params p = params_for(sc->robot);
  const Walk w = walk(*sc, p.torso, p.feet, 6);
  print_walk(w);
  ASSERT_TRUE(w.reached) << w.error;
  EXPECT_LE(w.plans.size(), 4u);
  for (std::size_t k = 1; k < w.stances.size(); ++k) {
    const msg::Stance& s = w.stances[k];
    EXPECT_LT(std::abs(s.torso.translation[1]), 0.2) << "stance " << k;
    EXPECT_LT(std::abs(yaw_of(s.torso)), 0.35) << "stance " << k;
    // Monotone progress along the straight line, give or take a stance's sway.
    EXPECT_GT(s.torso.translation[0], w.stances[k - 1].torso.translation[0] - 0.03) << "stance " << k;
  }
  write_walk_views(*sc, w, p.feet);
}

TEST(PlanningScenes, SteppingStonesGivenPathIsFeasibleAndAStarDoesNoWorse) {
  const auto sc = scenes::stepping_stones(7);
  Params p = params_for(sc->robot);
  const msg::PoseData goal = scenes::pose_xy_yaw(sc->goal.x, sc->goal.y, p.feet.nominal_torso_height, 0.0);
  // The scene's own path satisfies every constraint (so the scene is what it claims).
  const check::Report given = check::check_sequence(sc->regions, p.feet, goal, sc->given_path);
  ASSERT_EQ(given.error, "");
  ASSERT_LE(given.goal_distance, p.feet.goal_tolerance) << "the given path must reach the goal";

  // Optimal A* (weight 1), unbounded, straight to the goal: reached, valid, no costlier.
  p.feet.heuristic_weight = 1.0;
  p.feet.max_expansions = 1000000;
  p.feet.max_nodes = 300000;
  FootholdSearch feet(p.feet);
  FootholdRequest req;
  req.start = sc->start;
  req.local_goal = goal;
  msg::FootholdPlan plan;
  feet.plan(sc->regions, req, plan);
  ASSERT_EQ(plan.status, msg::PlanStatus::kReachedGoal) << describe(feet.stats().outcome);
  const check::Report rep = check::check_plan(sc->regions, p.feet, req, plan);
  ASSERT_EQ(rep.error, "");
  EXPECT_NEAR(rep.cost, feet.stats().plan_cost, 1e-9);
  EXPECT_LE(rep.cost, given.cost + 1e-9);
  std::printf("stones: A* cost %.4f (%u stances, %u expansions), given path %.4f\n", rep.cost, plan.count,
              feet.stats().expansions, given.cost);
  write_view(*sc, nullptr, &plan, p.feet, "_optimal");

  // And the receding-horizon walk with the configured planners gets there too.
  const Walk w = walk(*sc, params_for(sc->robot).torso, params_for(sc->robot).feet, 8);
  print_walk(w);
  EXPECT_TRUE(w.reached) << w.error;
  write_walk_views(*sc, w, p.feet);
}

TEST(PlanningScenes, GapTooWideToCrossGivesNoPlanAndSaysSo) {
  const auto sc = scenes::gap();
  Params p = params_for(sc->robot);
  // Torso search over every region: the goal node lies across the gap and cannot be reached.
  TorsoSearchParams tp = p.torso;
  tp.local_search_radius = 0;
  TorsoSearch torso(tp);
  msg::TorsoPath path;
  torso.plan(sc->regions, sc->start_torso, sc->goal, path);
  EXPECT_EQ(torso.stats().status, TorsoSearchStatus::kGoalUnreachable) << to_string(torso.stats().status);
  EXPECT_FALSE(path.reached_goal);
  for (std::uint32_t i = 0; i < path.count; ++i) {
    EXPECT_LT(path.poses[i].translation[0], 0.5);
  }

  // Foothold search asked to cross: the reachable graph is exhausted, the plan says so.
  p.feet.max_expansions = 1000000;
  p.feet.max_nodes = 400000;
  FootholdSearch feet(p.feet);
  FootholdRequest req;
  req.start = sc->start;
  req.local_goal = scenes::pose_xy_yaw(sc->goal.x, sc->goal.y, p.feet.nominal_torso_height, 0.0);
  msg::FootholdPlan plan;
  feet.plan(sc->regions, req, plan);
  EXPECT_EQ(plan.status, msg::PlanStatus::kNoPlan);
  EXPECT_EQ(feet.stats().outcome, FootholdOutcome::kExhausted);
  EXPECT_NE(std::string(describe(feet.stats().outcome)).find("out of reach"), std::string::npos);
  std::printf("gap: %s (%u expansions, %u families)\n", describe(feet.stats().outcome), feet.stats().expansions,
              feet.stats().nodes);
  const check::Report rep = check::check_plan(sc->regions, p.feet, req, plan);
  EXPECT_EQ(rep.error, "");
  for (std::uint32_t k = 0; k < plan.count; ++k) {
    for (const auto& f : plan.stances[k].foot) {
      EXPECT_LT(f[0], 0.5);
    }
  }
  write_view(*sc, &path, &plan, p.feet, "_no_plan");

  // The configured walk goes to the edge and stops there.
  const Walk w = walk(*sc, params_for(sc->robot).torso, params_for(sc->robot).feet, 8);
  print_walk(w);
  EXPECT_FALSE(w.reached);
  for (const auto& s : w.stances) {
    for (const auto& f : s.foot) {
      EXPECT_LT(f[0], 0.5);
    }
  }
}

TEST(PlanningScenes, WindingBeamPlanFollowsTheBeamNotTheStraightLine) {
  const auto sc = scenes::winding_beam();
  const Params p = params_for(sc->robot);
  auto dist_to_centreline = [&](double x, double y) {
    double best = 1e9;
    for (std::size_t i = 0; i + 1 < sc->centreline.size(); ++i) {
      const auto& a = sc->centreline[i];
      const auto& b = sc->centreline[i + 1];
      const double dx = b[0] - a[0], dy = b[1] - a[1];
      const double t = std::clamp(((x - a[0]) * dx + (y - a[1]) * dy) / (dx * dx + dy * dy), 0.0, 1.0);
      best = std::min(best, std::hypot(x - a[0] - t * dx, y - a[1] - t * dy));
    }
    return best;
  };
  const double beam_start = sc->centreline.front()[0] + 0.2, beam_end = sc->centreline.back()[0] - 0.2;
  const std::uint32_t stone_a = sc->regions.regions[sc->regions.count - 2].id;
  const std::uint32_t stone_b = sc->regions.regions[sc->regions.count - 1].id;

  // The whole guiding torso path (no local radius) runs along the beam.
  TorsoSearchParams tp = p.torso;
  tp.local_search_radius = 0;
  TorsoSearch torso(tp);
  msg::TorsoPath path;
  torso.plan(sc->regions, sc->start_torso, sc->goal, path);
  ASSERT_EQ(torso.stats().status, TorsoSearchStatus::kReachedGoal) << to_string(torso.stats().status);
  double max_y = 0;
  for (std::uint32_t i = 0; i < path.count; ++i) {
    const double x = path.poses[i].translation[0], y = path.poses[i].translation[1];
    max_y = std::max(max_y, y);
    if (x > beam_start && x < beam_end) {
      EXPECT_LT(dist_to_centreline(x, y), 0.25) << "torso pose " << i;
    }
  }
  EXPECT_GT(max_y, 0.5);

  const Walk w = walk(*sc, p.torso, p.feet, 10);
  print_walk(w);
  ASSERT_TRUE(w.reached) << w.error;
  max_y = 0;
  for (std::size_t k = 0; k < w.stances.size(); ++k) {
    const msg::Stance& s = w.stances[k];
    const double x = s.torso.translation[0], y = s.torso.translation[1];
    max_y = std::max(max_y, y);
    if (x > beam_start && x < beam_end) {
      EXPECT_LT(dist_to_centreline(x, y), 0.2) << "stance " << k;
    }
    for (std::size_t leg = 0; leg < 4; ++leg) {
      EXPECT_TRUE(on_region(sc->regions, s.region[leg]));
      EXPECT_NE(s.region[leg], stone_a);
      EXPECT_NE(s.region[leg], stone_b);
    }
  }
  EXPECT_GT(max_y, 0.6) << "the plan must follow the beam's bulge";
  write_view(*sc, &path, nullptr, p.feet, "_torso_path");
  write_walk_views(*sc, w, p.feet);
}

TEST(PlanningScenes, ParallelBeamsTurnAnymalSidewaysAndStrafe) {
  const auto sc = scenes::parallel_beams();
  const Params p = params_for(sc->robot);
  // Why it must turn: facing along the beams the stance is 0.85 m wide, which the ideal stance
  // rejects; turned sideways the same feet make a 0.85 m long stance, which it accepts.
  auto beam_tile = [&](double x, double y) {
    int best = -1;
    double bd = 1e9;
    for (std::uint32_t i = 0; i < sc->regions.count; ++i) {
      const auto& t = sc->regions.regions[i].world_T_region.translation;
      const double d = std::hypot(t[0] - x, t[1] - y);
      if (d < bd) {
        bd = d;
        best = static_cast<int>(i);
      }
    }
    return sc->regions.regions[static_cast<std::size_t>(best)];
  };
  auto stance_of = [&](std::array<std::array<double, 2>, 4> xy) {
    msg::Stance s;
    for (std::size_t leg = 0; leg < 4; ++leg) {
      const auto& r = beam_tile(xy[leg][0], xy[leg][1]);
      s.in_contact[leg] = true;
      s.foot[leg] = r.world_T_region.translation;
      s.region[leg] = r.id;
    }
    return s;
  };
  const msg::Stance forward = stance_of({{{1.35, 0.425}, {1.35, -0.425}, {0.45, 0.425}, {0.45, -0.425}}});
  const msg::Stance sideways = stance_of({{{1.25, -0.425}, {0.65, -0.425}, {1.25, 0.425}, {0.65, 0.425}}});
  check::Torso t;
  ASSERT_TRUE(check::nominal_torso(sc->regions, forward, p.feet, t));
  EXPECT_FALSE(check::stable(p.feet, forward, t));
  ASSERT_TRUE(check::nominal_torso(sc->regions, sideways, p.feet, t));
  EXPECT_TRUE(check::stable(p.feet, sideways, t));

  const Walk w = walk(*sc, p.torso, p.feet, 8);
  print_walk(w);
  write_walk_views(*sc, w, p.feet);  // before the checks: a failing walk is the one to look at
  ASSERT_TRUE(w.reached) << w.error;
  auto on_beam = [&](const msg::Stance& s) {
    for (const auto& f : s.foot) {
      if (f[0] < 0.0 || f[0] > 2.0 || std::abs(std::abs(f[1]) - 0.425) > 1e-9) return false;
    }
    return true;
  };
  std::vector<const msg::Stance*> beam;
  for (const auto& s : w.stances) {
    if (on_beam(s)) beam.push_back(&s);
  }
  ASSERT_GE(beam.size(), 6u) << "the walk must cross on the beams";
  for (const msg::Stance* s : beam) {
    EXPECT_LT(std::abs(std::cos(yaw_of(s->torso))), 0.35) << "sideways on the beams";
  }
  const double dx = beam.back()->torso.translation[0] - beam.front()->torso.translation[0];
  EXPECT_GT(dx, 0.75) << "strafes along the beams";
  for (const auto& s : w.stances) {
    if (s.torso.translation[0] > 0.5 && s.torso.translation[0] < 1.5) {
      EXPECT_LT(std::abs(std::cos(yaw_of(s.torso))), 0.55) << "turned (at least 57 deg) over the beams";
    }
  }
}

TEST(PlanningScenes, ViewIsAPngWithEveryLegColour) {
  const auto sc = scenes::flat_ground();
  const Params p = params_for(sc->robot);
  const Walk w = walk(*sc, p.torso, p.feet, 2);
  ASSERT_FALSE(w.plans.empty());
  const std::string file = write_view(*sc, &w.first_torso, &w.plans[0], p.feet, "_colours");
  const cv::Mat img = cv::imread(file, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  EXPECT_GT(img.cols, 300);
  EXPECT_GT(img.rows, 100);
  for (std::size_t leg = 0; leg < 4; ++leg) {
    const auto c = leg_colour(leg);
    int n = 0;
    for (int y = 0; y < img.rows; ++y) {
      for (int x = 0; x < img.cols; ++x) {
        const auto& px = img.at<cv::Vec3b>(y, x);
        if (px[0] == c[0] && px[1] == c[1] && px[2] == c[2]) ++n;
      }
    }
    EXPECT_GT(n, 20) << "leg " << leg;
  }
  // Bad path: a clear error, no exception.
  EXPECT_NE(write_plan_view("/nonexistent_dir/x.png", sc->regions, nullptr, nullptr), "");
}

}  // namespace
}  // namespace quadpips::planning
