#include "executive/schedulability.hpp"

#include <algorithm>
#include <cstdio>
#include <map>
#include <stdexcept>

namespace quadpips::exec {

namespace {

TimeNs ceil_div(TimeNs a, TimeNs b) { return (a + b - 1) / b; }

// Joseph-Pandya on one core: groups[0..k) have higher priority.
TimeNs response_one_core(const std::vector<GroupTiming>& g, std::size_t k) {
  const TimeNs c = g[k].execution_ns, d = g[k].period_ns;
  TimeNs r = c;
  for (;;) {
    TimeNs next = c;
    for (std::size_t j = 0; j < k; ++j) next += ceil_div(std::max<TimeNs>(r, 1), g[j].period_ns) * g[j].execution_ns;
    if (next == r || next > d) return next;
    r = next;
  }
}

// Bertogna-Cirinei on m cores (global fixed priority), with the higher groups' bounds known.
TimeNs response_global(const std::vector<GroupTiming>& g, std::size_t k, std::uint32_t m) {
  const TimeNs c = g[k].execution_ns, d = g[k].period_ns;
  TimeNs r = c;
  for (;;) {
    TimeNs interference = 0;
    for (std::size_t j = 0; j < k; ++j) {
      const TimeNs cj = g[j].execution_ns, tj = g[j].period_ns, rj = g[j].response_ns;
      const TimeNs n = (r + rj - cj) / tj;
      const TimeNs w = n * cj + std::min(cj, r + rj - cj - n * tj);
      interference += std::min(w, r - c + 1);
    }
    const TimeNs next = c + interference / static_cast<TimeNs>(m);
    if (next == r || next > d) return next;
    r = next;
  }
}

}  // namespace

Schedulability analyse(std::span<const TaskSpec> table, std::span<const TimeNs> execution_ns, TimeNs tick_ns,
                       std::uint32_t cores) {
  if (cores == 0) throw std::invalid_argument("schedulability: cores must be at least 1");
  if (table.size() != execution_ns.size()) throw std::invalid_argument("schedulability: one execution time per table row");
  std::map<std::uint32_t, GroupTiming> by_period;  // ascending period: rate-monotonic priority order
  for (std::size_t i = 0; i < table.size(); ++i) {
    GroupTiming& g = by_period[table[i].period_ticks];
    g.period_ticks = table[i].period_ticks;
    g.period_ns = static_cast<TimeNs>(table[i].period_ticks) * tick_ns;
    g.execution_ns += std::max<TimeNs>(execution_ns[i], 0);
    g.tasks.emplace_back(table[i].name);
  }
  Schedulability s;
  s.cores = cores;
  s.exact = cores == 1;
  s.schedulable = true;
  for (auto& [period, g] : by_period) s.groups.push_back(g);
  double least_slack = 2.0;  // slack ratios lie in [0, 1]; a miss counts -1
  for (std::size_t k = 0; k < s.groups.size(); ++k) {
    GroupTiming& g = s.groups[k];
    g.utilisation = static_cast<double>(g.execution_ns) / static_cast<double>(g.period_ns);
    s.utilisation += g.utilisation;
    if (g.execution_ns > g.period_ns) {
      g.response_ns = g.execution_ns;
    } else {
      g.response_ns = cores == 1 ? response_one_core(s.groups, k) : response_global(s.groups, k, cores);
    }
    g.meets_deadline = g.response_ns <= g.period_ns;
    if (!g.meets_deadline) {
      s.schedulable = false;
      // A later group's bound uses this one's R: with R past the deadline it is no bound at all.
      g.response_ns = std::max(g.response_ns, g.period_ns + 1);
    }
    // The bottleneck: the first group to miss (every lower one waits on it), else the one of
    // least slack ratio.
    const double slack = g.meets_deadline ? static_cast<double>(g.period_ns - g.response_ns) / static_cast<double>(g.period_ns) : -1.0;
    if (slack < least_slack) {
      least_slack = slack;
      s.bottleneck = k;
    }
  }
  return s;
}

std::string Schedulability::format() const {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line, "response-time analysis: %u core(s), %s, fixed priority per rate group, deadline = period\n", cores,
                exact ? "exact (one core)" : "sufficient (global, Bertogna-Cirinei)");
  out += line;
  std::snprintf(line, sizeof line, "%-8s %10s %10s %10s %8s %8s  %s\n", "period", "C_ms", "R_ms", "slack_ms", "util%", "verdict", "tasks");
  out += line;
  for (std::size_t k = 0; k < groups.size(); ++k) {
    const GroupTiming& g = groups[k];
    std::string names;
    for (const auto& t : g.tasks) names += (names.empty() ? "" : ", ") + t;
    const bool missed = !g.meets_deadline;
    char r[32] = "> D", slack[32] = "-";
    if (!missed) {
      std::snprintf(r, sizeof r, "%.3f", static_cast<double>(g.response_ns) * 1e-6);
      std::snprintf(slack, sizeof slack, "%.3f", static_cast<double>(g.period_ns - g.response_ns) * 1e-6);
    }
    std::snprintf(line, sizeof line, "%6ums %10.3f %10s %10s %8.2f %8s  %s%s\n", g.period_ticks, static_cast<double>(g.execution_ns) * 1e-6, r,
                  slack, g.utilisation * 100.0, missed ? "MISS" : "ok", names.c_str(), k == bottleneck ? "  <- bottleneck" : "");
    out += line;
  }
  const double left = static_cast<double>(cores) - utilisation;
  char room[64];
  if (left >= 0) {
    std::snprintf(room, sizeof room, "%.1f%% of a core left", left * 100.0);
  } else {
    std::snprintf(room, sizeof room, "%.1f%% of a core too much", -left * 100.0);
  }
  std::snprintf(line, sizeof line, "%s: utilisation %.1f%% on %u core(s), %s\n",
                schedulable ? "every deadline is met" : (exact ? "a deadline is missed" : "a deadline may be missed (the test is sufficient only)"),
                utilisation * 100.0, cores, room);
  out += line;
  return out;
}

}  // namespace quadpips::exec
