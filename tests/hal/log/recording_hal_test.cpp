// hal/log: the recording wrapper forwards every call, allocates nothing per call after start-up,
// and when a ring is full drops the record and counts it instead of blocking.
#include <gtest/gtest.h>

#include <memory>

#include "common/testing/alloc_counter.hpp"
#include "hal/log/recording_hal.hpp"
#include "hal/log/replay_hal.hpp"
#include "log_test_util.hpp"

namespace quadpips::hal {
namespace {

using testing::FakeHal;
constexpr std::size_t kSensors = static_cast<std::size_t>(log::Stream::kSensors);
constexpr std::size_t kDepth = static_cast<std::size_t>(log::Stream::kDepth);
constexpr std::size_t kCommand = static_cast<std::size_t>(log::Stream::kCommand);

TEST(RecordingHal, ForwardsEveryCall) {
  FakeHal fake;
  RecordingHal rec(fake, testing::temp_log("forward"), {});
  EXPECT_STREQ(rec.backend(), "fake");
  rec.sync(0);
  msg::SensorSnapshot s;
  ASSERT_TRUE(rec.read_sensors(s));
  EXPECT_FALSE(rec.read_sensors(s)) << "nothing new: false, as the inner backend says";
  EXPECT_EQ(rec.counters().stale_reads, 1u);
  msg::GroundTruth gt;
  EXPECT_TRUE(rec.ground_truth(gt));
  msg::JointCommand c;
  c.q[3] = 0.25;
  rec.write_command(c);
  EXPECT_EQ(fake.last_command.q[3], 0.25);
  EXPECT_EQ(rec.counters().commands, 1u);
  auto img = std::make_unique<msg::DepthImage>();
  EXPECT_FALSE(rec.read_depth(*img));
  for (int k = 1; k <= 10; ++k) rec.sync(k * kNsPerMs);
  EXPECT_TRUE(rec.read_depth(*img));
  EXPECT_EQ(img->width, 64);
}

// The real-time paths after start-up: no heap allocation on the calling thread in any mode.
class NoAllocation : public ::testing::TestWithParam<RecordingOptions::Mode> {};
TEST_P(NoAllocation, PerCall) {
  FakeHal fake;
  fake.depth_every = 3;
  RecordingOptions o;
  o.mode = GetParam();
  RecordingHal rec(fake, testing::temp_log("alloc_" + std::to_string(static_cast<int>(GetParam()))), o);
  auto img = std::make_unique<msg::DepthImage>();
  msg::SensorSnapshot s;
  msg::GroundTruth gt;
  msg::JointCommand cmd;
  auto tick = [&](std::int64_t k) {
    rec.sync(k * kNsPerMs);
    if (rec.read_sensors(s)) cmd.tau_ff[0] = s.q[0];
    rec.ground_truth(gt);
    rec.read_depth(*img);
    rec.write_command(cmd);
  };
  for (std::int64_t k = 0; k < 10; ++k) tick(k);  // warm-up (first writes into the stdio buffer)
  quadpips::testing::AllocationCounter count;
  for (std::int64_t k = 10; k < 2000; ++k) {
    tick(k);
    if (GetParam() == RecordingOptions::Mode::kManual && k % 500 == 0) rec.flush();
  }
  EXPECT_EQ(count.count(), 0u) << count.bytes() << " bytes";
  const RecordingStats st = rec.stop();
  EXPECT_EQ(st.recorded[kSensors] + st.dropped[kSensors], 2000u);
  EXPECT_EQ(st.recorded[kCommand] + st.dropped[kCommand], 2000u);
}
INSTANTIATE_TEST_SUITE_P(Modes, NoAllocation,
                         ::testing::Values(RecordingOptions::Mode::kSynchronous, RecordingOptions::Mode::kThreaded,
                                           RecordingOptions::Mode::kManual));

TEST(RecordingHal, FullRingDropsAndCountsAndTheLogShowsTheGap) {
  const std::string path = testing::temp_log("drops");
  FakeHal fake;
  fake.depth_every = 1;
  RecordingOptions o;
  o.mode = RecordingOptions::Mode::kManual;  // nothing drains until flush(): the rings fill
  RecordingHal rec(fake, path, o);
  auto img = std::make_unique<msg::DepthImage>();
  msg::SensorSnapshot s;
  const std::size_t n = RecordingHal::kSensorRing + 10;
  for (std::size_t k = 0; k < n; ++k) {
    rec.sync(static_cast<TimeNs>(k) * kNsPerMs);
    ASSERT_TRUE(rec.read_sensors(s)) << "a full ring never withholds data from the caller";
    rec.read_depth(*img);
  }
  RecordingStats st = rec.stats();
  EXPECT_EQ(st.dropped[kSensors], 10u);
  EXPECT_EQ(st.dropped[kDepth], n - RecordingHal::kDepthSlots);
  EXPECT_EQ(st.dropped[static_cast<std::size_t>(log::Stream::kSync)], 10u);
  EXPECT_EQ(rec.flush(), RecordingHal::kSyncRing + RecordingHal::kSensorRing + RecordingHal::kDepthSlots);
  // After the drain, recording resumes.
  rec.sync(static_cast<TimeNs>(n) * kNsPerMs);
  ASSERT_TRUE(rec.read_sensors(s));
  st = rec.stop();
  EXPECT_EQ(st.recorded[kSensors], RecordingHal::kSensorRing + 1);
  EXPECT_EQ(st.dropped[kSensors], 10u);

  ReplayHal replay(path);
  EXPECT_EQ(replay.recorded(log::Stream::kSensors), RecordingHal::kSensorRing + 1);
  EXPECT_EQ(replay.end().dropped[kSensors], 10u) << "the end record carries the drop counts";
  // Sensors and sync: 10 each lost mid-log, seen as index gaps. Depth: frames 0..7 survive and
  // none after them, so its losses are only in the end record.
  EXPECT_EQ(replay.report().recording_gaps, 20u);
}

TEST(RecordingHal, ThreadedWriterAccountsForEveryRecord) {
  const std::string path = testing::temp_log("threaded");
  FakeHal fake;
  RecordingOptions o;
  o.writer_period = std::chrono::microseconds(200);
  RecordingHal rec(fake, path, o);
  msg::SensorSnapshot s;
  msg::JointCommand c;
  const std::int64_t n = 20000;
  for (std::int64_t k = 0; k < n; ++k) {
    rec.sync(k * kNsPerMs);
    rec.read_sensors(s);
    c.t_sample = s.t_sample;
    rec.write_command(c);
  }
  const RecordingStats st = rec.stop();
  EXPECT_EQ(st.recorded[kSensors] + st.dropped[kSensors], static_cast<std::uint64_t>(n));
  EXPECT_EQ(st.recorded[kCommand] + st.dropped[kCommand], static_cast<std::uint64_t>(n));
  EXPECT_EQ(st.write_errors, 0u);
  ReplayHal replay(path);
  EXPECT_EQ(replay.recorded(log::Stream::kSensors), st.recorded[kSensors]);
  EXPECT_EQ(replay.recorded(log::Stream::kCommand), st.recorded[kCommand]);
  // A drop shows as an index gap unless it was the stream's last records.
  EXPECT_LE(replay.report().recording_gaps, st.total_dropped());
}

TEST(RecordingHal, UnwritablePathIsAClearError) {
  FakeHal fake;
  try {
    RecordingHal rec(fake, "/proc/quadpips_no_such_dir/log.qlog", {});
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/proc/quadpips_no_such_dir/log.qlog: cannot create the log"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace quadpips::hal
