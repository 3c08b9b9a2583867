#pragma once
// Recording at the HAL boundary: wraps any backend, forwards every call unchanged, and logs what
// crossed the boundary (each sensor snapshot, depth frame and ground truth handed out, each
// command written, each sync time) to a .qlog file (hal/log/log_format.hpp), so that a run in
// simulation or on the robot can be replayed deterministically through ReplayHal.
//
// Every record is stamped with the logical time of the sync() in effect when it crossed (and a
// per-stream sequence number); replay serves it at the same time.
//
// Real-time safe (modes kThreaded and kManual): after construction no call allocates, locks or
// does I/O on the calling thread; records go into preallocated lock-free SPSC rings (one per
// stream, so each stream may have its own producer thread, as the real-time executive's rate
// groups do) that a writer thread drains to the file. A full ring drops the record and counts
// it; the control loop never waits. kSynchronous writes each record at once from the calling
// thread (blocking I/O, never a drop): for the one-thread deterministic executive, where a
// complete log matters more than the tick's wall time.
#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "common/ring_buffer.hpp"
#include "hal/hal.hpp"
#include "hal/log/log_format.hpp"

namespace quadpips::hal {

struct RecordingOptions {
  enum class Mode : std::uint8_t {
    kThreaded,     // rings drained by a writer thread (robot, real-time executive)
    kSynchronous,  // written at once by the calling thread (deterministic executive, tests)
    kManual,       // rings drained only by flush() (an owner that picks when I/O happens; tests)
  };
  Mode mode = Mode::kThreaded;
  log::LogMeta meta{};  // robot, config text, seed; backend "" = the inner backend's name
  std::chrono::microseconds writer_period{2000};  // how often the writer thread looks at the rings
};

struct RecordingStats {
  std::array<std::uint64_t, log::kStreams> recorded{};  // records written to the file, per stream
  std::array<std::uint64_t, log::kStreams> dropped{};   // records lost to a full ring, per stream
  std::uint64_t bytes = 0;                              // file size so far (written by the writer)
  std::uint64_t write_errors = 0;
  std::uint64_t total_dropped() const;
};

class RecordingHal final : public Hal {
 public:
  // Ring capacities (records): about 4 s of 1 kHz streams, 8 depth frames (~10 MB).
  static constexpr std::size_t kSensorRing = 4096, kGroundTruthRing = 4096, kCommandRing = 4096, kSyncRing = 4096,
                               kDepthSlots = 8;

  // Start-up: creates `path` (and its folders), writes the header, allocates the rings and starts
  // the writer thread. Throws std::runtime_error naming the file when it cannot be created.
  RecordingHal(Hal& inner, const std::string& path, const RecordingOptions& opt = {});
  ~RecordingHal() override;  // stop()
  RecordingHal(const RecordingHal&) = delete;
  RecordingHal& operator=(const RecordingHal&) = delete;

  const char* backend() const override { return inner_.backend(); }
  bool read_sensors(msg::SensorSnapshot& out) override;
  bool read_depth(msg::DepthImage& out) override;
  void write_command(const msg::JointCommand& cmd) override;
  void sync(TimeNs t) override;
  bool ground_truth(msg::GroundTruth& out) override;
  HalCounters counters() const override { return inner_.counters(); }

  // kManual (and any mode, from a non-real-time thread while no writer thread runs): writes what
  // the rings hold. Returns the records written.
  std::size_t flush();
  // After the last call into the HAL: drains the rings, writes the end record (counters, drops)
  // and closes the file. Idempotent; the destructor calls it, so a RecordingHal must be stopped
  // or destroyed before the backend it wraps (it reads the inner counters for the end record).
  RecordingStats stop();
  RecordingStats stats() const;
  const std::string& path() const { return writer_.path(); }
  Hal& inner() { return inner_; }

 private:
  template <typename T>
  struct Stamped {
    TimeNs time;
    std::uint64_t index;
    T msg;
  };
  struct SyncEntry {
    TimeNs time;
    std::uint64_t index;
  };
  struct DepthSlot {
    TimeNs time = 0;
    std::uint64_t index = 0;
    std::size_t bytes = 0;
    msg::DepthImage image{};
  };
  struct Rings {
    SpscRing<SyncEntry, kSyncRing> sync;
    SpscRing<Stamped<msg::SensorSnapshot>, kSensorRing> sensors;
    SpscRing<Stamped<msg::GroundTruth>, kGroundTruthRing> ground_truth;
    SpscRing<Stamped<msg::JointCommand>, kCommandRing> command;
    // Depth frames are too large to travel by value: slots of a preallocated array, their indices
    // passed through two rings (filled: producer -> writer; free: writer -> producer).
    std::array<DepthSlot, kDepthSlots> depth_slots;
    SpscRing<std::uint32_t, kDepthSlots> depth_filled;
    SpscRing<std::uint32_t, kDepthSlots> depth_free;
  };

  TimeNs now() const { return last_sync_.load(std::memory_order_relaxed); }
  void count_written(log::Stream s, bool ok);
  void writer_loop();
  template <typename T, typename Ring>
  void record(Ring* ring, log::Stream s, log::RecordType type, const T& m);
  std::size_t drain();  // the rings' consumer: the writer thread, or the owner when there is none

  Hal& inner_;
  RecordingOptions opt_;
  log::LogWriter writer_;  // used by one thread at a time: the writer thread, or the owner
  std::unique_ptr<Rings> rings_;
  std::atomic<TimeNs> last_sync_{log::kBeforeFirstSync};
  std::array<std::uint64_t, log::kStreams> next_index_{};  // producer-owned, one per stream
  std::array<std::atomic<std::uint64_t>, log::kStreams> recorded_{};
  std::array<std::atomic<std::uint64_t>, log::kStreams> dropped_{};
  std::atomic<std::uint64_t> bytes_{0}, write_errors_{0};
  std::atomic<bool> running_{false};
  std::thread thread_;
  bool stopped_ = false;
  RecordingStats final_{};
};

}  // namespace quadpips::hal
