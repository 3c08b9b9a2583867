#include "hal/log/recording_hal.hpp"

#include <cstring>

namespace quadpips::hal {

using log::RecordType;
using log::Stream;

namespace {
constexpr std::size_t idx(Stream s) { return static_cast<std::size_t>(s); }
}  // namespace

std::uint64_t RecordingStats::total_dropped() const {
  std::uint64_t n = 0;
  for (const auto d : dropped) n += d;
  return n;
}

RecordingHal::RecordingHal(Hal& inner, const std::string& path, const RecordingOptions& opt)
    : inner_(inner), opt_(opt) {
  log::LogMeta meta = opt.meta;
  if (meta.backend.empty()) meta.backend = inner.backend();
  writer_.open(path, meta);
  bytes_.store(writer_.bytes());
  if (opt_.mode != RecordingOptions::Mode::kSynchronous) {
    rings_ = std::make_unique<Rings>();
    for (std::uint32_t i = 0; i < kDepthSlots; ++i) rings_->depth_free.try_push(i);
  }
  if (opt_.mode == RecordingOptions::Mode::kThreaded) {
    running_.store(true);
    thread_ = std::thread([this] { writer_loop(); });
  }
}

RecordingHal::~RecordingHal() { stop(); }

void RecordingHal::count_written(Stream s, bool ok) {
  if (ok) {
    recorded_[idx(s)].fetch_add(1, std::memory_order_relaxed);
  } else {
    write_errors_.fetch_add(1, std::memory_order_relaxed);
  }
  bytes_.store(writer_.bytes(), std::memory_order_relaxed);
}

template <typename T, typename Ring>
void RecordingHal::record(Ring* ring, Stream s, RecordType type, const T& m) {
  const std::uint64_t index = next_index_[idx(s)]++;
  if (ring == nullptr) {  // kSynchronous
    count_written(s, writer_.write(type, now(), index, &m, sizeof m));
    return;
  }
  if (!ring->try_push(Stamped<T>{now(), index, m})) dropped_[idx(s)].fetch_add(1, std::memory_order_relaxed);
}

bool RecordingHal::read_sensors(msg::SensorSnapshot& out) {
  if (!inner_.read_sensors(out)) return false;
  record(rings_ ? &rings_->sensors : nullptr, Stream::kSensors, RecordType::kSensors, out);
  return true;
}

bool RecordingHal::ground_truth(msg::GroundTruth& out) {
  if (!inner_.ground_truth(out)) return false;
  record(rings_ ? &rings_->ground_truth : nullptr, Stream::kGroundTruth, RecordType::kGroundTruth, out);
  return true;
}

void RecordingHal::write_command(const msg::JointCommand& cmd) {
  record(rings_ ? &rings_->command : nullptr, Stream::kCommand, RecordType::kCommand, cmd);
  inner_.write_command(cmd);
}

void RecordingHal::sync(TimeNs t) {
  last_sync_.store(t, std::memory_order_relaxed);
  const std::uint64_t index = next_index_[idx(Stream::kSync)]++;
  if (opt_.mode == RecordingOptions::Mode::kSynchronous) {
    count_written(Stream::kSync, writer_.write(RecordType::kSync, t, index, nullptr, 0));
  } else if (!rings_->sync.try_push(SyncEntry{t, index})) {
    dropped_[idx(Stream::kSync)].fetch_add(1, std::memory_order_relaxed);
  }
  inner_.sync(t);
}

bool RecordingHal::read_depth(msg::DepthImage& out) {
  if (!inner_.read_depth(out)) return false;
  const std::uint64_t index = next_index_[idx(Stream::kDepth)]++;
  const std::size_t bytes = log::depth_payload_size(out);
  if (bytes == 0) {  // a frame no log can hold (width/height out of range): not recordable
    dropped_[idx(Stream::kDepth)].fetch_add(1, std::memory_order_relaxed);
    return true;
  }
  if (opt_.mode == RecordingOptions::Mode::kSynchronous) {
    count_written(Stream::kDepth, writer_.write(RecordType::kDepth, now(), index, &out, bytes));
    return true;
  }
  std::uint32_t slot = 0;
  if (!rings_->depth_free.try_pop(slot)) {
    dropped_[idx(Stream::kDepth)].fetch_add(1, std::memory_order_relaxed);
    return true;
  }
  DepthSlot& d = rings_->depth_slots[slot];
  d.time = now();
  d.index = index;
  d.bytes = bytes;
  std::memcpy(static_cast<void*>(&d.image), &out, bytes);  // the header and the used pixels only
  rings_->depth_filled.try_push(slot);                      // cannot fail: kDepthSlots indices exist
  return true;
}

std::size_t RecordingHal::flush() {
  if (thread_.joinable()) return 0;  // the writer thread is the rings' one consumer
  return drain();
}

std::size_t RecordingHal::drain() {
  if (!rings_) return 0;
  Rings& r = *rings_;
  std::size_t n = 0;
  {
    SyncEntry e{};
    while (r.sync.try_pop(e)) {
      count_written(Stream::kSync, writer_.write(RecordType::kSync, e.time, e.index, nullptr, 0));
      ++n;
    }
  }
  {
    Stamped<msg::SensorSnapshot> e{};
    while (r.sensors.try_pop(e)) {
      count_written(Stream::kSensors, writer_.write(RecordType::kSensors, e.time, e.index, &e.msg, sizeof e.msg));
      ++n;
    }
  }
  {
    Stamped<msg::GroundTruth> e{};
    while (r.ground_truth.try_pop(e)) {
      count_written(Stream::kGroundTruth,
                    writer_.write(RecordType::kGroundTruth, e.time, e.index, &e.msg, sizeof e.msg));
      ++n;
    }
  }
  {
    Stamped<msg::JointCommand> e{};
    while (r.command.try_pop(e)) {
      count_written(Stream::kCommand, writer_.write(RecordType::kCommand, e.time, e.index, &e.msg, sizeof e.msg));
      ++n;
    }
  }
  std::uint32_t slot = 0;
  while (r.depth_filled.try_pop(slot)) {
    const DepthSlot& d = r.depth_slots[slot];
    count_written(Stream::kDepth, writer_.write(RecordType::kDepth, d.time, d.index, &d.image, d.bytes));
    r.depth_free.try_push(slot);
    ++n;
  }
  return n;
}

void RecordingHal::writer_loop() {
  // The rings' one consumer while it runs. Polling (no condition variable) keeps the producers
  // free of any system call.
  while (running_.load(std::memory_order_acquire)) {
    if (drain() == 0) std::this_thread::sleep_for(opt_.writer_period);
  }
}

RecordingStats RecordingHal::stats() const {
  if (stopped_) return final_;
  RecordingStats s;
  for (std::size_t i = 0; i < log::kStreams; ++i) {
    s.recorded[i] = recorded_[i].load(std::memory_order_relaxed);
    s.dropped[i] = dropped_[i].load(std::memory_order_relaxed);
  }
  s.bytes = bytes_.load(std::memory_order_relaxed);
  s.write_errors = write_errors_.load(std::memory_order_relaxed);
  return s;
}

RecordingStats RecordingHal::stop() {
  if (stopped_) return final_;
  if (thread_.joinable()) {
    running_.store(false);
    thread_.join();
  }
  drain();
  log::EndRecord end;
  end.inner = inner_.counters();
  const RecordingStats s = stats();
  end.recorded = s.recorded;
  end.dropped = s.dropped;
  end.write_errors = s.write_errors;
  if (!writer_.write(RecordType::kEnd, now(), 0, &end, sizeof end)) write_errors_.fetch_add(1);
  writer_.close();
  if (writer_.errors() > write_errors_.load()) write_errors_.store(writer_.errors());
  bytes_.store(writer_.bytes());
  final_ = stats();
  stopped_ = true;
  return final_;
}

}  // namespace quadpips::hal
