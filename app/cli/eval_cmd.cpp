// quadpips eval: the paper's closed-loop benchmark (Sec. VIII-B). Every trial is its own
// `quadpips run` process (a crash or a hang is recorded and the rest go on), up to --jobs at
// once; each finished trial prints one line and the run ends with results.json, results.csv,
// summary.txt and report.html in --out. A rerun into the same --out keeps the finished trials.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli/commands.hpp"
#include "cli/stack_config.hpp"
#include "common/config/config.hpp"
#include "eval/eval.hpp"
#include "sim_stub/world.hpp"

extern char** environ;

namespace quadpips::cli {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

// This binary's path, for commands written out (--emit-jobs).
std::string self_exe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("quadpips") : p.string();
}

// The binary every local trial runs: this process's own executable through /proc, which stays
// valid if the file is rebuilt (or deleted) while the benchmark runs, and works under a --runner.
std::string trial_exe() {
  static const std::string exe = "/proc/" + std::to_string(::getpid()) + "/exe";
  return exe;
}

std::string shell_quote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-./=:,") == std::string::npos) return s;
  std::string o = "'";
  for (const char c : s) {
    if (c == '\'') o += "'\\''";
    else o += c;
  }
  return o + "'";
}

std::string join_command(const std::vector<std::string>& argv) {
  std::string s;
  for (const auto& a : argv) s += (s.empty() ? "" : " ") + shell_quote(a);
  return s;
}

struct EvalOptions {
  std::string robot = "anymal_c";
  std::string worlds = "paper";
  std::string methods = "quadpips,smpc,emmpc";
  int trials = 10;
  std::uint64_t first_seed = 1;
  int jobs = 0;
  std::string config = "config/benchmark.yaml";
  std::string out = "out/eval";
  double trial_timeout = 0.0;
  std::string runner;
  std::string emit_jobs;
  std::vector<std::string> collect;
  bool no_summary = false;
};

struct Plan {
  std::vector<eval::TrialSpec> specs;
  std::vector<std::string> methods;
  std::map<std::string, double> time_limit;  // robot/world -> s
  std::map<std::string, eval::WorldInfo> worlds;
};

// Resolves every trial's configuration up front: a bad base config, robot, world or method stops
// the benchmark before anything runs, with the loader's own message.
Plan make_plan(const EvalOptions& o) {
  Plan p;
  std::vector<std::string> robots = o.robot == "all" ? std::vector<std::string>{"anymal_c", "go2"} : split(o.robot);
  p.methods = split(o.methods);
  for (const auto& m : p.methods) {
    if (m != "quadpips" && m != "smpc" && m != "emmpc") {
      throw config::ConfigError("--methods: '" + m + "' is not one of quadpips, smpc, emmpc");
    }
  }
  const fs::path worlds_dir = fs::path(o.config).parent_path() / "worlds";
  for (const auto& r : robots) {
    std::vector<std::string> worlds = o.worlds == "paper" ? eval::paper_worlds()
                                      : o.worlds == "all" ? eval::all_worlds(worlds_dir.string(), r)
                                                          : split(o.worlds);
    if (worlds.empty()) throw config::ConfigError("--worlds '" + o.worlds + "': no world for robot " + r);
    for (const auto& w : worlds) {
      StackOverrides ov;
      ov.robot = r;
      ov.world = w;
      ov.method = p.methods.empty() ? "quadpips" : p.methods[0];
      const StackConfig sc = load_stack_config(o.config, ov);
      const sim::World world = sim::load_world(sc.world_yaml);
      const std::string key = r + "/" + fs::path(w).stem().string();
      p.time_limit[key] = world.time_limit;
      eval::WorldInfo info;
      info.time_limit = world.time_limit;
      for (const auto& f : world.features) info.features.emplace_back(f.name, f.progress);
      p.worlds[key] = info;
      for (const auto& m : p.methods) {
        ov.method = m;
        (void)load_stack_config(o.config, ov);  // every method's keys are valid for this file
      }
    }
    for (const auto& spec : eval::trial_list({r}, worlds, p.methods, o.trials, o.first_seed)) p.specs.push_back(spec);
  }
  return p;
}

std::vector<std::string> trial_argv(const EvalOptions& o, const eval::TrialSpec& s, const std::string& dir) {
  std::vector<std::string> argv;
  if (!o.runner.empty()) {
    std::stringstream in(o.runner);
    std::string tok;
    while (in >> tok) argv.push_back(tok);
  }
  argv.insert(argv.end(), {trial_exe(), "run", "--config", o.config, "--robot", s.robot, "--world", s.world, "--method",
                           s.method, "--seed", std::to_string(s.seed), "--report-dir", dir});
  return argv;
}

