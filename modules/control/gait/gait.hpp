#pragma once
// Gait schedule (Control II, item 1): which feet are in contact at any time, and where each leg is
// in its swing or stance phase. A periodic gait is a cycle of contact modes (config/gaits.yaml:
// stance, trot, standing trot - the authors' default - and static walk); an external contact
// sequence (the foothold planner's stances) replaces it for planned motion.
// Queries are allocation-free; the schedule is built at start-up.
#include <array>
#include <cstddef>
#include <string>

#include "common/msg/messages.hpp"

namespace quadpips::control {

using ContactFlags = std::array<bool, msg::kLegs>;  // LF, RF, LH, RH

// One contact mode of a cycle, active until `until` (s since the cycle started).
struct GaitMode {
  double until = 0.0;
  ContactFlags contact{};
};

struct Gait {
  static constexpr std::size_t kMaxModes = 16;
  std::string name;
  double period = 1.0;  // s
  std::array<GaitMode, kMaxModes> modes{};
  std::size_t count = 0;
};

// Phase of one leg at a time t.
struct LegPhase {
  bool contact = true;
  double phase = 0.0;       // progress through the current swing or stance, [0, 1)
  double duration = 0.0;    // s, of the current swing or stance
  double time_left = 0.0;   // s until it ends (lift-off for stance, touchdown for swing)
};

// A mode sequence with absolute start times (s), e.g. from a FootholdPlan: mode i holds on
// [start[i], start[i+1]); the last one holds forever.
struct ContactSequence {
  static constexpr std::size_t kMaxModes = 4 * msg::kMaxStances;
  std::array<double, kMaxModes> start{};
  std::array<ContactFlags, kMaxModes> contact{};
  std::size_t count = 0;
};

class GaitSchedule {
 public:
  // A periodic gait starting at t0 (s).
  GaitSchedule(const Gait& gait, double t0 = 0.0);
  // An external sequence (the planner's); the periodic gait no longer applies.
  void set_sequence(const ContactSequence& seq);
  void set_gait(const Gait& gait, double t0);
  // Ends the walk at t (an operator stop): the legs in swing finish their swing as scheduled,
  // then every foot stays down; no leg in stance lifts again. Returns when all feet are down.
  double stand_after_swings(double t) noexcept;

  ContactFlags contact(double t) const noexcept;
  LegPhase leg_phase(std::size_t leg, double t) const noexcept;
  // Fills `out` with the contact flags at t0 + k dt for k = 0..n-1 (the MPC's horizon).
  void contacts_over(double t0, double dt, std::size_t n, ContactFlags* out) const noexcept;
  bool periodic() const { return seq_.count == 0; }
  const Gait& gait() const { return gait_; }

 private:
  // Mode boundaries around t for the periodic gait: [begin, end) containing t, and its flags.
  void mode_at(double t, double& begin, double& end, ContactFlags& flags, std::size_t& index) const noexcept;
  Gait gait_;
  double t0_ = 0.0;
  ContactSequence seq_{};
};

// Reads config/gaits.yaml (documented in config/README-gaits.md); `name` selects one gait.
// Throws config::ConfigError on a bad file (modes must be increasing, end at the period, and
// leave at least two feet on the ground).
Gait load_gait(const std::string& yaml_path, const std::string& name);

}  // namespace quadpips::control
