#pragma once
// The HAL's `go2` backend: a Unitree Go2 over its low-level DDS topics, with Fast DDS
// (docs/architecture.md section 6, "Robot links"; layout and CRC in go2_protocol.hpp). The robot runs
// CycloneDDS; both speak RTPS, tested against a Cyclone peer in tests/hal/go2.
//
//   rt/lowstate (LowState_, ~500 Hz from the robot) -> DataReader listener, in a Fast DDS receive
//       thread: take into a preallocated sample, convert to the C layout, decode and validate
//       (head, CRC, NaN, plausibility; a bad message is counted in bad_messages and dropped), push
//       into an SpscRing of SensorSnapshots. read_sensors (control thread) drains it and returns
//       the newest.
//   write_command -> check (hal/driver) -> encode (CRC) -> DataWriter rt/lowcmd, at most at
//       `command_rate_hz`. A refused command is counted; the previous good one stands and keeps
//       being sent (a passive one if none was good yet).
//
// Stamps: SensorSnapshot.t_sample is the reception time, on the executive's logical clock once
// sync() has been called (LogicalEpoch), CLOCK_MONOTONIC before. seq is the robot writer's RTPS
// sequence number: a gap means a sample lost on the wire or dropped as bad.
//
// Allocation (measured with AllocationCounter in tests/hal/go2/go2_hal_test.cpp):
//   - construction and destruction allocate (participant, entities, Fast DDS threads): start-up.
//   - read_sensors, sync, counters: never allocate, lock or throw (an SpscRing pop).
//   - write_command: our part is allocation-free; it ends in DataWriter::write (synchronous
//     publish, preallocated history of 1, best effort). Measured: 0 allocations in 500 calls once
//     discovery has settled, but the first write after a discovery change (a peer joining, its
//     initial announcements over the first ~0.5 s) allocated once (20 bytes) inside Fast DDS.
//     This is Fast DDS 2.9.1's observed behaviour, not a documented guarantee; DataWriter::write
//     also takes Fast DDS's internal mutexes (shared with its discovery and receive threads).
//   - the listener (a Fast DDS receive thread, not ours to schedule): take_next_sample into the
//     preallocated sample, decode, push: 0 allocations per sample measured. It takes a
//     producer-side mutex, never taken by the control thread, because Fast DDS may call it from
//     more than one receive thread (the SpscRing has one producer).
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/config/config.hpp"
#include "common/ring_buffer.hpp"
#include "hal/driver/command_limits.hpp"
#include "hal/driver/logical_epoch.hpp"
#include "hal/go2/go2_protocol.hpp"
#include "hal/hal.hpp"

namespace quadpips::hal {

struct Go2Config {
  int domain = 0;                       // the robot's DDS domain
  std::vector<std::string> interfaces;  // IPv4 addresses or interface names; empty: all
  std::vector<std::string> peers;       // unicast discovery peers (IPv4); empty: multicast only
  double command_rate_hz = 500.0;       // rt/lowcmd publish rate cap; 0: every write_command
  std::string lowcmd_topic = "rt/lowcmd";
  std::string lowstate_topic = "rt/lowstate";
  CommandLimits limits{};
  go2::StateCheck state_check{};  // q_lo / q_hi default to limits' q_min / q_max
};

// Reads the `go2:` section (keys in hal/go2/README.md). Throws config::ConfigError.
Go2Config read_go2_config(const config::Node& go2_section);

// Link statistics beyond HalCounters.
struct Go2Stats {
  std::uint64_t published = 0;                                               // LowCmds written to DDS
  std::uint64_t publish_errors = 0;                                          // DataWriter::write refused
  std::uint64_t bad_head = 0, bad_crc = 0, non_finite = 0, implausible = 0;  // bad_messages by cause
  std::uint64_t ring_overflows = 0;  // snapshots dropped: the control thread did not read
  int lowcmd_readers = 0;            // matched readers of rt/lowcmd (the robot)
  int lowstate_writers = 0;          // matched writers of rt/lowstate
  CommandCheck last_rejection = CommandCheck::kOk;
};

class Go2Hal final : public Hal {
 public:
  // Creates the participant and endpoints; throws std::runtime_error naming what failed.
  explicit Go2Hal(const Go2Config& cfg);
  ~Go2Hal() override;
  Go2Hal(const Go2Hal&) = delete;
  Go2Hal& operator=(const Go2Hal&) = delete;

  const char* backend() const override { return "go2"; }
  bool read_sensors(msg::SensorSnapshot& out) override;
  bool read_depth(msg::DepthImage& /*out*/) override { return false; }  // cameras: hal/camera
  void write_command(const msg::JointCommand& cmd) override;
  void sync(TimeNs t) override { epoch_.observe(t); }
  HalCounters counters() const override;

  Go2Stats stats() const;  // not real-time (queries matched status)
  const Go2Config& config() const { return cfg_; }

  struct Dds;  // Fast DDS entities (go2_hal.cpp)

  // Test seam: called on the listener thread around each on_data_available (allocation probes).
  struct ListenerProbe {
    virtual ~ListenerProbe() = default;
    virtual void enter() noexcept = 0;
    virtual void leave(std::uint64_t samples) noexcept = 0;
  };
  void set_listener_probe(ListenerProbe* p) { probe_.store(p, std::memory_order_release); }

 private:
  friend struct Dds;
  void on_state(const go2::LowStateC& layout, std::uint64_t seq, TimeNs t_rx) noexcept;  // listener thread
  void publish_if_due() noexcept;

  Go2Config cfg_;
  go2::StateDecoder decoder_;  // listener thread only
  SpscRing<msg::SensorSnapshot, 16> ring_;
  LogicalEpoch epoch_;
  std::atomic<ListenerProbe*> probe_{nullptr};

  // Control-thread state.
  go2::LowCmdC cmd_layout_{};  // the command being sent (last good, or passive)
  TimeNs period_ns_ = 0;
  TimeNs next_publish_ = 0;
  CommandCheck last_rejection_ = CommandCheck::kOk;

  // Counters written by either thread.
  std::atomic<std::uint64_t> snapshots_{0}, stale_reads_{0}, commands_{0}, rejected_{0};
  std::atomic<std::uint64_t> published_{0}, publish_errors_{0};
  std::atomic<std::uint64_t> bad_head_{0}, bad_crc_{0}, non_finite_{0}, implausible_{0}, overflows_{0};

  std::unique_ptr<Dds> dds_;  // last: torn down first
};

// The backend from the `go2:` config section (the value of the stack's `go2:` key).
std::unique_ptr<Hal> make_go2_hal(const config::Node& go2_section);
std::unique_ptr<Go2Hal> make_go2_hal(const Go2Config& cfg);

}  // namespace quadpips::hal