struct Running {
  eval::TrialSpec spec;
  std::string dir;
  std::string command;
  pid_t pid = -1;
  Clock::time_point start;
  double limit_s = 0.0;
  bool killed = false;
};

std::string software() {
  return std::string("quadpips ") + QUADPIPS_VERSION + " (" + QUADPIPS_SYSTEM_PROCESSOR + ", " + QUADPIPS_BUILD_TYPE + ")";
}

std::string format_duration(double s) {
  char buf[32];
  if (s >= 3600) std::snprintf(buf, sizeof buf, "%.0f h %02.0f min", std::floor(s / 3600), std::fmod(s, 3600) / 60);
  else if (s >= 60) std::snprintf(buf, sizeof buf, "%.0f min", s / 60);
  else std::snprintf(buf, sizeof buf, "%.0f s", s);
  return buf;
}

void write_outputs(const EvalOptions& o, const std::string& command, const std::vector<eval::TrialRecord>& records,
                   const std::vector<std::string>& methods, const std::map<std::string, eval::WorldInfo>& worlds) {
  eval::ResultsMeta meta{software(), fs::absolute(o.config).lexically_normal().string(), command};
  const fs::path out(o.out);
  fs::create_directories(out);
  std::ofstream(out / "results.json") << eval::results_json(meta, records, methods) << "\n";
  std::ofstream(out / "results.csv") << eval::results_csv(records);
  const std::string table = eval::summary_table(eval::summarise(records), methods);
  std::ofstream(out / "summary.txt") << table;
  eval::PaperCounts paper;
  const fs::path paper_file = fs::path(o.config).parent_path() / "benchmark_paper.yaml";
  if (fs::exists(paper_file)) paper = eval::load_paper_counts(paper_file.string());
  std::ofstream(out / "report.html") << eval::report_html(meta, records, methods, paper, worlds);
  std::printf("\n%s", table.c_str());
  std::printf("results: %s (results.json, results.csv, summary.txt, report.html)\n", o.out.c_str());
}

