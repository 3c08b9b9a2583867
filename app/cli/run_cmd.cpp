// quadpips run: start the stack on the configured HAL backend under the executive, then write
// and print its report (trial verdict where the backend judges one, task timing, counters).
#include <cstdio>
#include <stdexcept>
#include <string>

#include "cli/commands.hpp"
#include "cli/stack_config.hpp"
#include "common/config/config.hpp"
#include "stack/stack.hpp"

namespace quadpips::cli {

void add_run(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("run", "Run the onboard stack (simulated traversal or robot) and write its report");
  auto config = std::make_shared<std::string>("config/stack.yaml");
  auto duration = std::make_shared<double>(0.0);
  auto report_dir = std::make_shared<std::string>();
  auto expect = std::make_shared<std::string>();
  auto trace = std::make_shared<bool>(false);
  cmd->add_option("-c,--config", *config, "stack configuration YAML")->capture_default_str();
  cmd->add_option("--duration", *duration, "override executive.duration (s)");
  cmd->add_option("--report-dir", *report_dir, "override report_dir");
  cmd->add_flag("--trace", *trace, "write trace.csv with the report: per MPC update the base pose, the reference torso, contacts (as `trace: true`)");
  cmd->add_option("--expect", *expect, "exit 1 unless the trial outcome is this (success, timeout, ...)");
  auto ov = std::make_shared<StackOverrides>();
  cmd->add_option("--robot", ov->robot, "override robot: a name (config/robots/<name>.yaml beside the stack file) or a path");
  cmd->add_option("--world", ov->world, "override world: a name (worlds/<robot>/<name>.yaml beside the stack file) or a path");
  cmd->add_option("--method", ov->method, "override method: quadpips | smpc | emmpc (config/README.md)");
  cmd->add_option("--seed", ov->seed, "override seed (>= 0): sensor noise and start jitter")->check(CLI::NonNegativeNumber);
  cmd->callback([=, &exit_code] {
    StackConfig sc;
    try {
      sc = load_stack_config(*config, *ov);
    } catch (const quadpips::config::ConfigError& e) {
      std::fprintf(stderr, "quadpips run: %s\n", e.what());
      exit_code = 1;
      return;
    }
    if (*duration > 0) sc.duration_s = *duration;
    if (!report_dir->empty()) sc.report_dir = *report_dir;
    if (*trace) sc.trace = true;
    std::unique_ptr<app::Stack> stack;
    try {
      stack = std::make_unique<app::Stack>(sc);
    } catch (const quadpips::config::ConfigError& e) {
      std::fprintf(stderr, "quadpips run: %s\n", e.what());
      exit_code = 1;
      return;
    } catch (const std::runtime_error& e) {
      std::fprintf(stderr, "quadpips run: %s; nothing was run\n", e.what());
      exit_code = kNotBuilt;
      return;
    }
    stack->run();
    const app::StackReport r = stack->report();
    std::printf("%s\n%s", r.summary.c_str(), r.timing_table.c_str());
    if (!sc.report_dir.empty()) {
      stack->write_report(sc.report_dir);
      std::printf("report written to %s (trial.json, timing.json, summary.txt%s)\n", sc.report_dir.c_str(), sc.trace ? ", trace.csv" : "");
    }
    exit_code = (!expect->empty() && r.outcome != *expect) ? 1 : 0;
  });
}

}  // namespace quadpips::cli
