// Go2Hal (Fast DDS) against a fake Go2 written with CycloneDDS, the DDS the robot runs, using C
// types that Cyclone's idlc generated from the same IDL. The robot publishes rt/lowstate at about
// 500 Hz (valid CRC, computed over its own C struct; every 25th sample deliberately corrupted) and
// takes rt/lowcmd, checking each command's CRC. Loopback only, a per-process domain, every wait
// bounded.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <string>
#include <thread>

#include "cyclone/unitree_go_lowlevel.h"  // Cyclone's C types, generated into this test's build folder
#include "dds/dds.h"
#include "hal/go2/go2_hal.hpp"
#include "tests/hal/go2/crc_oracle.hpp"
#include "common/testing/source_tree.hpp"

using namespace quadpips;
using namespace std::chrono_literals;

using CState = unitree_go_msg_dds__LowState_;
using CCmd = unitree_go_msg_dds__LowCmd_;

// Cyclone's C structs are an independent statement of the in-memory layout the CRC covers.
static_assert(sizeof(CCmd) == sizeof(hal::go2::LowCmdC));
static_assert(offsetof(CCmd, crc) == offsetof(hal::go2::LowCmdC, crc));
static_assert(offsetof(CCmd, motor_cmd) == offsetof(hal::go2::LowCmdC, motor_cmd));
static_assert(offsetof(CCmd, bms_cmd) == offsetof(hal::go2::LowCmdC, bms_cmd));
static_assert(sizeof(CState) == sizeof(hal::go2::LowStateC));
static_assert(offsetof(CState, crc) == offsetof(hal::go2::LowStateC, crc));
static_assert(offsetof(CState, motor_state) == offsetof(hal::go2::LowStateC, motor_state));
static_assert(offsetof(CState, bms_state) == offsetof(hal::go2::LowStateC, bms_state));
static_assert(offsetof(CState, foot_force) == offsetof(hal::go2::LowStateC, foot_force));
static_assert(offsetof(CState, power_v) == offsetof(hal::go2::LowStateC, power_v));

namespace {

// Test-specific and per process (160..219), so two builds'
// test runs on one machine meet only by a 1-in-60 chance.
const unsigned kDomain = 160u + static_cast<unsigned>(getpid() % 60);

std::string source_dir() { return ::quadpips::testing::source_dir(); }

template <typename Pred>
bool wait_for(Pred p, std::chrono::milliseconds limit = 5000ms) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    if (p()) return true;
    std::this_thread::sleep_for(2ms);
  }
  return p();
}

// Go2 motor m (FR 0-2, FL 3-5, RR 6-8, RL 9-11; hip, thigh, calf) standing, plus 0.01 m.
float go2_q(std::size_t m) {
  const std::size_t k = m % 3;
  return (k == 0 ? 0.0f : (k == 1 ? 0.9f : -1.8f)) + 0.01f * static_cast<float>(m);
}

