#include "hal/log/replay_hal.hpp"

#include <algorithm>
#include <bit>
#include <cstring>
#include <sstream>

namespace quadpips::hal {

using log::RecordRef;
using log::RecordType;

namespace {

// Field by field, bit for bit (padding bytes are not compared; -0.0 differs from 0.0, a NaN
// equals only the same NaN). Returns false with the first difference in `m`.
bool same_command(const msg::JointCommand& rec, const msg::JointCommand& out, CommandMismatch& m) {
  if (rec.t_sample != out.t_sample) {
    m.field = "t_sample";
    m.recorded = static_cast<double>(rec.t_sample);
    m.replayed = static_cast<double>(out.t_sample);
    return false;
  }
  if (rec.mode != out.mode) {
    m.field = "mode";
    m.recorded = static_cast<double>(static_cast<int>(rec.mode));
    m.replayed = static_cast<double>(static_cast<int>(out.mode));
    return false;
  }
  const std::array<std::pair<const char*, const msg::Joints msg::JointCommand::*>, 5> fields{
      {{"q", &msg::JointCommand::q},
       {"dq", &msg::JointCommand::dq},
       {"kp", &msg::JointCommand::kp},
       {"kd", &msg::JointCommand::kd},
       {"tau_ff", &msg::JointCommand::tau_ff}}};
  for (std::size_t j = 0; j < msg::kJoints; ++j) {
    for (const auto& [name, f] : fields) {
      const double a = (rec.*f)[j], b = (out.*f)[j];
      if (std::bit_cast<std::uint64_t>(a) != std::bit_cast<std::uint64_t>(b)) {
        m.field = name;
        m.joint = static_cast<int>(j);
        m.recorded = a;
        m.replayed = b;
        return false;
      }
    }
  }
  return true;
}

template <typename T>
void copy_payload(const RecordRef& r, T& out) {
  std::memcpy(static_cast<void*>(&out), r.payload, sizeof(T));
}

}  // namespace

std::string ReplayReport::summary() const {
  std::ostringstream o;
  o << "commands: written " << commands_written << ", identical " << matches << ", mismatches " << mismatches
    << " (differing " << differing << ", missing " << missing << ", unexpected " << unexpected << ")\n";
  if (have_first) {
    o << "first mismatch: t=" << (first.time == log::kBeforeFirstSync ? 0.0 : to_seconds(first.time)) << " s, "
      << first.field;
    if (first.joint >= 0) o << " joint " << first.joint;
    if (std::strcmp(first.field, "missing") != 0 && std::strcmp(first.field, "unexpected") != 0) {
      o.precision(17);
      o << ": recorded " << first.recorded << ", replayed " << first.replayed;
    }
    o << "\n";
  }
  o << "served: sensors " << sensors << ", depth " << depth << ", ground truth " << ground_truth << ", skipped "
    << skipped << "; records the recorder dropped: " << recording_gaps << "\n";
  return o.str();
}

ReplayHal::ReplayHal(const std::string& path) : reader_(path) {
  const auto& recs = reader_.records();
  std::array<std::uint64_t, log::kStreams> expect{};
  for (std::size_t i = 0; i < recs.size(); ++i) {
    const RecordRef& r = recs[i];
    StreamCursor* c = nullptr;
    log::Stream s = log::Stream::kSync;
    switch (r.type) {
      case RecordType::kSync:
        if (syncs_++ == 0) first_time_ = r.time;
        last_time_ = std::max(last_time_, r.time);
        break;
      case RecordType::kSensors: c = &sensors_; s = log::Stream::kSensors; break;
      case RecordType::kDepth: c = &depth_; s = log::Stream::kDepth; break;
      case RecordType::kGroundTruth: c = &ground_truth_; s = log::Stream::kGroundTruth; break;
      case RecordType::kCommand: c = &commands_; s = log::Stream::kCommand; break;
      case RecordType::kEnd: break;
    }
    const auto k = static_cast<std::size_t>(s);
    if (r.index > expect[k]) report_.recording_gaps += r.index - expect[k];
    expect[k] = r.index + 1;
    if (c != nullptr) c->records.push_back(static_cast<std::uint32_t>(i));
  }
}

std::uint64_t ReplayHal::recorded(log::Stream s) const {
  switch (s) {
    case log::Stream::kSync: return syncs_;
    case log::Stream::kSensors: return sensors_.records.size();
    case log::Stream::kDepth: return depth_.records.size();
    case log::Stream::kGroundTruth: return ground_truth_.records.size();
    case log::Stream::kCommand: return commands_.records.size();
  }
  return 0;
}

const RecordRef* ReplayHal::serve(StreamCursor& c) {
  const auto& recs = reader_.records();
  const std::size_t n = c.records.size();
  if (c.next >= n || recs[c.records[c.next]].time > now_) return nullptr;
  // The newest tick due: skip what older ticks left unread.
  std::size_t last = c.next;
  while (last + 1 < n && recs[c.records[last + 1]].time <= now_) ++last;
  const TimeNs newest = recs[c.records[last]].time;
  std::size_t first = c.next;
  if (recs[c.records[first]].time != newest) {
    first = last;
    while (first > c.next && recs[c.records[first - 1]].time == newest) --first;
    const std::uint64_t skipped = first - c.next;
    report_.skipped += skipped;
    counters_.dropped_frames += skipped;
  }
  c.next = first + 1;
  return &recs[c.records[first]];
}

bool ReplayHal::read_sensors(msg::SensorSnapshot& out) {
  const RecordRef* r = serve(sensors_);
  if (r == nullptr) {
    ++counters_.stale_reads;
    return false;
  }
  copy_payload(*r, out);
  ++counters_.snapshots;
  ++report_.sensors;
  return true;
}

bool ReplayHal::read_depth(msg::DepthImage& out) {
  const RecordRef* r = serve(depth_);
  if (r == nullptr) return false;
  std::memcpy(static_cast<void*>(&out), r->payload, r->payload_size);
  const std::size_t used = (r->payload_size - log::kDepthPrefix) / sizeof(float);
  std::fill(out.depth.begin() + static_cast<std::ptrdiff_t>(used), out.depth.end(), 0.0f);
  ++counters_.depth_frames;
  ++report_.depth;
  return true;
}

bool ReplayHal::ground_truth(msg::GroundTruth& out) {
  const RecordRef* r = serve(ground_truth_);
  if (r == nullptr) return false;
  copy_payload(*r, out);
  ++report_.ground_truth;
  return true;
}

void ReplayHal::mismatch(const CommandMismatch& m) {
  ++report_.mismatches;
  if (!report_.have_first) {
    report_.have_first = true;
    report_.first = m;
  }
}

void ReplayHal::account_missing_before(TimeNs t) {
  const auto& recs = reader_.records();
  while (commands_.next < commands_.records.size() && recs[commands_.records[commands_.next]].time < t) {
    const RecordRef& r = recs[commands_.records[commands_.next++]];
    ++report_.missing;
    CommandMismatch m;
    m.time = r.time;
    m.index = r.index;
    m.field = "missing";
    mismatch(m);
  }
}

void ReplayHal::sync(TimeNs t) {
  account_missing_before(t);  // the ticks before t are over: what they did not write is missing
  now_ = t;
}

void ReplayHal::write_command(const msg::JointCommand& cmd) {
  ++counters_.commands;
  ++report_.commands_written;
  account_missing_before(now_);
  const auto& recs = reader_.records();
  if (commands_.next < commands_.records.size() && recs[commands_.records[commands_.next]].time == now_) {
    const RecordRef& r = recs[commands_.records[commands_.next++]];
    msg::JointCommand rec;
    copy_payload(r, rec);
    CommandMismatch m;
    m.time = now_;
    m.index = r.index;
    if (same_command(rec, cmd, m)) {
      ++report_.matches;
    } else {
      ++report_.differing;
      mismatch(m);
    }
    return;
  }
  ++report_.unexpected;
  CommandMismatch m;
  m.time = now_;
  m.field = "unexpected";
  mismatch(m);
}

ReplayReport ReplayHal::report() const {
  ReplayReport r = report_;
  const auto& recs = reader_.records();
  for (std::size_t i = commands_.next; i < commands_.records.size(); ++i) {
    const RecordRef& c = recs[commands_.records[i]];
    if (c.time > now_) break;
    ++r.missing;
    ++r.mismatches;
    if (!r.have_first) {
      r.have_first = true;
      r.first.time = c.time;
      r.first.index = c.index;
      r.first.field = "missing";
    }
  }
  return r;
}

std::unique_ptr<ReplayHal> make_replay_hal(const std::string& path) { return std::make_unique<ReplayHal>(path); }

}  // namespace quadpips::hal
