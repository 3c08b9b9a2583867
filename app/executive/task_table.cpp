#include "executive/task_table.hpp"

#include <array>

namespace quadpips::exec {

namespace {
constexpr TimeNs us(std::int64_t v) { return v * 1000; }
constexpr TimeNs ms(std::int64_t v) { return v * kNsPerMs; }

// Periods are multiples of the 1 ms base tick; priorities are rate-monotonic; within one period
// (one rate group, one thread in real-time mode) budgets must add up to less than the period.
// Paper rates (Fig. 2, Sec. VIII) are the floor: propagate >= 150 Hz, regions 20 Hz, torso 30 Hz,
// footholds 15 Hz, swing TO 7 Hz, MPC 50 Hz, WBC 1 kHz, steppability 5 Hz.
constexpr std::array kTable{
    //       name                period prio  budget    inputs -> outputs
    TaskSpec{"hal_read",            1, 90, us(100), "hal", "sensor_snapshot, ground_truth"},
    TaskSpec{"estimator",           1, 89, us(150), "sensor_snapshot, ground_truth", "base_state"},
    TaskSpec{"monitor",             1, 88, us(50), "sensor_snapshot, base_state, control_status, depth_health, executive", "safety_status, safe_command"},
    TaskSpec{"wbc",                 1, 87, us(400), "base_state, mpc_solution", "joint_command, control_status"},
    TaskSpec{"hal_write",           1, 86, us(50), "joint_command, safety_status, safe_command", "hal"},
    TaskSpec{"camera_read",         5, 80, us(500), "hal", "depth_frame, depth_health"},
    TaskSpec{"egocan_propagate",    5, 79, ms(1), "base_state", "egocan (motion T_move)"},
    // egocan_insert shares the 5 ms group (one thread) with propagate: both touch the egocan.
    TaskSpec{"egocan_insert",       5, 78, ms(3), "depth_frame, step_labels", "egocan, egocan_floor"},
    TaskSpec{"mpc",                20, 60, ms(10), "base_state, control_status, goal, reference, planar_regions, egocan_floor, safety_status", "mpc_solution"},
    TaskSpec{"torso_search",       20, 59, ms(2), "planar_regions, base_state, goal", "torso_path"},
    TaskSpec{"regions",            50, 50, ms(15), "egocan_floor", "planar_regions"},
    TaskSpec{"foothold_search",    50, 49, ms(15), "planar_regions, torso_path, base_state", "foothold_plan"},
    TaskSpec{"swing_to",          100, 40, ms(90), "foothold_plan, plan_regions, base_state, control_status, safety_status", "reference, replan"},
    TaskSpec{"steppability",      200, 30, ms(150), "depth_frame", "step_labels"},
};
}  // namespace

std::span<const TaskSpec> stack_task_table() { return kTable; }

}  // namespace quadpips::exec
