#pragma once
// Tracking trace (`trace: true` in the stack YAML, or `quadpips run --trace`): per MPC update,
// what the MPC saw (the base state) against what it tracked (the reference's torso at that time)
// and the contacts it planned with, so that a fall can be read back to where tracking first went
// wrong. Samples go into a buffer sized at start-up: record() allocates nothing, locks nothing and
// drops (and counts) what does not fit. write_csv() runs after the run, with the report.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace quadpips::app {

struct TrackingSample {
  double t = 0;                       // s, the state's sample time
  std::array<double, 3> base{};       // m, world
  std::array<double, 3> rpy{};        // rad, roll pitch yaw of the base (Z-Y-X)
  bool on_reference = false;          // tracking a swing-TO reference (else standing or on a twist)
  std::array<double, 3> reference{};  // m, the reference's torso at t (0 when not on one)
  std::array<bool, 4> contact{};      // the MPC's first-knot contacts, legs LF RF LH RH
  double violation = 0;               // the MPC update's constraint violation
  double step = 0;                    // the MPC update's accepted line-search step (0: rejected)
  // What the MPC planned from that state, kLookahead later: its base (what the WBC will track
  // then) against the reference's torso then; a plan that already leaves the reference is the
  // MPC's doing, a robot that leaves the plan the WBC's (or the model's).
  std::array<double, 3> plan_ahead{};       // m, world
  std::array<double, 3> reference_ahead{};  // m, world (0 when not on a reference)
  std::array<double, 4> force_z{};          // N, the MPC's first-knot vertical contact forces
  // Where the support is: the centre of mass (the MPC's model at the measured state) and the
  // foot centres, world; with two feet down the CoM must stay over the line between them.
  std::array<double, 3> com{};
  std::array<std::array<double, 3>, 4> feet{};
  // The centre of mass of the whole robot at the measured joints (the rigid-body model), which
  // the MPC's single rigid body places at its nominal posture's.
  std::array<double, 3> com_full{};
  // The same for the reference at t (0 when not on one): the CoM and feet it planned.
  std::array<double, 3> reference_com{};
  std::array<double, 3> reference_vcom{};  // m/s, the reference's CoM velocity at t
  std::array<std::array<double, 3>, 4> reference_feet{};
  // The joint torques the newest snapshot measured (N m, legs LF RF LH RH, hip abduction, hip
  // flexion, knee): a stance leg at its effort limit cannot give the force the MPC planned.
  std::array<double, 12> tau{};
  // The joint rates the newest snapshot measured, the MPC's first-knot joint-velocity input and
  // the reference's (rad/s, the same order): which one a joint-velocity trigger follows.
  std::array<double, 12> dq{};
  std::array<double, 12> mpc_dq{};
  std::array<double, 12> reference_dq{};  // the reference's joint rates at t (central difference)
  // The joint angles the newest snapshot measured and the reference's at t (rad): a leg at its
  // limit (a straight knee) cannot follow a base that moves away from its foot.
  std::array<double, 12> q{};
  std::array<double, 12> reference_q{};
};

inline constexpr double kLookahead = 0.1;  // s
inline constexpr double kRateStep = 0.004;  // s, the central difference of the reference's joint rates

class TrackingTrace {
 public:
  explicit TrackingTrace(std::size_t capacity);
  void record(const TrackingSample& s) noexcept;
  std::size_t size() const { return size_; }
  std::uint64_t dropped() const { return dropped_; }
  const TrackingSample& operator[](std::size_t i) const { return samples_[i]; }
  // One header line, then one line per sample; throws std::runtime_error naming the file.
  void write_csv(const std::string& path) const;

 private:
  std::vector<TrackingSample> samples_;
  std::size_t size_ = 0;
  std::uint64_t dropped_ = 0;
};

}  // namespace quadpips::app
