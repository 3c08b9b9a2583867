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
};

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