// --collect: merge the trial directories of other runs (e.g. `--emit-jobs` on other machines).
int collect(const EvalOptions& o, const std::string& command) {
  std::vector<eval::TrialRecord> records;
  std::map<std::string, eval::WorldInfo> worlds;
  std::vector<std::string> methods;
  for (const auto& src : o.collect) {
    const fs::path trials = fs::path(src) / "trials";
    if (!fs::is_directory(trials)) {
      std::fprintf(stderr, "quadpips eval: --collect %s: no trials/ directory there\n", src.c_str());
      return 1;
    }
    for (const auto& e : fs::recursive_directory_iterator(trials)) {
      if (e.path().filename() != "eval.json") continue;
      const fs::path d = e.path().parent_path();  // trials/<robot>/<method>/<world>/seed<k>
      const fs::path rel = fs::relative(d, trials);
      std::vector<std::string> parts;
      for (const auto& q : rel) parts.push_back(q.string());
      if (parts.size() != 4 || parts[3].rfind("seed", 0) != 0) continue;
      eval::TrialSpec spec{parts[0], parts[2], parts[1], std::stoull(parts[3].substr(4))};
      const fs::path dst = fs::path(o.out) / spec.dir();
      if (fs::weakly_canonical(dst) != fs::weakly_canonical(d)) {
        fs::create_directories(dst);
        fs::copy(d, dst, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
      }
      eval::TrialRecord rec;
      if (!eval::read_trial(o.out, spec, rec)) continue;
      if (std::find(methods.begin(), methods.end(), spec.method) == methods.end()) methods.push_back(spec.method);
      records.push_back(rec);
      StackOverrides ov{spec.robot, spec.world, spec.method, -1};
      try {
        const StackConfig sc = load_stack_config(o.config, ov);
        const sim::World w = sim::load_world(sc.world_yaml);
        eval::WorldInfo info{w.time_limit, {}};
        for (const auto& f : w.features) info.features.emplace_back(f.name, f.progress);
        worlds[spec.robot + "/" + spec.world] = info;
      } catch (const config::ConfigError&) {
      }
    }
  }
  std::sort(methods.begin(), methods.end(), [](const std::string& a, const std::string& b) {
    auto rank = [](const std::string& m) { return m == "quadpips" ? 0 : m == "smpc" ? 1 : m == "emmpc" ? 2 : 3; };
    return rank(a) < rank(b);
  });
  std::printf("collected %zu trials from %zu director%s\n", records.size(), o.collect.size(), o.collect.size() == 1 ? "y" : "ies");
  write_outputs(o, command, records, methods, worlds);
  return 0;
}

int run_eval(const EvalOptions& o, const std::string& command) {
  if (!o.collect.empty()) return collect(o, command);
  Plan plan;
  try {
    plan = make_plan(o);
  } catch (const config::ConfigError& e) {
    std::fprintf(stderr, "quadpips eval: %s\n", e.what());
    return 1;
  }
  if (!o.emit_jobs.empty()) {
    std::ofstream f(o.emit_jobs);
    if (!f) {
      std::fprintf(stderr, "quadpips eval: --emit-jobs %s: cannot write\n", o.emit_jobs.c_str());
      return 1;
    }
    const std::string cfg = fs::absolute(o.config).lexically_normal().string();
    const std::string out = fs::absolute(o.out).lexically_normal().string();
    for (const auto& s : plan.specs) {
      std::vector<std::string> argv{self_exe(), "eval", "--config", cfg, "--robot", s.robot, "--worlds", s.world, "--methods",
                                    s.method, "--trials", "1", "--first-seed", std::to_string(s.seed), "--jobs", "1",
                                    "--out", out, "--no-summary"};
      if (o.trial_timeout > 0) argv.insert(argv.end(), {"--trial-timeout", std::to_string(o.trial_timeout)});
      f << join_command(argv) << "\n";
    }
    std::printf("%zu trial commands written to %s; run them (e.g. `parallel -j N < %s`), then\n  %s eval --collect %s --out DIR\n",
                plan.specs.size(), o.emit_jobs.c_str(), o.emit_jobs.c_str(), self_exe().c_str(), out.c_str());
    return 0;
  }
  try {
    fs::create_directories(o.out);
  } catch (const fs::filesystem_error& e) {
    std::fprintf(stderr, "quadpips eval: --out %s: %s\n", o.out.c_str(), e.what());
    return 1;
  }
  const int jobs = o.jobs > 0 ? o.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  struct sigaction sa{};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  std::vector<std::size_t> todo;
  std::size_t kept = 0;
  for (std::size_t i = 0; i < plan.specs.size(); ++i) {
    eval::RunnerAccount acc;
    if (eval::read_account((fs::path(o.out) / plan.specs[i].dir()).string(), acc)) {
      ++kept;
    } else {
      todo.push_back(i);
    }
  }
  std::printf("quadpips eval: %zu trials (%zu robot-world pairs x %zu methods x %d seeds from %llu), %zu already finished in %s, "
              "%zu to run on %d job%s\n",
              plan.specs.size(), plan.time_limit.size(), plan.methods.size(), o.trials,
              static_cast<unsigned long long>(o.first_seed), kept, o.out.c_str(), todo.size(), jobs, jobs == 1 ? "" : "s");
  std::fflush(stdout);

  std::vector<Running> running;
  std::size_t next = 0, finished = 0;
  double wall_done = 0.0;
  const auto t0 = Clock::now();
  bool interrupted = false;
  while (next < todo.size() || !running.empty()) {
    if (g_stop.load()) {
      interrupted = true;
      for (auto& r : running) kill(-r.pid, SIGKILL);
      for (auto& r : running) waitpid(r.pid, nullptr, 0);
      running.clear();
      break;
    }
    while (static_cast<int>(running.size()) < jobs && next < todo.size()) {
      const eval::TrialSpec& s = plan.specs[todo[next++]];
      Running r;
      r.spec = s;
      r.dir = (fs::path(o.out) / s.dir()).string();
      fs::remove_all(r.dir);  // a trial cut short earlier starts clean
      fs::create_directories(r.dir);
      const std::vector<std::string> argv = trial_argv(o, s, r.dir);
      r.command = join_command(argv);
      const double limit = plan.time_limit[s.robot + "/" + s.world_name()];
      r.limit_s = o.trial_timeout > 0 ? o.trial_timeout : 3.0 * limit + 120.0;
      posix_spawn_file_actions_t fa;
      posix_spawn_file_actions_init(&fa);
      const std::string log = r.dir + "/run.log";
      posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      posix_spawn_file_actions_adddup2(&fa, 1, 2);
      posix_spawnattr_t attr;
      posix_spawnattr_init(&attr);
      posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);  // its own group: Ctrl-C is ours to handle
      posix_spawnattr_setpgroup(&attr, 0);
      std::vector<char*> cargv;
      for (const auto& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
      cargv.push_back(nullptr);
      r.start = Clock::now();
      const int rc = posix_spawnp(&r.pid, cargv[0], &fa, &attr, cargv.data(), environ);
      posix_spawn_file_actions_destroy(&fa);
      posix_spawnattr_destroy(&attr);
      if (rc != 0) {  // nothing can run: stop, leaving this trial to a rerun
        std::fprintf(stderr, "quadpips eval: cannot start %s: %s\n", cargv[0], std::strerror(rc));
        fs::remove_all(r.dir);
        g_stop.store(true);
        break;
      }
      running.push_back(r);
    }
    for (std::size_t i = 0; i < running.size();) {
      Running& r = running[i];
      int status = 0;
      const pid_t w = waitpid(r.pid, &status, WNOHANG);
      const double wall = std::chrono::duration<double>(Clock::now() - r.start).count();
      if (w == 0) {
        if (!r.killed && wall > r.limit_s) {
          kill(-r.pid, SIGKILL);
          r.killed = true;
        }
        ++i;
        continue;
      }
      eval::RunnerAccount acc;
      acc.exit_code = WIFSIGNALED(status) ? -WTERMSIG(status) : WEXITSTATUS(status);
      acc.timed_out = r.killed;
      acc.wall_s = wall;
      acc.command = r.command;
      eval::write_account(r.dir, acc);
      ++finished;
      wall_done += wall;
      eval::TrialRecord rec;
      eval::read_trial(o.out, r.spec, rec);
      const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
      const double eta = finished > 0 ? elapsed / static_cast<double>(finished) * static_cast<double>(todo.size() - finished) : 0.0;
      std::printf("[%zu/%zu] %s %s %s seed %llu: %s at %.1f s, progress %.0f %%, wall %.1f s%s; ETA %s\n", finished + kept,
                  plan.specs.size(), r.spec.robot.c_str(), r.spec.method.c_str(), r.spec.world_name().c_str(),
                  static_cast<unsigned long long>(r.spec.seed), rec.outcome.c_str(), rec.sim_time, 100.0 * rec.progress, wall,
                  rec.success() ? "" : (" (" + rec.reason + ")").c_str(), format_duration(eta).c_str());
      std::fflush(stdout);
      running.erase(running.begin() + static_cast<std::ptrdiff_t>(i));
    }
    if (!running.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (o.no_summary && !interrupted) return 0;
  std::vector<eval::TrialRecord> records;
  for (const auto& s : plan.specs) {
    eval::TrialRecord rec;
    if (eval::read_trial(o.out, s, rec)) records.push_back(rec);
  }
  if (interrupted) std::printf("\ninterrupted: %zu of %zu trials finished (rerun the same command to resume)\n", records.size(), plan.specs.size());
  write_outputs(o, command, records, plan.methods, plan.worlds);
  return interrupted ? 130 : 0;
}

}  // namespace

void add_eval(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand(
      "eval",
      "The paper's closed-loop benchmark (Sec. VIII-B): every method on every world over seeded trials, each trial its own\n"
      "`quadpips run` process; writes results.json, results.csv, summary.txt and report.html into --out. Rerunning into the\n"
      "same --out resumes (finished trials are kept); Ctrl-C stops cleanly with a valid partial report. `quadpips bench` is\n"
      "the micro-benchmarks.");
  auto o = std::make_shared<EvalOptions>();
  cmd->add_option("--robot", o->robot, "go2 | anymal_c | all (or a comma list)")->capture_default_str();
  cmd->add_option("--worlds", o->worlds, "paper (the ten of Sec. VIII-B) | all (every world of the robot) | a,b,... (names or paths)")
      ->capture_default_str();
  cmd->add_option("--methods", o->methods, "comma list of quadpips, smpc, emmpc")->capture_default_str();
  cmd->add_option("--trials", o->trials, "seeded trials per world and method")->check(CLI::Range(1, 100000))->capture_default_str();
  cmd->add_option("--first-seed", o->first_seed, "seed of the first trial (trial k uses first-seed + k)")->capture_default_str();
  cmd->add_option("--jobs", o->jobs, "trials at once (default: the number of cores)")->check(CLI::Range(0, 1024));
  cmd->add_option("--config", o->config, "the base stack configuration every trial starts from")->capture_default_str();
  cmd->add_option("--out", o->out, "output directory (trials/, results.json, results.csv, summary.txt, report.html)")
      ->capture_default_str();
  cmd->add_option("--trial-timeout", o->trial_timeout,
                  "wall-clock seconds before a trial is killed and recorded as hung (default: 3 x the world's time limit + 120)");
  cmd->add_option("--runner", o->runner, "command prefix for every trial process (e.g. 'taskset -c 1' or 'nice -n 5')");
  cmd->add_option("--emit-jobs", o->emit_jobs,
                  "write one self-contained command per trial to this file instead of running (GNU parallel, a Slurm array, ...)");
  cmd->add_option("--collect", o->collect, "merge the trials of these output directories into --out (after --emit-jobs)");
  cmd->add_flag("--no-summary", o->no_summary, "write the trial directory only (the commands --emit-jobs writes use it)");
  cmd->callback([o, &exit_code, cmd] {
    std::string command = "quadpips eval";
    for (const auto* opt : cmd->get_options()) {
      if (opt->count() == 0 || opt->get_name() == "--help") continue;
      for (const auto& v : opt->results()) command += " " + opt->get_name() + " " + shell_quote(v);
    }
    exit_code = run_eval(*o, command);
  });
}

}  // namespace quadpips::cli
