#pragma once
// The HAL's `replay` backend: serves a recorded .qlog (RecordingHal) by logical time, so the
// stack re-runs a recorded run open-loop and deterministically.
//
// After sync(t), read_sensors / read_depth / ground_truth hand out the recorded records stamped
// at or before t, one per call, in the recorded order: a caller that calls as the recorded stack
// did gets exactly what it got then. Where the caller fell behind (records of an older tick never
// read while a newer tick's are due), the older ones are skipped, as a live backend offers only
// the newest (counted in dropped_frames and ReplayReport::skipped).
//
// write_command is the check: each command is compared, field by field and bit for bit, with the
// recorded command of the same tick (the n-th written in a tick with the n-th recorded in it).
// Counts matches and mismatches; a recorded command never written is `missing`, one written where
// none was recorded is `unexpected`; the first mismatch (time, field, joint, both values) is kept.
//
// Loading maps the file and indexes every record (start-up; allocates). A bad header or corrupt
// record throws log::LogError ("<file>: byte offset <n>: <what>: expected ..., found ...");
// a truncated tail is not an error: truncation() says where, and what came before replays.
// After loading no call allocates, locks or throws.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hal/hal.hpp"
#include "hal/log/log_format.hpp"

namespace quadpips::hal {

struct CommandMismatch {
  TimeNs time = 0;         // the tick (sync time) of the command
  std::uint64_t index = 0;  // the recorded command's sequence number (missing, mismatch)
  const char* field = "";  // t_sample | mode | q | dq | kp | kd | tau_ff | missing | unexpected
  int joint = -1;          // 0..11 for the joint arrays, else -1
  double recorded = 0, replayed = 0;  // the differing values (t_sample and mode as numbers)
};

struct ReplayReport {
  std::uint64_t commands_written = 0;  // write_command calls
  std::uint64_t matches = 0;           // bit-identical to the recorded command of that tick
  std::uint64_t mismatches = 0;        // differing + missing + unexpected
  std::uint64_t differing = 0;
  std::uint64_t missing = 0;           // recorded, never written (tick passed)
  std::uint64_t unexpected = 0;        // written, none recorded at that tick
  bool have_first = false;
  CommandMismatch first{};
  std::uint64_t sensors = 0, depth = 0, ground_truth = 0;  // records served
  std::uint64_t skipped = 0;           // records passed over (caller read less often)
  std::uint64_t recording_gaps = 0;    // records the recorder itself dropped (index gaps)
  bool identical() const { return mismatches == 0 && commands_written > 0; }
  std::string summary() const;  // one line per fact, for `quadpips replay`
};

class ReplayHal final : public Hal {
 public:
  explicit ReplayHal(const std::string& path);  // throws log::LogError

  const char* backend() const override { return "replay"; }
  bool read_sensors(msg::SensorSnapshot& out) override;
  bool read_depth(msg::DepthImage& out) override;
  void write_command(const msg::JointCommand& cmd) override;
  void sync(TimeNs t) override;
  bool ground_truth(msg::GroundTruth& out) override;
  HalCounters counters() const override { return counters_; }

  const log::LogHeader& header() const { return reader_.header(); }
  const std::string& path() const { return reader_.path(); }
  const std::string& truncation() const { return reader_.truncation(); }  // "" if whole
  bool complete() const { return reader_.complete(); }                    // ends on its end record
  const log::EndRecord& end() const { return reader_.end(); }
  std::uint64_t recorded(log::Stream s) const;  // records of that stream in the file
  // First and last recorded sync times (kBeforeFirstSync when the log has none): a replay runs
  // the ticks first_time()..last_time().
  TimeNs first_time() const { return first_time_; }
  TimeNs last_time() const { return last_time_; }
  TimeNs now() const { return now_; }

  // The comparison so far; recorded commands at or before now() still unwritten count as missing.
  ReplayReport report() const;

 private:
  struct StreamCursor {
    std::vector<std::uint32_t> records;  // indices into reader_.records(), in file order
    std::size_t next = 0;
  };
  const log::RecordRef* serve(StreamCursor& c);
  void mismatch(const CommandMismatch& m);
  void account_missing_before(TimeNs t);

  log::LogReader reader_;
  StreamCursor sensors_, depth_, ground_truth_, commands_;
  std::uint64_t syncs_ = 0;
  TimeNs first_time_ = log::kBeforeFirstSync, last_time_ = log::kBeforeFirstSync;
  TimeNs now_ = log::kBeforeFirstSync;
  HalCounters counters_{};
  ReplayReport report_{};
};

std::unique_ptr<ReplayHal> make_replay_hal(const std::string& path);

}  // namespace quadpips::hal
