#pragma once
// Reference assembly (paper Sec. V-D -> VI-A): the swing TO's transition solutions concatenated
// into the MPC's msg::ReferenceTrajectory (x_ref, u_ref in the MPC's layout, control/mpc/ocp.hpp,
// and each knot's contact flags), the junctions between transitions smoothed, and the monitor's
// re-plan events.
//
//   std::vector<swing_to::TransitionResult> r(...);      // consecutive transitions, each ok()
//   msg::ReferenceTrajectory ref;  AssemblyReport rep;
//   if (assemble(r, t_start, cfg, ref, rep)) { mpc.set_reference(ref); contact_sequence(ref, seq); gait.set_sequence(seq); }
//   msg::ReplanRequest q = ReplanMonitor(cfg).check(ref, state);   // each control step, cheap
//
// Junctions: transition j ends at its own x_N (a terminal cost, not a constraint), transition j+1
// starts at the IK state of the same stance; their difference d is split, half ramped in on each
// side over `blend` seconds by a smoothstep, so the reference is continuous at the junction.
// More knots than msg::kMaxReferenceKnots: every stride-th knot is kept (stride = 1 up to 5
// transitions at 10 ms). assemble() refuses any non-converged transition (never a bad reference).
// Real time: assemble(), contact_sequence() and check() do not allocate.
#include <cstdint>
#include <span>

#include "common/msg/messages.hpp"
#include "control/gait/gait.hpp"
#include "planning/swing_to/swing_to.hpp"

namespace quadpips::planning::reference {

struct ReferenceConfig {
  double blend = 0.05;               // s on each side of a junction
  double completion_lead = 0.0;      // s before the last knot that counts as completed
  double max_tilt = 0.6;             // rad of roll or pitch: tipping
  double max_tilt_error = 0.35;      // rad of roll or pitch away from the reference: tipping
  double max_position_error = 0.2;   // m of base position away from the reference: tipping
};

enum class AssemblyStatus : std::uint8_t { kOk = 0, kEmpty, kFailedTransition, kNotContiguous };
struct AssemblyReport {
  AssemblyStatus status = AssemblyStatus::kEmpty;
  std::uint32_t transition = 0;  // the offending transition (kFailedTransition, kNotContiguous)
  std::int32_t ipopt_status = 0;
  std::size_t stride = 1;
  double max_junction_jump = 0.0;  // largest |x_{j+1,0} - x_{j,N}|_inf smoothed over
  // The request for the planner that goes with a refusal (kSwingToFailed), else kNone.
  msg::ReplanRequest request{};
};

// Concatenates consecutive transitions starting at t_start (the reference's t_sample). False
// (and out.valid = false) when empty, when a transition is not ok() or they are not consecutive.
// new_plan_at > 0: the transitions from that index on belong to a newer plan that goes on from
// the stance the earlier ones end at (a receding plan), numbered from its own stance 0; each run
// must be consecutive in its own plan's numbering.
bool assemble(std::span<const swing_to::TransitionResult> transitions, TimeNs t_start, const ReferenceConfig& cfg,
              msg::ReferenceTrajectory& out, AssemblyReport& report, std::size_t new_plan_at = 0) noexcept;

// The reference's contact schedule as the gait's external sequence (absolute seconds, the
// reference's clock): one mode per change of the knots' contact flags.
void contact_sequence(const msg::ReferenceTrajectory& ref, control::ContactSequence& out) noexcept;

// The reference's state at time t (s, absolute), linear between knots (what the MPC samples).
void reference_state(const msg::ReferenceTrajectory& ref, double t, swing_to::StateVector& x) noexcept;

class ReplanMonitor {
 public:
  explicit ReplanMonitor(const ReferenceConfig& cfg) : cfg_(cfg) {}
  // kReferenceCompleted once state.t_sample reaches the last knot (less the lead), kTipping when
  // the base tilts beyond max_tilt or leaves the reference by max_tilt_error / max_position_error.
  msg::ReplanRequest check(const msg::ReferenceTrajectory& ref, const msg::BaseState& state) const noexcept;

 private:
  ReferenceConfig cfg_;
};

}  // namespace quadpips::planning::reference
