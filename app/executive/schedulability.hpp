#pragma once
// Fixed-priority response-time analysis of the executive's rate groups (docs/architecture.md
// section 3): in real-time mode each rate group (the tasks of one period) is one SCHED_FIFO thread
// at a rate-monotonic priority, released every period, its tasks run one after another in priority
// order, and its outputs are due one period after release (logical execution time): a group is a
// sporadic task with C = the sum of its tasks' execution times, T = D = its period.
//
// One core (deterministic mode, or a board with one core for the stack): the exact test of Joseph
// and Pandya, R = C + sum over higher-priority groups of ceil(R / T_j) C_j, iterated from R = C to
// a fixed point or past the deadline. m > 1 cores under global fixed-priority scheduling: the
// sufficient test of Bertogna and Cirinei (2007), R = C + floor(sum_j min(W_j(R), R - C + 1) / m)
// with the workload bound W_j(L) = N C_j + min(C_j, L + R_j - C_j - N T_j), N = floor((L + R_j -
// C_j) / T_j); "schedulable" there is proven, a miss is only possible.
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "executive/task.hpp"

namespace quadpips::exec {

struct GroupTiming {
  std::uint32_t period_ticks = 0;
  TimeNs period_ns = 0;        // T = D
  TimeNs execution_ns = 0;     // C: the sum over its tasks
  std::vector<std::string> tasks;
  TimeNs response_ns = 0;      // R (bounded: > period_ns once known to miss)
  bool meets_deadline = false;
  double utilisation = 0;      // C / T
};

struct Schedulability {
  std::uint32_t cores = 1;
  bool exact = true;            // one core: the test is exact; more: sufficient
  bool schedulable = false;     // every group meets its deadline
  double utilisation = 0;       // sum of C / T
  std::size_t bottleneck = 0;   // the group of least slack ratio (D - R) / D
  std::vector<GroupTiming> groups;  // highest priority (shortest period) first
  std::string format() const;   // a table and a one-line verdict for people
};

// The groups' execution times: per task, its measured worst case (or p99) or its budget. `tasks`
// and `execution_ns` are parallel: the table rows and each row's execution time (rows not run:
// 0). Throws std::invalid_argument when cores is 0 or the spans differ in length.
Schedulability analyse(std::span<const TaskSpec> table, std::span<const TimeNs> execution_ns, TimeNs tick_ns,
                       std::uint32_t cores);

}  // namespace quadpips::exec
