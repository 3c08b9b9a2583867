// quadpips replay: re-run the stack deterministically on a recorded log (hal/log) and check
// that it commands the robot exactly as it did when the log was recorded.
//
// The stack is the recorded run's (its YAML, named in the log, or --config), on the replay
// backend, in deterministic mode, over the log's ticks, without fault injection (faults are in
// the log already) and without recording. Exit status: 0 every command bit-identical, 3 the
// replay diverged (the first difference is printed), 1 a bad log or config, 2 not built.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>

#include "cli/commands.hpp"
#include "cli/stack_config.hpp"
#include "common/config/config.hpp"
#include "stack/stack.hpp"
#ifdef QUADPIPS_HAVE_LOG
#include "hal/log/replay_hal.hpp"
#endif

namespace quadpips::cli {

namespace {
[[maybe_unused]] std::string read_text(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}
}  // namespace

void add_replay(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("replay", "Replay a recorded log deterministically through the stack and compare its commands");
  auto log = std::make_shared<std::string>();
  auto config = std::make_shared<std::string>();
  auto report_dir = std::make_shared<std::string>();
  cmd->add_option("log", *log, "recorded log file (.qlog, from `record:` in the stack YAML)")->required();
  cmd->add_option("-c,--config", *config, "stack YAML (default: the one the log names)");
  cmd->add_option("--report-dir", *report_dir, "write the report (summary.txt, timing.json, replay.txt) here");
  cmd->callback([=, &exit_code] {
#ifdef QUADPIPS_HAVE_LOG
    std::string path = *config;
    std::uint64_t seed = 1;
    TimeNs last = 0;
    try {
      const auto probe = hal::make_replay_hal(*log);
      if (!probe->truncation().empty()) {
        std::fprintf(stderr, "quadpips replay: warning: %s; replaying the records before it\n", probe->truncation().c_str());
      }
      std::uint64_t dropped = 0;
      for (const auto d : probe->end().dropped) dropped += d;
      if (dropped > 0) {
        std::fprintf(stderr, "quadpips replay: warning: the recording lost %llu records (a full ring)\n",
                     static_cast<unsigned long long>(dropped));
      }
      const auto& meta = probe->header().meta;
      seed = meta.seed;
      last = probe->last_time();
      if (path.empty()) {
        if (meta.config_path.empty() || !std::filesystem::exists(meta.config_path)) {
          std::fprintf(stderr, "quadpips replay: %s: the recorded config '%s' is not here: give --config\n", log->c_str(),
                       meta.config_path.c_str());
          exit_code = 1;
          return;
        }
        path = meta.config_path;
      }
      if (hal::log::fnv1a64(read_text(path)) != probe->header().config_hash) {
        std::fprintf(stderr, "quadpips replay: note: %s differs from the config the log was recorded with\n", path.c_str());
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "quadpips replay: %s\n", e.what());
      exit_code = 1;
      return;
    }
    StackConfig sc;
    try {
      sc = load_stack_config(path);
    } catch (const quadpips::config::ConfigError& e) {
      std::fprintf(stderr, "quadpips replay: %s\n", e.what());
      exit_code = 1;
      return;
    }
    sc.hal = "replay";
    sc.replay_log = *log;
    sc.mode = "deterministic";
    sc.faults.clear();
    sc.record_path.clear();
    sc.seed = seed;
    sc.duration_s = to_seconds(last) + 0.001;  // ticks 0 .. the last recorded
    sc.report_dir = *report_dir;
    std::unique_ptr<app::Stack> stack;
    try {
      stack = std::make_unique<app::Stack>(sc);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "quadpips replay: %s\n", e.what());
      exit_code = 1;
      return;
    }
    stack->run();
    const app::StackReport r = stack->report();
    std::printf("%s\n%s", r.summary.c_str(), r.replay_summary.c_str());
    if (!sc.report_dir.empty()) {
      stack->write_report(sc.report_dir);
      std::ofstream(std::filesystem::path(sc.report_dir) / "replay.txt") << r.replay_summary;
    }
    exit_code = r.replay_identical ? 0 : 3;
#else
    (void)exit_code;
    std::fprintf(stderr, "quadpips replay: the log backend (hal/log) is not built into this binary; nothing was replayed\n");
    exit_code = kNotBuilt;
#endif
  });
}

}  // namespace quadpips::cli
