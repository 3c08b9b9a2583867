// Go2Hal over Fast DDS against a fake robot written with Fast DDS too (runs wherever Fast DDS
// does, the cross build included; the CycloneDDS peer is go2_interop_test.cpp). Loopback only, a
// per-process domain, every wait bounded.
#include "hal/go2/go2_hal.hpp"

#include <arpa/inet.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <limits>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "common/testing/alloc_counter.hpp"
#include "hal/go2/go2_dds_convert.hpp"
#include "tests/hal/go2/crc_oracle.hpp"
#include "unitree_go_lowlevelPubSubTypes.h"
#include "common/testing/source_tree.hpp"

using namespace quadpips;
using namespace std::chrono_literals;
namespace fdds = eprosima::fastdds::dds;
namespace ut = unitree_go::msg::dds_;
using hal::go2::LowCmdC;
using hal::go2::LowStateC;

namespace {

// Test-specific and per process (100..159), so two builds'
// test runs on one machine meet only by a 1-in-60 chance.
const unsigned kDomain = 100u + static_cast<unsigned>(getpid() % 60);

std::string source_dir() { return ::quadpips::testing::source_dir(); }

// Fast DDS needs IP_MULTICAST_IF on its UDP sockets; qemu-user (the cross build's test runner)
// does not emulate it, so there no participant can send and these tests skip, saying why.
bool udp_multicast_if_works() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) return false;
  in_addr lo{};
  lo.s_addr = htonl(INADDR_LOOPBACK);
  const bool ok = ::setsockopt(fd, IPPROTO_IP, IP_MULTICAST_IF, &lo, sizeof lo) == 0;
  ::close(fd);
  return ok;
}

#define QUADPIPS_REQUIRE_DDS_SOCKETS()                                                                 \
  if (!udp_multicast_if_works()) {                                                                     \
    GTEST_SKIP() << "setsockopt(IP_MULTICAST_IF) is not supported here (qemu-user?): Fast DDS cannot " \
                    "open UDP channels, so no DDS test can run";                                       \
  }

template <typename Pred>
bool wait_for(Pred p, std::chrono::milliseconds limit = 5000ms) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    if (p()) return true;
    std::this_thread::sleep_for(2ms);
  }
  return p();
}

hal::Go2Config loopback_config() {
  const auto n = config::Node::load_string(
      "domain: " + std::to_string(kDomain) +
          "\ninterface: lo\npeers: [127.0.0.1]\ncommand_rate_hz: 0\nrobot: " + source_dir() +
          "/config/robots/go2.yaml\n",
      "go2.yaml");
  return hal::read_go2_config(n);
}

// The robot's side, in Fast DDS: publishes rt/lowstate, takes rt/lowcmd.
class FastDdsRobot {
 public:
  FastDdsRobot() {
    fdds::DomainParticipantQos pq = fdds::PARTICIPANT_QOS_DEFAULT;
    pq.name("fake_go2");
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    udp->interfaceWhiteList.push_back("127.0.0.1");
    pq.transport().user_transports.push_back(udp);
    pq.transport().use_builtin_transports = false;
    // Unicast discovery as well as multicast (qemu-user has no IP_MULTICAST_IF).
    eprosima::fastrtps::rtps::Locator_t peer;
    eprosima::fastrtps::rtps::IPLocator::setIPv4(peer, "127.0.0.1");
    peer.port = 0;
    pq.wire_protocol().builtin.initialPeersList.push_back(peer);
    p_ = fdds::DomainParticipantFactory::get_instance()->create_participant(kDomain, pq);
    fdds::TypeSupport ct(new ut::LowCmd_PubSubType());
    fdds::TypeSupport st(new ut::LowState_PubSubType());
    ct.register_type(p_);
    st.register_type(p_);
    auto* cmd_topic = p_->create_topic("rt/lowcmd", ct.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    auto* state_topic = p_->create_topic("rt/lowstate", st.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    fdds::DataWriterQos wq = fdds::DATAWRITER_QOS_DEFAULT;
    wq.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
    writer_ = p_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT)->create_datawriter(state_topic, wq);
    fdds::DataReaderQos rq = fdds::DATAREADER_QOS_DEFAULT;
    rq.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
    reader_ = p_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT)->create_datareader(cmd_topic, rq);
  }
  ~FastDdsRobot() {
    p_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(p_);
  }
  bool ok() const { return p_ != nullptr && writer_ != nullptr && reader_ != nullptr; }

