#include <benchmark/benchmark.h>

#include <memory>

#include "planning/torso_search/torso_search.hpp"
#include "tests/planning/scenes/scenes.hpp"

namespace quadpips::planning {
namespace {

// The measured loop: one plan per iteration from the scene's start torso to its goal.
void plan_repeatedly(benchmark::State& state, TorsoSearch& search, const scenes::Scene& sc, msg::TorsoPath& path) {
  for (auto _ : state) {
    search.plan(sc.regions, sc.start_torso, sc.goal, path);
    benchmark::DoNotOptimize(path.count);
  }
}

// config/planning.yaml, or "" with the benchmark skipped and told why.
std::string config_or_skip(benchmark::State& state) {
  std::string cfg = scenes::planning_config_path_or_source_tree();
  if (cfg.empty()) state.SkipWithError("config/planning.yaml not found (set QUADPIPS_SOURCE_DIR)");
  return cfg;
}

// The guiding torso A* over 300 stepping-stone regions (every region a node set: no local
// radius), 3.4 m to the goal; the configured Go2 parameters without the wall-clock budget.
void BM_TorsoSearch_300Regions(benchmark::State& state) {
  const std::string cfg = config_or_skip(state);
  if (cfg.empty()) return;
  const auto sc = scenes::sparse_stones_300(1);
  TorsoSearchParams p = TorsoSearchParams::load(cfg, "go2");
  p.max_time_ms = 0;
  p.local_search_radius = 0;
  TorsoSearch search(p);
  auto path = std::make_unique<msg::TorsoPath>();
  plan_repeatedly(state, search, *sc, *path);
  state.counters["regions"] = static_cast<double>(sc->regions.count);
  state.counters["node_sets"] = search.stats().regions_used;
  state.counters["nodes"] = search.stats().nodes;
  state.counters["expansions"] = search.stats().expansions;
  state.counters["reached"] = search.stats().status == TorsoSearchStatus::kReachedGoal ? 1 : 0;
  state.counters["poses"] = path->count;
}
BENCHMARK(BM_TorsoSearch_300Regions)->Unit(benchmark::kMicrosecond);

// Worst case: the goal node is an isolated region, so A* expands every node reachable from the
// start before it can say the goal is unreachable.
void BM_TorsoSearch_300Regions_Unreachable(benchmark::State& state) {
  const std::string cfg = config_or_skip(state);
  if (cfg.empty()) return;
  auto sc = scenes::sparse_stones_300(1);
  sc->regions.count = 299;  // replace one stone by an isolated one beyond the field
  scenes::add_rect(sc->regions, 6.0, 0.0, 0.0, 0.0, 0.12, 0.12);
  sc->goal.x = 6.0;
  TorsoSearchParams p = TorsoSearchParams::load(cfg, "go2");
  p.max_time_ms = 0;
  p.local_search_radius = 0;
  TorsoSearch search(p);
  auto path = std::make_unique<msg::TorsoPath>();
  plan_repeatedly(state, search, *sc, *path);
  state.counters["nodes"] = search.stats().nodes;
  state.counters["expansions"] = search.stats().expansions;
  state.counters["unreachable"] = search.stats().status == TorsoSearchStatus::kGoalUnreachable ? 1 : 0;
}
BENCHMARK(BM_TorsoSearch_300Regions_Unreachable)->Unit(benchmark::kMicrosecond);

// ANYmal C's parameters with the stance fit of the local goal (stance_fit_radius), on the same 300
// regions: every node's two side points are looked up in the support grid. `radius` 0 is the
// configured fit; otherwise that radius (1 cm: almost no node fits, the fallback's worst case,
// every node tested and the nearest of all taken).
void BM_TorsoSearch_300Regions_AnymalStanceFit(benchmark::State& state) {
  const std::string cfg = config_or_skip(state);
  if (cfg.empty()) return;
  const auto sc = scenes::sparse_stones_300(1);
  TorsoSearchParams p = TorsoSearchParams::load(cfg, "anymal_c");
  if (!(p.stance_fit_radius > 0.0)) {
    state.SkipWithError("anymal_c has no stance fit configured");
    return;
  }
  p.max_time_ms = 0;
  p.local_search_radius = 0;
  if (state.range(0) > 0) p.stance_fit_radius = 0.001 * static_cast<double>(state.range(0));
  TorsoSearch search(p);
  auto path = std::make_unique<msg::TorsoPath>();
  plan_repeatedly(state, search, *sc, *path);
  state.counters["nodes"] = search.stats().nodes;
  state.counters["unfit"] = search.stats().unfit;
  state.counters["expansions"] = search.stats().expansions;
  state.counters["poses"] = path->count;
}
BENCHMARK(BM_TorsoSearch_300Regions_AnymalStanceFit)->Arg(0)->Arg(10)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace quadpips::planning
