// quadpips run: start the stack on the configured HAL backend under the executive, then write
// and print its report (trial verdict where the backend judges one, task timing, counters).
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>

#include "cli/commands.hpp"
#include "cli/stack_config.hpp"
#include "common/config/config.hpp"
#include "stack/stack.hpp"

namespace quadpips::cli {

namespace {
// SIGINT / SIGTERM: the first asks the stack to stop safely (hold the stance, damp, write the
// report), a second ends the run at the next tick. Only atomic stores happen in the handler.
std::atomic<app::Stack*> g_stack{nullptr};
std::atomic<int> g_stop_signals{0};
extern "C" void on_stop_signal(int) {
  app::Stack* s = g_stack.load();
  if (s == nullptr) return;
  if (g_stop_signals.fetch_add(1) == 0) {
    s->request_stop();
  } else {
    s->stop_now();
  }
}

// Once a second while the stack runs: logical time, real-time factor, progress, monitor state.
// On a terminal one line rewritten in place; elsewhere (--progress) one line per second.
void print_status(const app::Stack& stack, double wall_s, bool terminal) {
  const app::StackStatus st = stack.status();
  char progress[32] = "";
  if (st.progress >= 0.0) std::snprintf(progress, sizeof progress, ", progress %.0f %%", 100.0 * st.progress);
  std::fprintf(stderr, "%st %.1f s, %.2fx real time%s, monitor %s%s%s", terminal ? "\r" : "", st.t,
               wall_s > 0.0 ? st.t / wall_s : 0.0, progress, st.monitor_action.c_str(),
               st.stopping ? ", stopping (Ctrl-C again: at once)" : "", terminal ? "\033[K" : "\n");
  std::fflush(stderr);
}

// "" when `dir` exists or can be made and a file can be written in it; else why not.
std::string writable_dir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return "cannot create it (" + ec.message() + ")";
  if (!std::filesystem::is_directory(dir, ec)) return "not a directory";
  const std::filesystem::path probe = std::filesystem::path(dir) / ".quadpips_write_probe";
  const bool ok = static_cast<bool>(std::ofstream(probe) << "");
  std::filesystem::remove(probe, ec);
  return ok ? "" : "cannot write files there";
}
}  // namespace

void add_run(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("run", "Run the onboard stack (simulated traversal or robot) and write its report");
  auto config = std::make_shared<std::string>("config/stack.yaml");
  auto duration = std::make_shared<double>(0.0);
  auto report_dir = std::make_shared<std::string>();
  auto expect = std::make_shared<std::string>();
  auto trace = std::make_shared<bool>(false);
  auto progress = std::make_shared<bool>(false);
  cmd->add_option("-c,--config", *config, "stack configuration YAML")->capture_default_str();
  auto* duration_opt = cmd->add_option("--duration", *duration, "override executive.duration (s, in (0, 86400])");
  cmd->add_option("--report-dir", *report_dir, "override report_dir");
  cmd->add_flag("--trace", *trace, "write trace.csv with the report: per MPC update the base pose, the reference torso, contacts (as `trace: true`)");
  cmd->add_flag("--progress", *progress, "print a status line every second also when stderr is not a terminal (it is on a terminal)");
  cmd->add_option("--expect", *expect, "exit 1 unless the trial outcome is this (success, timeout, ...)");
  auto ov = std::make_shared<StackOverrides>();
  cmd->add_option("--robot", ov->robot, "override robot: a name (config/robots/<name>.yaml beside the stack file) or a path");
  cmd->add_option("--world", ov->world, "override world: a name (worlds/<robot>/<name>.yaml beside the stack file) or a path");
  cmd->add_option("--method", ov->method, "override method: quadpips | smpc | emmpc (config/README.md)");
  cmd->add_option("--seed", ov->seed, "override seed (>= 0): sensor noise and start jitter")->check(CLI::NonNegativeNumber);
  cmd->callback([=, &exit_code] {
    if (duration_opt->count() > 0 && !(std::isfinite(*duration) && *duration > 0.0 && *duration <= 86400.0)) {
      std::fprintf(stderr, "quadpips run: --duration %s: expected seconds in (0, 86400]\n", duration_opt->results().front().c_str());
      exit_code = 1;
      return;
    }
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
    if (!sc.report_dir.empty()) {  // found now, not after the whole run
      const std::string why = writable_dir(sc.report_dir);
      if (!why.empty()) {
        std::fprintf(stderr, "quadpips run: report_dir '%s': %s; nothing was run\n", sc.report_dir.c_str(), why.c_str());
        exit_code = 1;
        return;
      }
    }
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
    // Ctrl-C from here on stops the robot safely instead of killing the process.
    g_stop_signals.store(0);
    g_stack.store(stack.get());
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    struct sigaction old_int {}, old_term {};
    sigaction(SIGINT, &sa, &old_int);
    sigaction(SIGTERM, &sa, &old_term);
    const bool terminal = isatty(STDERR_FILENO) == 1;
    std::atomic<bool> running{true};
    std::thread status;
    if (terminal || *progress) {
      status = std::thread([&] {
        const auto t0 = std::chrono::steady_clock::now();
        auto next = t0 + std::chrono::seconds(1);
        while (running.load()) {
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
          const auto now = std::chrono::steady_clock::now();
          if (now < next) continue;
          next += std::chrono::seconds(1);
          print_status(*stack, std::chrono::duration<double>(now - t0).count(), terminal);
        }
        if (terminal) std::fprintf(stderr, "\n");
      });
    }
    stack->run();
    running.store(false);
    if (status.joinable()) status.join();
    g_stack.store(nullptr);
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
    const app::StackReport r = stack->report();
    if (r.operator_stop) std::fprintf(stderr, "quadpips run: stopped on request: %s; writing the report\n", r.operator_stop_how.c_str());
    std::printf("%s\n%s", r.summary.c_str(), r.timing_table.c_str());
    if (!sc.report_dir.empty()) {
      stack->write_report(sc.report_dir);
      std::printf("report written to %s (trial.json, timing.json, summary.txt%s)\n", sc.report_dir.c_str(), sc.trace ? ", trace.csv, plans.csv, torso_paths.csv, regions.csv" : "");
    }
    exit_code = (!expect->empty() && r.outcome != *expect) ? 1 : 0;
  });
}

}  // namespace quadpips::cli
