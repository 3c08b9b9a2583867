// hal/log: the .qlog format. Every record type survives a record -> replay round trip bit for
// bit (in each recording mode); a bad or truncated file is refused with the file, the byte
// offset and what was expected, and a truncated tail still replays what came before it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <thread>

#include "hal/log/log_format.hpp"
#include "hal/log/recording_hal.hpp"
#include "hal/log/replay_hal.hpp"
#include "log_test_util.hpp"

namespace quadpips::hal {
namespace {

using testing::FakeHal;
using testing::Trace;

// A fixed command that depends on the snapshot and the depth frame, so a replay that served
// either differently would write different commands.
bool echo_controller(std::int64_t k, const msg::SensorSnapshot& s, const msg::DepthImage* d, msg::JointCommand& c) {
  c.t_sample = s.t_sample;
  c.mode = k < 3 ? msg::CommandMode::kDamp : msg::CommandMode::kActive;
  for (std::size_t j = 0; j < msg::kJoints; ++j) {
    c.q[j] = s.q[j];
    c.dq[j] = -s.dq[j];
    c.kp[j] = 20.0;
    c.kd[j] = 0.5;
    c.tau_ff[j] = s.tau[j] + (d != nullptr ? static_cast<double>(d->depth[1]) : 0.0);
  }
  return true;
}

log::LogMeta meta() {
  log::LogMeta m;
  m.robot = "go2";
  m.config_path = "/somewhere/config/stack.yaml";
  m.config_text = "robot: robots/go2.yaml\nhal: sim\nseed: 7\n";
  m.seed = 7;
  return m;
}

std::vector<char> slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}
void spit(const std::string& path, const std::vector<char>& bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}
template <typename T>
void patch(std::vector<char>& b, std::size_t at, T v) {
  std::memcpy(b.data() + at, &v, sizeof v);
}

// Records 100 ticks of the fake (with a full-size frame among the small ones) and returns the trace.
Trace record(const std::string& path, RecordingOptions::Mode mode, FakeHal& fake, std::int64_t ticks = 100) {
  RecordingOptions o;
  o.mode = mode;
  o.meta = meta();
  RecordingHal rec(fake, path, o);
  // kManual: the owner drains now and then (here every 20 ticks, from the loop itself).
  // kThreaded: this loop runs far faster than real time, so it lets the writer thread catch up
  // with each new depth frame (8 slots) instead of timing the test.
  std::uint64_t frames = 0;
  TimeNs last_frame = -1;
  Trace tr = testing::drive(rec, ticks, [&](std::int64_t k, const msg::SensorSnapshot& s, const msg::DepthImage* d,
                                            msg::JointCommand& c) {
    if (mode == RecordingOptions::Mode::kManual && k % 20 == 19) rec.flush();
    if (mode == RecordingOptions::Mode::kThreaded && d != nullptr && d->t_sample != last_frame) {
      last_frame = d->t_sample;
      ++frames;
      for (int i = 0; i < 5000 && rec.stats().recorded[static_cast<std::size_t>(log::Stream::kDepth)] < frames; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    }
    return echo_controller(k, s, d, c);
  });
  if (mode == RecordingOptions::Mode::kManual) rec.flush();
  const RecordingStats st = rec.stop();
  EXPECT_EQ(st.total_dropped(), 0u);
  EXPECT_EQ(st.recorded[static_cast<std::size_t>(log::Stream::kSync)], static_cast<std::uint64_t>(ticks));
  EXPECT_EQ(st.recorded[static_cast<std::size_t>(log::Stream::kSensors)], tr.sensors.size());
  EXPECT_EQ(st.recorded[static_cast<std::size_t>(log::Stream::kCommand)], tr.commands.size());
  EXPECT_EQ(st.bytes, std::filesystem::file_size(path));
  return tr;
}

void expect_same_trace(const Trace& a, const Trace& b) {
  ASSERT_EQ(a.sensors.size(), b.sensors.size());
  for (std::size_t i = 0; i < a.sensors.size(); ++i) {
    ASSERT_EQ(a.sensors[i].first, b.sensors[i].first) << "snapshot " << i << " at another tick";
    ASSERT_TRUE(testing::same(a.sensors[i].second, b.sensors[i].second)) << "snapshot " << i;
  }
  ASSERT_EQ(a.ground_truth.size(), b.ground_truth.size());
  for (std::size_t i = 0; i < a.ground_truth.size(); ++i) {
    ASSERT_EQ(a.ground_truth[i].first, b.ground_truth[i].first);
    ASSERT_TRUE(testing::same(a.ground_truth[i].second, b.ground_truth[i].second)) << "ground truth " << i;
  }
  ASSERT_EQ(a.depth, b.depth);
  ASSERT_EQ(a.commands.size(), b.commands.size());
  for (std::size_t i = 0; i < a.commands.size(); ++i) {
    ASSERT_TRUE(testing::same(a.commands[i].second, b.commands[i].second)) << "command " << i;
  }
}

class RoundTrip : public ::testing::TestWithParam<RecordingOptions::Mode> {};

TEST_P(RoundTrip, EveryRecordTypeReplaysBitForBit) {
  const std::string path = testing::temp_log("round_trip_" + std::to_string(static_cast<int>(GetParam())));
  FakeHal fake;
  const Trace recorded = record(path, GetParam(), fake);
  ASSERT_EQ(recorded.sensors.size(), 100u);
  ASSERT_EQ(recorded.ground_truth.size(), 100u);
  ASSERT_EQ(recorded.depth.size(), 9u) << "fresh every 10th sync, polled every 5th tick";

  ReplayHal replay(path);
  EXPECT_STREQ(replay.backend(), "replay");
  EXPECT_EQ(replay.header().version, log::kFormatVersion);
  EXPECT_EQ(replay.header().meta.robot, "go2");
  EXPECT_EQ(replay.header().meta.backend, "fake") << "the recorded backend's name";
  EXPECT_EQ(replay.header().meta.config_path, meta().config_path);
  EXPECT_EQ(replay.header().meta.config_text, meta().config_text);
  EXPECT_EQ(replay.header().meta.seed, 7u);
  EXPECT_EQ(replay.header().config_hash, log::fnv1a64(meta().config_text));
  EXPECT_TRUE(replay.complete());
  EXPECT_EQ(replay.truncation(), "");
  EXPECT_EQ(replay.first_time(), 0);
  EXPECT_EQ(replay.last_time(), 99 * kNsPerMs);
  EXPECT_EQ(replay.end().inner.snapshots, 100u) << "the inner backend's counters at the end";
  EXPECT_EQ(replay.end().inner.commands, 100u);
  EXPECT_EQ(replay.recorded(log::Stream::kDepth), 9u);

  const Trace replayed = testing::drive(replay, 100, echo_controller);
  expect_same_trace(recorded, replayed);
  const ReplayReport r = replay.report();
  EXPECT_EQ(r.commands_written, 100u);
  EXPECT_EQ(r.matches, 100u);
  EXPECT_EQ(r.mismatches, 0u);
  EXPECT_TRUE(r.identical());
  EXPECT_EQ(r.sensors, 100u);
  EXPECT_EQ(r.depth, 9u);
  EXPECT_EQ(r.skipped, 0u);
  EXPECT_EQ(r.recording_gaps, 0u);
  EXPECT_EQ(replay.counters().snapshots, 100u);
  EXPECT_EQ(replay.counters().commands, 100u);
  // Past the end nothing more is served.
  replay.sync(200 * kNsPerMs);
  msg::SensorSnapshot s;
  EXPECT_FALSE(replay.read_sensors(s));
}

INSTANTIATE_TEST_SUITE_P(Modes, RoundTrip,
                         ::testing::Values(RecordingOptions::Mode::kSynchronous, RecordingOptions::Mode::kThreaded,
                                           RecordingOptions::Mode::kManual));

TEST(LogFormat, FullSizeDepthAndNoGroundTruth) {
  const std::string path = testing::temp_log("full_depth");
  FakeHal fake;
  fake.depth_width = msg::kDepthMaxWidth;
  fake.depth_height = msg::kDepthMaxHeight;
  fake.depth_every = 4;
  fake.have_ground_truth = false;  // hardware: no ground truth is recorded, none is replayed
  const Trace recorded = record(path, RecordingOptions::Mode::kThreaded, fake, 40);
  EXPECT_TRUE(recorded.ground_truth.empty());
  ReplayHal replay(path);
  EXPECT_EQ(replay.recorded(log::Stream::kGroundTruth), 0u);
  const Trace replayed = testing::drive(replay, 40, echo_controller, 1);
  // Polled every tick on replay (every 5 on recording): each frame still comes at its tick.
  ASSERT_EQ(replayed.depth.size(), recorded.depth.size());
  EXPECT_EQ(replayed.depth, recorded.depth);
  EXPECT_TRUE(replayed.ground_truth.empty());
}

TEST(LogFormat, SmallDepthFramesAreStoredAtTheirSize) {
  msg::DepthImage d;
  d.width = 10;
  d.height = 5;
  EXPECT_EQ(log::depth_payload_size(d), log::kDepthPrefix + 50 * sizeof(float));
  d.width = msg::kDepthMaxWidth + 1;
  EXPECT_EQ(log::depth_payload_size(d), 0u);
  d.width = 0;
  EXPECT_EQ(log::depth_payload_size(d), 0u);
}

TEST(LogFormat, CallerReadingLessOftenGetsTheNewestTick) {
  const std::string path = testing::temp_log("skip");
  FakeHal fake;
  record(path, RecordingOptions::Mode::kSynchronous, fake, 20);
  ReplayHal replay(path);
  replay.sync(9 * kNsPerMs);  // ticks 0..8 were never read
  msg::SensorSnapshot s;
  ASSERT_TRUE(replay.read_sensors(s));
  EXPECT_EQ(s.t_sample, 9 * kNsPerMs);
  EXPECT_FALSE(replay.read_sensors(s));
  EXPECT_EQ(replay.report().skipped, 9u);
  EXPECT_EQ(replay.counters().dropped_frames, 9u);
  EXPECT_EQ(replay.counters().stale_reads, 1u);
}

// ---------------------------------------------------------------- bad files

class BadFile : public ::testing::Test {
 protected:
  void SetUp() override {
    good_ = testing::temp_log("good");
    FakeHal fake;
    record(good_, RecordingOptions::Mode::kSynchronous, fake, 30);
    bytes_ = slurp(good_);
    log::LogReader r(good_);
    header_size_ = r.header().size;
    records_ = r.records();
    bad_ = testing::temp_log(std::string("bad_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
  }
  // The LogError's text for `bytes` written to the bad file.
  std::string error_of(const std::vector<char>& bytes, std::uint64_t* offset = nullptr) {
    spit(bad_, bytes);
    try {
      ReplayHal h(bad_);
    } catch (const log::LogError& e) {
      EXPECT_EQ(e.file(), bad_);
      if (offset != nullptr) *offset = e.offset();
      return e.what();
    }
    ADD_FAILURE() << "no error";
    return "";
  }
  // A writer's record header at `at` after a patch: its header checksum recomputed, so that the
  // checks behind it see the patched field.
  static void reseal(std::vector<char>& b, std::size_t at) {
    patch<std::uint32_t>(b, at + log::kRecordHeaderCrcBytes, log::crc32c(b.data() + at, log::kRecordHeaderCrcBytes));
  }
  std::string good_, bad_;
  std::vector<char> bytes_;
  std::size_t header_size_ = 0;
  std::vector<log::RecordRef> records_;
};

TEST_F(BadFile, BadMagic) {
  auto b = bytes_;
  std::memcpy(b.data(), "GARBAGE!", 8);
  const std::string e = error_of(b);
  EXPECT_EQ(e, bad_ + ": byte offset 0: bad magic: expected \"QPIPSLOG\" (a QuadPiPS .qlog log), found \"GARBAGE!\"");
}

TEST_F(BadFile, NotALogAtAll) {
  EXPECT_NE(error_of({'h', 'e', 'l', 'l', 'o', '\n'}).find("byte offset 0: file too short for a log header"), std::string::npos);
  EXPECT_NE(error_of({}).find("byte offset 0: empty file"), std::string::npos);
  try {
    ReplayHal h(bad_ + ".missing");
    ADD_FAILURE();
  } catch (const log::LogError& e) {
    EXPECT_NE(std::string(e.what()).find(bad_ + ".missing: byte offset 0: cannot open the log"), std::string::npos) << e.what();
  }
}

TEST_F(BadFile, WrongVersion) {
  auto b = bytes_;
  patch<std::uint32_t>(b, 8, 7);
  EXPECT_EQ(error_of(b), bad_ + ": byte offset 8: format version: expected " + std::to_string(log::kFormatVersion) +
                            " (this build), found 7");
}

TEST_F(BadFile, ChangedStructSize) {
  auto b = bytes_;
  const auto mine = log::this_build_layout();
  patch<std::uint32_t>(b, 20, mine.sensor_snapshot + 8);
  std::uint64_t off = 0;
  const std::string e = error_of(b, &off);
  EXPECT_EQ(off, 20u);
  EXPECT_NE(e.find("sizeof(msg::SensorSnapshot): expected " + std::to_string(mine.sensor_snapshot) + " (this build), found " +
                   std::to_string(mine.sensor_snapshot + 8) + " (the recording build)"),
            std::string::npos)
      << e;
  b = bytes_;
  patch<std::uint32_t>(b, 36, mine.joint_command - 8);
  EXPECT_NE(error_of(b, &off).find("sizeof(msg::JointCommand)"), std::string::npos);
  EXPECT_EQ(off, 36u);
}

TEST_F(BadFile, MovedField) {
  auto b = bytes_;
  patch<std::uint64_t>(b, 48, log::this_build_layout().fingerprint ^ 1u);
  std::uint64_t off = 0;
  EXPECT_NE(error_of(b, &off).find("message layout fingerprint: expected 0x"), std::string::npos);
  EXPECT_EQ(off, 48u);
}

TEST_F(BadFile, HeaderStringsAndConfigHash) {
  auto b = bytes_;
  patch<std::uint32_t>(b, 72, 1u << 30);  // the robot name's length
  std::uint64_t off = 0;
  EXPECT_NE(error_of(b, &off).find("robot name length: expected at most"), std::string::npos);
  EXPECT_EQ(off, 72u);
  b = bytes_;
  const std::string text = meta().config_text;
  const auto it = std::search(b.begin(), b.end(), text.begin(), text.end());
  ASSERT_NE(it, b.end());
  *it = 'R';  // one flipped byte of the embedded stack YAML
  EXPECT_NE(error_of(b, &off).find("config hash: expected fnv1a64 of the config text"), std::string::npos);
  EXPECT_EQ(off, 64u);
}

TEST_F(BadFile, TruncatedHeader) {
  std::vector<char> b(bytes_.begin(), bytes_.begin() + 40);
  EXPECT_NE(error_of(b).find("byte offset 40: truncated header: expected 72 bytes, found 40 bytes"), std::string::npos);
  b.assign(bytes_.begin(), bytes_.begin() + static_cast<std::ptrdiff_t>(header_size_) - 3);
  EXPECT_NE(error_of(b).find("truncated header: expected " + std::to_string(header_size_) + " bytes"), std::string::npos);
}

TEST_F(BadFile, UnknownRecordType) {
  auto b = bytes_;
  const std::size_t at = static_cast<std::size_t>(records_[5].offset);
  patch<std::uint32_t>(b, at, 99);
  reseal(b, at);
  std::uint64_t off = 0;
  const std::string e = error_of(b, &off);
  EXPECT_EQ(off, at);
  EXPECT_EQ(e, bad_ + ": byte offset " + std::to_string(at) + ": record type: expected 1..6, found 99");
}

TEST_F(BadFile, WrongPayloadSize) {
  auto b = bytes_;
  std::size_t i = 0;
  while (records_[i].type != log::RecordType::kSensors) ++i;
  const std::size_t at = static_cast<std::size_t>(records_[i].offset);
  patch<std::uint32_t>(b, at + 4, 16);
  reseal(b, at);
  std::uint64_t off = 0;
  const std::string e = error_of(b, &off);
  EXPECT_EQ(off, at);
  EXPECT_NE(e.find("sensors record payload size: expected " + std::to_string(sizeof(msg::SensorSnapshot)) + ", found 16"),
            std::string::npos)
      << e;
}

TEST_F(BadFile, DepthSizeDisagreesWithItsImage) {
  auto b = bytes_;
  std::size_t i = 0;
  while (records_[i].type != log::RecordType::kDepth) ++i;
  const std::size_t at = static_cast<std::size_t>(records_[i].offset);
  patch<int>(b, at + sizeof(log::RecordHeader) + offsetof(msg::DepthImage, width), 65);  // 65 x 48 pixels claimed
  const std::string e = error_of(b);
  EXPECT_NE(e.find("byte offset " + std::to_string(at) + ": depth record payload size: expected " +
                   std::to_string(log::kDepthPrefix + 65 * 48 * 4) + " (65 x 48 pixels), found " +
                   std::to_string(log::kDepthPrefix + 64 * 48 * 4)),
            std::string::npos)
      << e;
}

TEST_F(BadFile, TruncatedTailIsReportedAndTheRestReplays) {
  // Cut inside the payload of a sensors record past the 40th: the recorder died mid-write.
  std::size_t ci = 40;
  while (records_[ci].type != log::RecordType::kSensors) ++ci;
  const log::RecordRef& cut = records_[ci];
  const std::size_t at = static_cast<std::size_t>(cut.offset);
  std::vector<char> b(bytes_.begin(), bytes_.begin() + static_cast<std::ptrdiff_t>(at + sizeof(log::RecordHeader) + 3));
  spit(bad_, b);
  ReplayHal h(bad_);
  EXPECT_FALSE(h.complete());
  const std::string expect = bad_ + ": byte offset " + std::to_string(at) + ": truncated " +
                             log::record_type_name(cut.type) + " record: expected " +
                             std::to_string(cut.payload_size) + "-byte payload, found 3 bytes (end of file)";
  EXPECT_EQ(h.truncation(), expect);
  std::uint64_t before = 0;
  for (std::size_t i = 0; i < ci; ++i) before += records_[i].type == log::RecordType::kSensors ? 1u : 0u;
  EXPECT_EQ(h.recorded(log::Stream::kSensors), before);
  // What came before replays, identical to the complete log's first ticks.
  const Trace t = testing::drive(h, 30, echo_controller);
  EXPECT_EQ(t.sensors.size(), before);
  ReplayHal whole(good_);
  const Trace w = testing::drive(whole, 30, echo_controller);
  for (std::size_t i = 0; i < t.sensors.size(); ++i) EXPECT_TRUE(testing::same(t.sensors[i].second, w.sensors[i].second));

  // Cut inside a record header.
  b.assign(bytes_.begin(), bytes_.begin() + static_cast<std::ptrdiff_t>(at + 7));
  spit(bad_, b);
  ReplayHal h2(bad_);
  EXPECT_EQ(h2.truncation(), bad_ + ": byte offset " + std::to_string(at) +
                                 ": truncated record: expected 32-byte record header, found 7 bytes (end of file)");
}

TEST(LogFormat, Crc32cIsCastagnolis) {
  EXPECT_EQ(log::crc32c("123456789", 9), 0xE3069283u);  // the standard check value
  EXPECT_EQ(log::crc32c("", 0), 0u);
  std::vector<unsigned char> v(1000);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<unsigned char>(i * 7 + 3);
  // Chained over pieces (any split, any alignment) = one call; one flipped bit changes it.
  for (const std::size_t cut : {std::size_t{1}, std::size_t{7}, std::size_t{333}, std::size_t{999}}) {
    EXPECT_EQ(log::crc32c(v.data() + cut, v.size() - cut, log::crc32c(v.data(), cut)), log::crc32c(v.data(), v.size())) << cut;
  }
  const std::uint32_t before = log::crc32c(v.data(), v.size());
  v[500] ^= 0x10;
  EXPECT_NE(log::crc32c(v.data(), v.size()), before);
}

// Every single-byte change of a record (header or payload) is found: the log is refused at that
// record, never replayed as "identical" (before: 21 of 50 flipped logs replayed as identical).
TEST_F(BadFile, EveryChangedByteOfARecordIsFound) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::size_t> where(header_size_, bytes_.size() - 1);
  for (int trial = 0; trial < 300; ++trial) {
    auto b = bytes_;
    const std::size_t i = where(rng);
    b[i] = static_cast<char>(b[i] ^ static_cast<char>(1 + rng() % 255));
    std::size_t rec = 0;
    while (rec + 1 < records_.size() && records_[rec + 1].offset <= i) ++rec;
    std::uint64_t off = 0;
    const std::string e = error_of(b, &off);
    EXPECT_NE(e, "") << "byte " << i;
    // Found at the record that holds the byte (or at the end record, after the last indexed one).
    EXPECT_TRUE(off == records_[rec].offset || rec + 1 == records_.size()) << "byte " << i << ": " << e;
  }
}

// A flipped bit in a sync record's time is corruption (before: the run length came from it and the
// replay hung); so is a payload size that runs past the end of the file in the middle of the log
// (before: taken for a cut tail and replayed as "identical" on half the records).
TEST_F(BadFile, DamagedTimeOrSizeMidFileIsCorruptionNotATruncation) {
  std::size_t i = 10;
  while (records_[i].type != log::RecordType::kSync) ++i;
  auto b = bytes_;
  const std::size_t at = static_cast<std::size_t>(records_[i].offset);
  b[at + 8 + 6] = static_cast<char>(b[at + 8 + 6] ^ 0x04);
  EXPECT_NE(error_of(b).find("byte offset " + std::to_string(at) + ": record header checksum (CRC-32C)"), std::string::npos);
  b = bytes_;
  patch<std::uint32_t>(b, at + 4, 1u << 30);
  EXPECT_NE(error_of(b).find("byte offset " + std::to_string(at) + ": record header checksum (CRC-32C)"), std::string::npos);
  // The payload of a sensors record.
  std::size_t k = 10;
  while (records_[k].type != log::RecordType::kSensors) ++k;
  b = bytes_;
  const std::size_t pk = static_cast<std::size_t>(records_[k].offset) + sizeof(log::RecordHeader) + 17;
  b[pk] = static_cast<char>(b[pk] ^ 0x01);
  EXPECT_NE(error_of(b).find("sensors record payload checksum (CRC-32C)"), std::string::npos);
  // A changed character of the robot name in the file header.
  b = bytes_;
  b[72 + 4] = static_cast<char>(b[72 + 4] ^ 0x20);
  EXPECT_NE(error_of(b).find("byte offset 44: header checksum (CRC-32C)"), std::string::npos);
}

// Per stream the index increases and the time does not go back (checksums intact: a writer bug or
// a spliced file).
TEST_F(BadFile, IndexAndTimeMustMoveForward) {
  std::size_t a = 10;
  while (records_[a].type != log::RecordType::kSensors) ++a;
  std::size_t c = a + 1;
  while (records_[c].type != log::RecordType::kSensors) ++c;
  auto b = bytes_;
  const std::size_t at = static_cast<std::size_t>(records_[c].offset);
  patch<std::uint64_t>(b, at + 16, records_[a].index);
  reseal(b, at);
  EXPECT_NE(error_of(b).find("byte offset " + std::to_string(at) + ": sensors record index: expected more than " +
                             std::to_string(records_[a].index)),
            std::string::npos);
  b = bytes_;
  patch<std::int64_t>(b, at + 8, records_[a].time - 1);
  reseal(b, at);
  EXPECT_NE(error_of(b).find("byte offset " + std::to_string(at) + ": sensors record time: expected at least"), std::string::npos);
}

TEST_F(BadFile, RecordAfterTheEnd) {
  auto b = bytes_;
  const std::size_t end_at = b.size();
  b.insert(b.end(), bytes_.begin() + static_cast<std::ptrdiff_t>(records_[0].offset),
           bytes_.begin() + static_cast<std::ptrdiff_t>(records_[1].offset));
  EXPECT_NE(error_of(b).find("byte offset " + std::to_string(end_at) + ": record after the end record"), std::string::npos);
}

}  // namespace
}  // namespace quadpips::hal
