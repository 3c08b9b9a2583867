#pragma once
// The whole-body controller's reference at time t from a published MPC solution (Sec. VII-B:
// the WBC at 1 kHz tracks x*, u* of the MPC at >= 50 Hz). A free function of the message alone,
// so the 1 kHz task samples the solution the MPC task published, never the MPC's internals:
// base pose, twist and acceleration from x* (linear between knots), contact forces and joint
// rates from u*, swing feet from the feet of x*, u* or, where the solution says so
// (`track_planned_swings`), from the planned swing trajectories it carries; contact switches from
// the legs' swing times (not the 15 ms knots). Real-time: no allocation.
#include "common/msg/messages.hpp"
#include "control/mpc/ocp.hpp"
#include "control/wbc/wbc.hpp"

namespace quadpips::control::mpc {

// False (out untouched) when the solution is invalid or has fewer than two knots.
bool sample_wbc_reference(const SrbdModel& model, const msg::MpcSolution& solution, double t,
                          WbcReference& out) noexcept;

}  // namespace quadpips::control::mpc
