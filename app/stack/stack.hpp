#pragma once
// The onboard stack as the executive runs it: the channels between tasks, the module instances,
// and the Task objects bound to the rows of the task table (executive/task_table.cpp). Only app/
// knows this wiring; the modules know only their messages.
//
// What is wired today (the rest of the table stays unbound until its module lands):
//   hal_read (1 kHz, chained) -> estimator (ground truth or Kalman) -> monitor -> wbc -> hal_write
//   camera_read (200 Hz polling): depth frames into a preallocated frame pool
//   egocan_propagate + egocan_insert (5 ms group) -> regions (20 Hz) -> torso_search (50 Hz)
//     -> foothold_search (20 Hz), where the stack YAML names their settings
//   mpc (50 Hz), where the stack YAML has a `walking:` section: the centroidal NMPC walks the
//     robot to the goal; the `wbc` row tracks its solution
// The `wbc` row stands the robot up in joint space, then balances it with the hierarchical
// whole-body controller, tracking the MPC's x*, u* once it publishes.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "cli/stack_config.hpp"
#include "executive/executive.hpp"
#include "hal/hal.hpp"

namespace quadpips::perception {
class LeggedEgocan;
}

namespace quadpips::app {

struct StackReport {
  std::string outcome;      // the trial verdict where the backend judges one ("" otherwise)
  std::string trial_json;   // the backend's trial JSON ("" if none)
  std::string timing_json;  // the executive's statistics
  std::string timing_table;
  std::string summary;      // human-readable lines: counters, monitor events
  std::string report_json;  // the typed fields below as JSON (report.json)
  struct MonitorEvent {
    double t = 0.0;         // s
    std::string cause, action;
    double value = 0.0;
    int joint = -1;
  };
  std::vector<MonitorEvent> monitor_events;
  std::string method;       // quadpips | smpc | emmpc | none
  std::uint64_t monitor_triggers = 0;
  std::uint64_t monitor_resumes = 0;  // holds that resumed the walk (MonitorConfig::resume_after)
  std::string monitor_action;  // none | hold_stance | damp
  bool operator_stop = false;  // the run ended on request_stop() (Ctrl-C)
  std::string operator_stop_how;  // what the stop got to before the run ended
  std::uint64_t commands_overridden = 0;  // joint commands replaced by the monitor's
  std::uint64_t slips = 0;                // missed releases over all tasks
  std::uint32_t regions = 0;              // planar regions in the last update
  std::uint64_t foothold_plans = 0;
  std::uint32_t last_plan_stances = 0;
  std::uint64_t mpc_updates = 0;
  std::uint64_t labelled_frames = 0;   // depth frames the steppability network labelled
  std::uint64_t references = 0;         // swing-TO references published (walking.reference: swing_to)
  std::uint64_t receding_plans = 0;     // plans the reference went on onto without a stop (continuous)
  std::uint64_t swing_to_failures = 0;  // plans whose swing TO failed (a transition did not converge)
  std::uint64_t swing_to_repeats = 0;   // of those transitions, repeats of the last failed one, failed at once
  std::uint64_t recorded_drops = 0;  // records the recorder lost (record: set)
  bool replay_identical = false;     // hal: replay: every command bit-identical to the log's
  std::string replay_summary;        // hal: replay: the comparison, one fact per line
};

// What the stack is doing now, for a status line (quadpips run): read from any thread; the
// executive's tick publishes it with relaxed atomic stores (no lock, no allocation).
struct StackStatus {
  double t = 0.0;             // s of logical time
  double progress = -1.0;     // share of the start-goal distance covered (simulation; -1: none)
  std::string monitor_action;       // none | hold_stance | damp
  bool stopping = false;            // an operator stop is under way
};

class Stack {
 public:
  // Builds the backend, the modules and the tasks; a bad file throws config::ConfigError.
  explicit Stack(const cli::StackConfig& cfg);
  ~Stack();
  Stack(const Stack&) = delete;
  Stack& operator=(const Stack&) = delete;

  // Runs for the configured duration (or until the trial is decided, in simulation).
  void run();
  // Async-signal-safe (an atomic store each), for SIGINT / SIGTERM. request_stop(): the walk ends
  // (the swings in progress land, the MPC stands), the monitor holds that stance once the robot is
  // at rest, damps after its stop_hold, and run() returns once that is done; the report
  // is written as after any run. stop_now(): run() returns at the next tick (a second signal).
  void request_stop() noexcept;
  void stop_now() noexcept;
  StackStatus status() const;
  StackReport report() const;
  // Writes trial.json, timing.json, report.json and summary.txt into `dir` (created).
  void write_report(const std::string& dir) const;

  exec::Executive& executive();
  hal::Hal& hal();
  // The legged egocan of the perception chain (nullptr when the stack YAML names no settings).
  perception::LeggedEgocan* egocan();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace quadpips::app
