// quadpips timing: verify the task table's budgets on recorded executive statistics (the JSON a
// run writes), and whether the rate groups meet their deadlines on the given cores with the
// measured execution times (executive/schedulability.hpp); or print the task table and the same
// analysis at the budgets. Exit 0 when every bound task kept its budget at p99, its overrun and
// slip rates are within limits and every deadline is met, 1 otherwise.
#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "cli/commands.hpp"
#include "executive/schedulability.hpp"
#include "executive/task_table.hpp"

namespace quadpips::cli {

namespace {
std::uint32_t default_cores() { return std::max(1u, std::thread::hardware_concurrency()); }

void print_table(std::uint32_t cores) {
  std::printf("%-18s %6s %4s %10s  %s\n", "task", "period", "prio", "budget_ms", "inputs -> outputs");
  for (const auto& t : exec::stack_task_table()) {
    std::printf("%-18s %4ums %4u %10.3f  %s -> %s\n", std::string(t.name).c_str(), t.period_ticks, t.priority,
                static_cast<double>(t.budget_ns) * 1e-6, std::string(t.inputs).c_str(),
                std::string(t.outputs).c_str());
  }
  std::vector<TimeNs> budgets;
  for (const auto& t : exec::stack_task_table()) budgets.push_back(t.budget_ns);
  std::printf("\nat the budgets:\n%s", exec::analyse(exec::stack_task_table(), budgets, kNsPerMs, cores).format().c_str());
}

int verify(const std::string& path, double max_overrun_rate, double max_slip_rate, std::uint32_t cores, bool use_p99) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);  // JSON is YAML
  } catch (const YAML::Exception& e) {
    std::fprintf(stderr, "quadpips timing: %s: cannot read timing report: %s\n", path.c_str(), e.what());
    return 1;
  }
  if (!root["tasks"] || !root["tasks"].IsSequence()) {
    std::fprintf(stderr, "quadpips timing: %s: expected a key 'tasks' with a list of task statistics\n", path.c_str());
    return 1;
  }
  int failures = 0;
  // The report's own rows (a binary built for the target may have another table).
  std::vector<std::string> names;
  std::vector<exec::TaskSpec> rows;
  std::vector<TimeNs> executions;
  names.reserve(root["tasks"].size());
  std::printf("%-18s %10s %9s %9s %9s %9s %9s %8s  %s\n", "task", "runs", "budget_ms", "mean_ms", "p99_ms", "max_ms",
              "overrun%", "slips", "verdict");
  for (const auto& t : root["tasks"]) {
    const std::string name = t["name"].as<std::string>();
    names.push_back(name);
    rows.push_back(exec::TaskSpec{names.back(), t["period_ticks"].as<std::uint32_t>(), static_cast<std::uint8_t>(t["priority"].as<unsigned>()),
                                  t["budget_ns"].as<TimeNs>(), "", ""});
    executions.push_back(t["bound"].as<bool>() ? t[use_p99 ? "p99_ns" : "max_ns"].as<TimeNs>() : 0);
    if (!t["bound"].as<bool>()) {
      std::printf("%-18s %10s %9s %9s %9s %9s %9s %8s  %s\n", name.c_str(), "-", "-", "-", "-", "-", "-", "-",
                  "not bound");
      continue;
    }
    const auto runs = t["executions"].as<double>();
    const auto budget = t["budget_ns"].as<double>();
    const auto p99 = t["p99_ns"].as<double>();
    const auto overrun_rate = runs > 0 ? t["overruns"].as<double>() / runs : 0.0;
    const auto slip_rate = runs > 0 ? t["slips"].as<double>() / (runs + t["slips"].as<double>()) : 0.0;
    const bool ok = runs > 0 && p99 <= budget && overrun_rate <= max_overrun_rate && slip_rate <= max_slip_rate;
    failures += ok ? 0 : 1;
    std::printf("%-18s %10.0f %9.3f %9.3f %9.3f %9.3f %9.3f %8.0f  %s\n", name.c_str(), runs, budget * 1e-6,
                t["mean_ns"].as<double>() * 1e-6, p99 * 1e-6, t["max_ns"].as<double>() * 1e-6, overrun_rate * 100,
                t["slips"].as<double>(), ok ? "ok" : (runs == 0 ? "FAIL (never ran)" : "FAIL"));
  }
  std::printf("%d task(s) over budget\n", failures);
  const auto tick = root["tick_ns"] ? root["tick_ns"].as<TimeNs>() : kNsPerMs;
  const exec::Schedulability rta = exec::analyse(rows, executions, tick, cores);
  std::printf("\nwith each task's %s execution time:\n%s", use_p99 ? "p99" : "longest", rta.format().c_str());
  return failures == 0 && rta.schedulable ? 0 : 1;
}
}  // namespace

void add_timing(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("timing", "Verify task budgets on a recorded timing report, or print the task table");
  auto report = std::make_shared<std::string>();
  auto table = std::make_shared<bool>(false);
  auto max_overrun = std::make_shared<double>(0.001);
  auto max_slip = std::make_shared<double>(0.0);
  cmd->add_option("report", *report, "timing JSON written by `quadpips run` (executive statistics)");
  cmd->add_flag("--table", *table, "print the task table (period, priority, budget, inputs, outputs)");
  cmd->add_option("--max-overrun-rate", *max_overrun, "allowed share of runs over budget")->capture_default_str();
  cmd->add_option("--max-slip-rate", *max_slip, "allowed share of missed releases")->capture_default_str();
  auto cores = std::make_shared<std::uint32_t>(default_cores());
  auto wcet = std::make_shared<std::string>("max");
  cmd->add_option("--cores", *cores, "cores the rate-group threads share (response-time analysis)")->capture_default_str()->check(CLI::Range(1u, 1024u));
  cmd->add_option("--wcet", *wcet, "execution time per task for the analysis: max (longest measured) or p99")
      ->capture_default_str()
      ->check(CLI::IsMember({"max", "p99"}));
  cmd->callback([=, &exit_code] {
    if (*table || report->empty()) {
      print_table(*cores);
      exit_code = 0;
      if (report->empty()) return;
    }
    exit_code = verify(*report, *max_overrun, *max_slip, *cores, *wcet == "p99");
  });
}

}  // namespace quadpips::cli