  void publish(const LowStateC& s) {
    ut::LowState_ d;
    hal::go2::to_dds(s, d);
    writer_->write(&d);
  }
  // The newest LowCmd received since the last call, if any.
  bool take(LowCmdC& out) {
    ut::LowCmd_ d;
    fdds::SampleInfo info;
    bool any = false;
    while (reader_->take_next_sample(&d, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      hal::go2::to_layout(d, out);
      any = true;
    }
    return any;
  }
  int matched() const {
    fdds::PublicationMatchedStatus pm;
    fdds::SubscriptionMatchedStatus sm;
    writer_->get_publication_matched_status(pm);
    reader_->get_subscription_matched_status(sm);
    return std::min(pm.current_count, sm.current_count);
  }

 private:
  using ReturnCode_t = eprosima::fastrtps::types::ReturnCode_t;
  fdds::DomainParticipant* p_ = nullptr;
  fdds::DataWriter* writer_ = nullptr;
  fdds::DataReader* reader_ = nullptr;
};

// A standing robot: Go2 motor m carries a value that names it.
msg::SensorSnapshot known_snapshot() {
  msg::SensorSnapshot s;
  for (std::size_t j = 0; j < 12; ++j) {
    const std::size_t k = j % 3;
    const double base = k == 0 ? 0.0 : (k == 1 ? 0.9 : -1.8);
    s.q[j] = base + 0.01 * static_cast<double>(j);
    s.dq[j] = 0.1 * static_cast<double>(j);
    s.tau[j] = -0.5 * static_cast<double>(j);
  }
  s.imu.orientation = {1.0, 0.0, 0.0, 0.0};
  s.imu.accel = {0.0, 0.0, 9.81};
  s.foot_force = {10, 20, 30, 40};
  return s;
}

msg::JointCommand stand_command(double offset) {
  msg::JointCommand c;
  c.mode = msg::CommandMode::kActive;
  for (std::size_t j = 0; j < 12; ++j) {
    const std::size_t k = j % 3;
    c.q[j] = (k == 0 ? 0.0 : (k == 1 ? 0.9 : -1.8)) + offset + 0.001 * static_cast<double>(j);
    c.kp[j] = 60;
    c.kd[j] = 5;
    c.tau_ff[j] = 0.1 * static_cast<double>(j);
  }
  return c;
}

struct AllocProbe final : hal::Go2Hal::ListenerProbe {
  std::optional<quadpips::testing::AllocationCounter> counter;
  std::atomic<std::uint64_t> calls{0}, samples{0}, allocations{0};
  std::atomic<bool> armed{false};
  void enter() noexcept override { counter.emplace(); }
  void leave(std::uint64_t n) noexcept override {
    if (armed.load()) {
      allocations += counter->count();
      samples += n;
      ++calls;
    }
    counter.reset();
  }
};

}  // namespace

TEST(Go2Config, ReadsEveryKey) {
  const auto n = config::Node::load_string(R"(
domain: 3
interface: [lo, 192.168.123.99]
peers: [192.168.123.161]
command_rate_hz: 250
lowcmd_topic: rt/lowcmd_test
joint_limits:
  q_min: [-1, -1.5, -2.7, -1, -1.5, -2.7, -1, -0.5, -2.7, -1, -0.5, -2.7]
  q_max: [1, 3.4, -0.8, 1, 3.4, -0.8, 1, 4.5, -0.8, 1, 4.5, -0.8]
  dq_max: [30, 30, 20, 30, 30, 20, 30, 30, 20, 30, 30, 20]
  tau_max: [23, 23, 35, 23, 23, 35, 23, 23, 35, 23, 23, 35]
kp_max: 120
state_check: {crc: false, q_margin: 0.2, foot_force_scale: 0.1}
)",
                                           "stack.yaml");
  const hal::Go2Config c = hal::read_go2_config(n);
  EXPECT_EQ(c.domain, 3);
  ASSERT_EQ(c.interfaces.size(), 2u);
  EXPECT_EQ(c.interfaces[1], "192.168.123.99");
  ASSERT_EQ(c.peers.size(), 1u);
  EXPECT_EQ(c.peers[0], "192.168.123.161");
  EXPECT_EQ(c.command_rate_hz, 250.0);
  EXPECT_EQ(c.lowcmd_topic, "rt/lowcmd_test");
  EXPECT_EQ(c.lowstate_topic, "rt/lowstate");
  EXPECT_EQ(c.limits.kp_max, 120.0);
  EXPECT_FALSE(c.state_check.check_crc);
  EXPECT_TRUE(c.state_check.check_head);
  EXPECT_EQ(c.state_check.q_margin, 0.2);
  EXPECT_EQ(c.state_check.q_hi[7], 4.5);  // plausibility bounds follow the joint limits
  EXPECT_EQ(c.state_check.foot_force_scale, 0.1);

  const auto bad = config::Node::load_string("domain: 0\nrobot: x\nrate: 5\n", "stack.yaml");
  try {
    hal::read_go2_config(bad);
    FAIL() << "expected a ConfigError";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("rate"), std::string::npos) << e.what();
  }
}