class CycloneRobot {
 public:
  CycloneRobot() {
    // Loopback only: multicast forced on lo (it has no MULTICAST flag) plus a unicast peer.
    const char* xml =
        "<CycloneDDS><Domain id=\"any\"><General><Interfaces>"
        "<NetworkInterface name=\"lo\" multicast=\"true\"/></Interfaces></General>"
        "<Discovery><ParticipantIndex>auto</ParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers>"
        "</Discovery></Domain></CycloneDDS>";
    domain_ = dds_create_domain(kDomain, xml);
    participant_ = dds_create_participant(kDomain, nullptr, nullptr);
    if (participant_ < 0) return;
    const dds_entity_t ts =
        dds_create_topic(participant_, &unitree_go_msg_dds__LowState__desc, "rt/lowstate", nullptr, nullptr);
    const dds_entity_t tc =
        dds_create_topic(participant_, &unitree_go_msg_dds__LowCmd__desc, "rt/lowcmd", nullptr, nullptr);
    dds_qos_t* q = dds_create_qos();
    dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 8);
    writer_ = dds_create_writer(participant_, ts, q, nullptr);
    reader_ = dds_create_reader(participant_, tc, q, nullptr);
    dds_delete_qos(q);
  }
  ~CycloneRobot() {
    stop();
    if (domain_ > 0) dds_delete(domain_);
  }
  bool ok() const { return participant_ > 0 && writer_ > 0 && reader_ > 0; }

  bool matched() const {
    dds_publication_matched_status_t pm{};
    dds_subscription_matched_status_t sm{};
    if (dds_get_publication_matched_status(writer_, &pm) != DDS_RETCODE_OK) return false;
    if (dds_get_subscription_matched_status(reader_, &sm) != DDS_RETCODE_OK) return false;
    return pm.current_count >= 1 && sm.current_count >= 1;
  }

  void start() {
    run_ = true;
    thread_ = std::thread([this] { loop(); });
  }
  void stop() {
    run_ = false;
    if (thread_.joinable()) thread_.join();
  }

  std::atomic<std::uint64_t> published{0}, corrupted{0}, cmds{0}, cmd_bad_crc{0};
  CCmd last_cmd() {
    std::lock_guard<std::mutex> l(m_);
    return last_;
  }

 private:
  void loop() {
    std::uint32_t tick = 0;
    auto next = std::chrono::steady_clock::now();
    while (run_) {
      CState s;
      std::memset(&s, 0, sizeof s);
      s.head[0] = 0xFE;
      s.head[1] = 0xEF;
      s.level_flag = 0xFF;
      s.imu_state.quaternion[0] = 0.8f;
      s.imu_state.quaternion[3] = 0.6f;
      s.imu_state.gyroscope[0] = 0.1f;
      s.imu_state.gyroscope[1] = 0.2f;
      s.imu_state.gyroscope[2] = 0.3f;
      s.imu_state.accelerometer[2] = 9.81f;
      for (std::size_t m = 0; m < 12; ++m) {
        s.motor_state[m].mode = 0x01;
        s.motor_state[m].q = go2_q(m);
        s.motor_state[m].dq = 0.001f * static_cast<float>(tick % 1000);  // names the message
        s.motor_state[m].tau_est = -0.1f * static_cast<float>(m);
      }
      s.foot_force[0] = 100;  // FR
      s.foot_force[1] = 200;  // FL
      s.foot_force[2] = 300;  // RR
      s.foot_force[3] = 400;  // RL
      s.tick = tick;
      s.crc = quadpips::testing::go2_crc_bitwise(reinterpret_cast<const std::uint8_t*>(&s), 294);
      if (tick % 25 == 24) {
        s.crc ^= 0x1u;
        ++corrupted;
      }
      if (dds_write(writer_, &s) == DDS_RETCODE_OK) ++published;
      ++tick;

      CCmd c;
      void* buf[1] = {&c};
      dds_sample_info_t info[1];
      while (dds_take(reader_, buf, info, 1, 1) > 0) {
        if (!info[0].valid_data) continue;
        ++cmds;
        if (quadpips::testing::go2_crc_bitwise(reinterpret_cast<const std::uint8_t*>(&c), 202) != c.crc)
          ++cmd_bad_crc;
        std::lock_guard<std::mutex> l(m_);
        last_ = c;
      }
      next += 2ms;  // ~500 Hz
      std::this_thread::sleep_until(next);
    }
  }

  dds_entity_t domain_ = 0, participant_ = 0, writer_ = 0, reader_ = 0;
  std::atomic<bool> run_{false};
  std::thread thread_;
  std::mutex m_;
  CCmd last_{};
};

}  // namespace

