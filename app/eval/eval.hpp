#pragma once
// The closed-loop benchmark of paper Sec. VIII-B behind `quadpips eval`: the trial list (robots x
// worlds x methods x seeds), what one finished trial says (read back from the files its own
// `quadpips run` wrote), the results file, the summary table and the self-contained HTML report.
// No process handling here (app/cli/eval_cmd.cpp runs the trials); everything is testable on
// trial directories alone.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace quadpips::eval {

// One trial to run.
struct TrialSpec {
  std::string robot;   // go2 | anymal_c
  std::string world;   // name (config/worlds/<robot>/<name>.yaml) or a path
  std::string method;  // quadpips | smpc | emmpc
  std::uint64_t seed = 1;
  // Where its files go, relative to the output directory: trials/<robot>/<method>/<world>/seed<k>.
  std::string dir() const;
  std::string world_name() const;  // the file stem when `world` is a path
};

// The paper worlds (Sec. VIII-B, in its order) and every world of a robot's folder.
std::vector<std::string> paper_worlds();
std::vector<std::string> all_worlds(const std::string& worlds_dir, const std::string& robot);

// Robots x worlds x methods x seeds first_seed .. first_seed + trials - 1, in that nesting order.
std::vector<TrialSpec> trial_list(const std::vector<std::string>& robots, const std::vector<std::string>& worlds,
                                  const std::vector<std::string>& methods, int trials, std::uint64_t first_seed);

// What a finished trial says. outcome: the judge's (success, fell, off_terrain, timeout) or the
// runner's (crashed: exited without a verdict or by a signal; hung: killed at the wall-clock limit).
struct TaskTiming {
  std::string name;
  double p99_ms = 0.0, max_ms = 0.0;
  std::uint64_t overruns = 0, slips = 0;
};
struct MonitorTrigger {
  double t = 0.0;
  std::string cause, action;
};
struct TrialRecord {
  TrialSpec spec;
  std::string outcome;
  std::string reason;
  double sim_time = 0.0;   // s of logical time when the trial was decided
  double progress = 0.0;   // final fraction of the start-goal distance
  std::vector<double> progress_t, progress_fraction;
  std::vector<MonitorTrigger> monitor;
  std::vector<TaskTiming> timing;
  std::string config_hash;  // of the resolved configuration the trial ran (its report.json)
  int exit_code = 0;        // of its process (-signal when killed by one)
  double wall_s = 0.0;      // wall-clock seconds (the only field that differs between reruns)
  bool success() const { return outcome == "success"; }
};

// The runner's account of one trial (eval.json in its directory): written when the process ends;
// its presence is what makes a resumed run skip the trial.
struct RunnerAccount {
  int exit_code = 0;      // -signal when killed by one
  bool timed_out = false;
  double wall_s = 0.0;
  std::string command;
};
void write_account(const std::string& trial_dir, const RunnerAccount& a);
bool read_account(const std::string& trial_dir, RunnerAccount& a);

// Reads a trial directory (trial.json, timing.json, report.json, eval.json) into a record. The
// outcome is the judge's when trial.json holds one; hung when the runner killed it; crashed
// otherwise (no verdict, a signal, or an error exit with no trial.json). False: not finished.
bool read_trial(const std::string& out_dir, const TrialSpec& spec, TrialRecord& rec);

// Successes of n per robot, world and method, plus totals per robot and method.
struct Cell {
  int successes = 0, trials = 0;
};
struct Summary {
  // robot -> world -> method -> cell
  std::map<std::string, std::map<std::string, std::map<std::string, Cell>>> cells;
  std::map<std::string, std::map<std::string, Cell>> totals;  // robot -> method
};
Summary summarise(const std::vector<TrialRecord>& records);
// A plain-text table per robot: one row per world, one column per method, a totals row.
std::string summary_table(const Summary& s, const std::vector<std::string>& methods);

// The paper's reported successes (of 10) per world and method (config/benchmark_paper.yaml);
// absent cells were not stated.
using PaperCounts = std::map<std::string, std::map<std::string, int>>;  // world -> method -> count
PaperCounts load_paper_counts(const std::string& yaml_path);

// results.json: meta (software, the command line, the base config and its hash), the summary and
// every trial, sorted by robot, method, world and seed. Apart from wall_s and the run's own
// wall-clock fields, the same trials give the same bytes.
struct ResultsMeta {
  std::string software;
  std::string base_config;
  std::string command;
};
std::string results_json(const ResultsMeta& meta, const std::vector<TrialRecord>& records,
                         const std::vector<std::string>& methods);
std::string results_csv(const std::vector<TrialRecord>& records);

// report.html: per robot and world, success bars per method (ours, and the paper's beside them
// where stated) and the progress of every trial over time (solid: success, dashed: failure), the
// world's features marked; inline SVG and CSS only (opens from disk, no network).
struct WorldInfo {
  double time_limit = 60.0;
  std::vector<std::pair<std::string, double>> features;  // name, progress
};
std::string report_html(const ResultsMeta& meta, const std::vector<TrialRecord>& records,
                        const std::vector<std::string>& methods, const PaperCounts& paper,
                        const std::map<std::string, WorldInfo>& worlds);

}  // namespace quadpips::eval