TEST(Go2Hal, UnknownInterfaceIsAClearError) {
  hal::Go2Config c = loopback_config();
  c.interfaces = {"nosuchif0"};
  try {
    hal::Go2Hal h(c);
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("nosuchif0"), std::string::npos) << e.what();
  }
}

TEST(Go2Hal, AgainstFastDdsRobot) {
  QUADPIPS_REQUIRE_DDS_SOCKETS();
  auto h = hal::make_go2_hal(loopback_config());
  FastDdsRobot robot;
  ASSERT_TRUE(robot.ok());
  ASSERT_TRUE(wait_for([&] {
    const auto s = h->stats();
    return s.lowcmd_readers >= 1 && s.lowstate_writers >= 1 && robot.matched() >= 1;
  })) << "discovery over loopback did not complete in 5 s";

  msg::SensorSnapshot nothing;
  EXPECT_FALSE(h->read_sensors(nothing));
  EXPECT_EQ(h->counters().stale_reads, 1u);

  // A valid state reaches read_sensors in our joint order.
  const msg::SensorSnapshot truth = known_snapshot();
  LowStateC s;
  hal::go2::encode_state(truth, 1.0, s);
  msg::SensorSnapshot got;
  ASSERT_TRUE(wait_for([&] {
    robot.publish(s);
    std::this_thread::sleep_for(5ms);
    return h->read_sensors(got);
  }));
  for (std::size_t j = 0; j < 12; ++j) EXPECT_NEAR(got.q[j], truth.q[j], 1e-6) << j;
  EXPECT_NEAR(got.foot_force[0], 10.0, 1e-9);
  EXPECT_GT(got.seq, 0u);

  // Bad messages are counted and dropped, never delivered.
  auto expect_counted = [&](LowStateC m, std::uint64_t hal::Go2Stats::*field) {
    const std::uint64_t before = h->stats().*field;
    const std::uint64_t bad_before = h->counters().bad_messages;
    ASSERT_TRUE(wait_for([&] {
      robot.publish(m);
      std::this_thread::sleep_for(5ms);
      return h->stats().*field > before;
    }));
    EXPECT_GT(h->counters().bad_messages, bad_before);
    msg::SensorSnapshot x;
    EXPECT_FALSE(h->read_sensors(x));
  };
  LowStateC bad = s;
  bad.crc ^= 0x10u;
  expect_counted(bad, &hal::Go2Stats::bad_crc);
  bad = s;
  bad.motor_state[2].q = std::numeric_limits<float>::quiet_NaN();
  bad.crc = hal::go2::crc_of(bad);
  expect_counted(bad, &hal::Go2Stats::non_finite);
  bad = s;
  bad.head = {0x00, 0x00};
  bad.crc = hal::go2::crc_of(bad);
  expect_counted(bad, &hal::Go2Stats::bad_head);

  // Commands arrive with a valid CRC and in the Go2's order.
  const msg::JointCommand cmd = stand_command(0.05);
  LowCmdC rx;
  ASSERT_TRUE(wait_for([&] {
    h->write_command(cmd);
    std::this_thread::sleep_for(5ms);
    return robot.take(rx);
  }));
  EXPECT_EQ(rx.crc, quadpips::testing::go2_crc_bitwise(reinterpret_cast<const std::uint8_t*>(&rx), 202));
  EXPECT_EQ(rx.head[0], 0xFE);
  EXPECT_EQ(rx.level_flag, 0xFF);
  EXPECT_FLOAT_EQ(rx.motor_cmd[3].q, static_cast<float>(cmd.q[0]));          // LF_HAA = FL hip
  EXPECT_FLOAT_EQ(rx.motor_cmd[0].q, static_cast<float>(cmd.q[3]));          // RF_HAA = FR hip
  EXPECT_FLOAT_EQ(rx.motor_cmd[11].tau, static_cast<float>(cmd.tau_ff[8]));  // LH_KFE = RL calf
  EXPECT_EQ(rx.motor_cmd[3].mode, 0x01);

  // A NaN command is refused; the previous good one keeps going out.
  msg::JointCommand nan_cmd = stand_command(0.2);
  nan_cmd.q[5] = std::numeric_limits<double>::quiet_NaN();
  const std::uint64_t rejected = h->counters().rejected_commands;
  LowCmdC rx2;
  ASSERT_TRUE(wait_for([&] {
    h->write_command(nan_cmd);
    std::this_thread::sleep_for(5ms);
    return robot.take(rx2);
  }));
  EXPECT_GT(h->counters().rejected_commands, rejected);
  EXPECT_EQ(h->stats().last_rejection, hal::CommandCheck::kNonFinite);
  EXPECT_EQ(std::memcmp(&rx, &rx2, sizeof rx), 0);

  // An out-of-limit command too (RF_HAA beyond the URDF's 1.0472).
  msg::JointCommand far = stand_command(0.0);
  far.q[3] = 1.3;
  h->write_command(far);
  EXPECT_EQ(h->stats().last_rejection, hal::CommandCheck::kPositionLimit);
}

