#pragma once
// The fixed-priority cyclic executive (docs/architecture.md section 3).
//
// Tasks come from one table (task_table.cpp); the executive binds a Task object to each row by
// name, releases it every `period_ticks` base ticks with logical-execution-time contexts, and
// accounts its execution time. Two modes share every line of task code:
//  - deterministic: one thread steps the logical clock, the lock-step hook (the simulation) and
//    every due task in priority order; outputs depend on inputs only;
//  - real_time: one thread per rate group (tasks of one period), SCHED_FIFO at rate-monotonic
//    priorities, mlockall, absolute-time releases on CLOCK_MONOTONIC. Where the process may not
//    raise its priority it says so once and runs at normal priority.
#include <atomic>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "executive/task.hpp"
#include "executive/task_stats.hpp"

namespace quadpips::exec {

enum class Mode { kDeterministic, kRealTime };

struct TaskReport {
  TaskSpec spec;
  bool bound = false;
  TaskStats stats;
};

class Executive {
 public:
  // `table` must outlive the executive; validated here (throws std::invalid_argument naming the
  // row: period not harmonic, priorities not rate-monotonic, duplicate name, zero budget).
  explicit Executive(std::span<const TaskSpec> table, TimeNs tick_ns = kNsPerMs);

  // Binds a task object to the row `name`; unknown names throw. Rows left unbound are not run
  // (their module has not landed or is disabled) and are reported as such.
  void bind(std::string_view name, Task* task);

  // Called once per base tick before any task of that tick, in both modes (deterministic
  // backends advance their world to t here: lock-step).
  void set_tick_hook(std::function<void(Label tick, TimeNs t)> hook) { hook_ = std::move(hook); }

  // Runs [0, ticks) base ticks. real_time: returns after the wall-clock duration (or stop()).
  void run(Mode mode, std::int64_t ticks);
  void stop() { stop_.store(true, std::memory_order_relaxed); }

  std::span<const TaskReport> reports() const { return reports_; }
  const TaskReport* report(std::string_view name) const;
  bool realtime_priority_granted() const { return rt_granted_; }
  TimeNs tick_ns() const { return tick_ns_; }

  // Human table and JSON (`quadpips timing` reads the JSON back).
  std::string format_table() const;
  std::string to_json() const;

 private:
  struct Group {
    std::uint32_t period_ticks;
    std::vector<std::size_t> rows;  // priority order
  };
  void run_job(std::size_t row, Label release, TimeNs measured_start);
  void run_deterministic(std::int64_t ticks);
  void run_real_time(std::int64_t ticks);

  std::span<const TaskSpec> table_;
  TimeNs tick_ns_;
  std::vector<Task*> tasks_;
  std::vector<TaskReport> reports_;
  std::vector<Group> groups_;  // shortest period first
  std::function<void(Label, TimeNs)> hook_;
  std::atomic<bool> stop_{false};
  bool rt_granted_ = false;
};

// The checks the constructor applies; empty string when the table is sound.
std::string validate_task_table(std::span<const TaskSpec> table);

}  // namespace quadpips::exec
