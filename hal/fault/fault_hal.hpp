#pragma once
// Fault injection at the HAL boundary: wraps any backend and corrupts what it delivers at given
// logical times, so the monitor's degradation path (hold stance, then damp) can be exercised in
// simulation and replay exactly as a sensor or link failure would look to the control code.
// Faults: a NaN joint reading, a frozen IMU (the same sample repeated), missing snapshots (the
// link goes silent), and a corrupted depth frame (NaN and garbage pixels).
#include <array>
#include <cstddef>
#include <memory>

#include "hal/hal.hpp"

namespace quadpips::hal {

struct Fault {
  enum class Kind : std::uint8_t { kNanJoint, kFrozenImu, kDropSnapshots, kCorruptDepth };
  Kind kind = Kind::kNanJoint;
  TimeNs start = 0;     // logical time it begins
  TimeNs duration = 0;  // how long it lasts
  int joint = 0;        // kNanJoint: which joint (0..11)
};

class FaultInjectionHal final : public Hal {
 public:
  static constexpr std::size_t kMaxFaults = 16;
  explicit FaultInjectionHal(Hal& inner) : inner_(inner) {}

  // Start-up only; returns false when the fault table is full.
  bool add(const Fault& f);

  const char* backend() const override { return inner_.backend(); }
  bool read_sensors(msg::SensorSnapshot& out) override;
  bool read_depth(msg::DepthImage& out) override;
  void write_command(const msg::JointCommand& cmd) override { inner_.write_command(cmd); }
  void sync(TimeNs t) override {
    now_ = t;
    inner_.sync(t);
  }
  bool ground_truth(msg::GroundTruth& out) override { return inner_.ground_truth(out); }
  // What the stack saw: a withheld snapshot is a stale read, not a snapshot handed out.
  HalCounters counters() const override {
    HalCounters c = inner_.counters();
    c.snapshots -= withheld_;
    c.stale_reads += withheld_;
    return c;
  }

  std::uint64_t injected() const { return injected_; }

 private:
  bool active(Fault::Kind k, const Fault** which = nullptr) const;
  Hal& inner_;
  std::array<Fault, kMaxFaults> faults_{};
  std::size_t n_ = 0;
  TimeNs now_ = 0;
  msg::ImuSample frozen_{};
  bool have_frozen_ = false;
  std::uint64_t injected_ = 0;
  std::uint64_t withheld_ = 0;  // snapshots drop_snapshots kept from the stack
};

}  // namespace quadpips::hal