TEST(Go2Interop, FastDdsDriverAndCycloneRobot) {
  const auto n = config::Node::load_string(
      "domain: " + std::to_string(kDomain) + "\ninterface: lo\ncommand_rate_hz: 500\nrobot: " + source_dir() +
          "/config/robots/go2.yaml\n",
      "go2.yaml");
  auto h = hal::make_go2_hal(hal::read_go2_config(n));
  CycloneRobot robot;
  ASSERT_TRUE(robot.ok());
  ASSERT_TRUE(wait_for([&] {
    const auto s = h->stats();
    return s.lowcmd_readers >= 1 && s.lowstate_writers >= 1 && robot.matched();
  })) << "Fast DDS and CycloneDDS did not discover each other over loopback in 5 s";
  robot.start();

  msg::JointCommand cmd;
  cmd.mode = msg::CommandMode::kActive;
  for (std::size_t j = 0; j < 12; ++j) {
    const std::size_t k = j % 3;
    cmd.q[j] = (k == 0 ? 0.0 : (k == 1 ? 0.9 : -1.8)) + 0.002 * static_cast<double>(j);
    cmd.kp[j] = 40.0 + static_cast<double>(j);
    cmd.kd[j] = 2.0;
    cmd.tau_ff[j] = 0.05 * static_cast<double>(j);
  }

  // 0.4 s of a 1 kHz control loop.
  const std::size_t go2_of[12] = {3, 4, 5, 0, 1, 2, 9, 10, 11, 6, 7, 8};
  int snapshots = 0, writes = 0, mismatches = 0;
  std::uint64_t last_seq = 0;
  bool seq_increasing = true;
  const auto start = std::chrono::steady_clock::now();
  const auto end = start + 400ms;
  while (std::chrono::steady_clock::now() < end) {
    msg::SensorSnapshot s;
    if (h->read_sensors(s)) {
      ++snapshots;
      if (s.seq <= last_seq) seq_increasing = false;
      last_seq = s.seq;
      for (std::size_t j = 0; j < 12; ++j) {
        if (std::abs(s.q[j] - static_cast<double>(go2_q(go2_of[j]))) > 1e-6) ++mismatches;
        if (s.dq[j] != s.dq[0]) ++mismatches;  // one message, one tick
        if (std::abs(s.tau[j] + 0.1 * static_cast<double>(go2_of[j])) > 1e-6) ++mismatches;
      }
      if (s.foot_force[0] != 200.0 || s.foot_force[1] != 100.0 || s.foot_force[2] != 400.0 ||
          s.foot_force[3] != 300.0) {
        ++mismatches;
      }
      if (std::abs(s.imu.orientation[0] - 0.8) > 1e-6 || std::abs(s.imu.gyro[2] - 0.3) > 1e-6) ++mismatches;
    }
    h->write_command(cmd);
    ++writes;
    std::this_thread::sleep_for(1ms);
  }
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::this_thread::sleep_for(20ms);
  robot.stop();

  const hal::Go2Stats st = h->stats();
  const hal::HalCounters c = h->counters();
  std::printf(
      "interop: robot published %llu (%llu corrupted), driver snapshots %d, bad_crc %llu; driver wrote %d, "
      "published %llu, robot got %llu (%llu bad CRC)\n",
      static_cast<unsigned long long>(robot.published.load()),
      static_cast<unsigned long long>(robot.corrupted.load()), snapshots,
      static_cast<unsigned long long>(st.bad_crc), writes, static_cast<unsigned long long>(st.published),
      static_cast<unsigned long long>(robot.cmds.load()),
      static_cast<unsigned long long>(robot.cmd_bad_crc.load()));

  // State: the robot's messages arrive, mapped to our joint order, the corrupted ones refused.
  EXPECT_GT(snapshots, 50);
  EXPECT_EQ(mismatches, 0);
  EXPECT_TRUE(seq_increasing);
  EXPECT_GE(st.bad_crc, 1u);
  EXPECT_EQ(c.bad_messages, st.bad_crc);  // nothing else was wrong
  EXPECT_LE(st.bad_crc, robot.corrupted.load());

  // Commands: they arrive at the Cyclone side with a correct CRC, in the Go2's order, rate-capped.
  EXPECT_GT(robot.cmds.load(), 50u);
  EXPECT_EQ(robot.cmd_bad_crc.load(), 0u);
  // 500 Hz cap on a ~1 kHz caller: never above 500 Hz (plus slack), at least every other call.
  EXPECT_LE(static_cast<double>(st.published), 500.0 * elapsed * 1.25 + 5.0);
  EXPECT_GE(static_cast<double>(st.published), 0.45 * writes);
  const CCmd last = robot.last_cmd();
  EXPECT_EQ(last.head[0], 0xFE);
  EXPECT_EQ(last.head[1], 0xEF);
  EXPECT_EQ(last.level_flag, 0xFF);
  for (std::size_t j = 0; j < 12; ++j) {
    const auto& m = last.motor_cmd[go2_of[j]];
    EXPECT_EQ(m.mode, 0x01) << j;
    EXPECT_FLOAT_EQ(m.q, static_cast<float>(cmd.q[j])) << j;
    EXPECT_FLOAT_EQ(m.kp, static_cast<float>(cmd.kp[j])) << j;
    EXPECT_FLOAT_EQ(m.tau, static_cast<float>(cmd.tau_ff[j])) << j;
    EXPECT_FLOAT_EQ(m.dq, 0.0f) << j;
  }
  for (std::size_t m = 12; m < 20; ++m) EXPECT_EQ(last.motor_cmd[m].mode, 0x00);
}
