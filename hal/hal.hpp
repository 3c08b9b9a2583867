#pragma once
// The one hardware abstraction (docs/architecture.md section 1). Robot drivers (Go2 over Fast DDS,
// actuators over SocketCAN), the deterministic MuJoCo simulation and log replay are siblings
// behind this interface; control code cannot tell them apart (ArduPilot's SITL, PX4's simulated
// sensors). The backend is chosen by the stack configuration (`hal:` key).
//
// Real-time contract: read_sensors, read_depth, write_command and sync never allocate, lock or
// throw; a malformed input from the hardware is counted in HalCounters and dropped.
#include <cstdint>
#include <memory>
#include <string>

#include "common/clock.hpp"
#include "common/msg/messages.hpp"

namespace quadpips::hal {

struct HalCounters {
  std::uint64_t snapshots = 0;       // sensor snapshots delivered
  std::uint64_t stale_reads = 0;     // read_sensors found nothing new
  std::uint64_t depth_frames = 0;    // depth frames delivered
  std::uint64_t dropped_frames = 0;  // frames lost (pool exhausted, malformed, late)
  std::uint64_t bad_messages = 0;    // malformed input from the wire (CRC, size, NaN, ...)
  std::uint64_t commands = 0;        // commands written
  std::uint64_t rejected_commands = 0;  // commands refused (non-finite values, out of limits)
};

class Hal {
 public:
  virtual ~Hal() = default;
  virtual const char* backend() const = 0;  // "sim", "go2", "can", "replay"

  // Newest proprioceptive snapshot. Returns false when nothing new arrived since the last call
  // (`out` untouched): the caller decides when data is stale.
  virtual bool read_sensors(msg::SensorSnapshot& out) = 0;

  // Newest depth frame, if one arrived since the last call, written into `out` (a frame-pool slot
  // the caller owns). Returns false when there is none.
  virtual bool read_depth(msg::DepthImage& out) = 0;

  // Joint command to the actuators. Non-finite values are rejected (counted) and the previous
  // safe command stands.
  virtual void write_command(const msg::JointCommand& cmd) = 0;

  // Lock-step hook, called by the executive once per base tick before any task: a deterministic
  // backend (simulation, replay) advances its world to logical time t; hardware returns at once.
  virtual void sync(TimeNs t) = 0;

  // Ground truth where the backend has it (simulation); false on hardware.
  virtual bool ground_truth(msg::GroundTruth& /*out*/) { return false; }

  virtual HalCounters counters() const = 0;
};

}  // namespace quadpips::hal