// What allocates: measured, then asserted, so a Fast DDS upgrade that starts allocating per call
// shows up here. (Not under ASan/TSan-specific counting differences: operator new is counted
// everywhere, malloc where counts_malloc().)
TEST(Go2Hal, AllocationFreeAfterWarmUp) {
  QUADPIPS_REQUIRE_DDS_SOCKETS();
  auto h = hal::make_go2_hal(loopback_config());
  FastDdsRobot robot;
  ASSERT_TRUE(wait_for([&] { return h->stats().lowcmd_readers >= 1 && h->stats().lowstate_writers >= 1; }));
  AllocProbe probe;
  h->set_listener_probe(&probe);

  const msg::JointCommand cmd = stand_command(0.0);
  msg::SensorSnapshot snap;
  LowStateC s;
  hal::go2::encode_state(known_snapshot(), 1.0, s);
  // Warm-up at 1 kHz for 0.7 s: Fast DDS's initial discovery announcements (5 x 100 ms) are over.
  // The first write after a discovery change allocated once (20 bytes) in our measurements.
  const auto warm_end = std::chrono::steady_clock::now() + 700ms;
  while (std::chrono::steady_clock::now() < warm_end) {
    robot.publish(s);
    h->write_command(cmd);
    (void)h->read_sensors(snap);
    std::this_thread::sleep_for(1ms);
  }
  probe.armed = true;

  std::uint64_t write_allocs = 0, read_allocs = 0;
  constexpr int kIters = 500;
  for (int i = 0; i < kIters; ++i) {
    robot.publish(s);  // the robot's thread is not measured
    {
      quadpips::testing::AllocationCounter c;
      h->write_command(cmd);
      write_allocs += c.count();
    }
    {
      quadpips::testing::AllocationCounter c;
      (void)h->read_sensors(snap);
      read_allocs += c.count();
    }
    std::this_thread::sleep_for(1ms);
  }
  std::this_thread::sleep_for(20ms);
  h->set_listener_probe(nullptr);
  std::printf(
      "go2 allocations: write_command %llu in %d calls; read_sensors %llu in %d; listener %llu in %llu "
      "calls (%llu samples)\n",
      static_cast<unsigned long long>(write_allocs), kIters, static_cast<unsigned long long>(read_allocs),
      kIters, static_cast<unsigned long long>(probe.allocations.load()),
      static_cast<unsigned long long>(probe.calls.load()),
      static_cast<unsigned long long>(probe.samples.load()));
  EXPECT_EQ(read_allocs, 0u);
  EXPECT_EQ(write_allocs, 0u);
  EXPECT_GT(probe.samples.load(), 0u);
  EXPECT_EQ(probe.allocations.load(), 0u);
}
