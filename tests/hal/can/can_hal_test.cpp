// CanHal over the socketpair seam, with fake MIT-mode motors answering on the other ends; plus a
// real SocketCAN (vcan0) run where that interface exists.
#include "hal/can/can_hal.hpp"

#include <gtest/gtest.h>
#include <net/if.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "common/testing/alloc_counter.hpp"
#include "common/testing/source_tree.hpp"

using namespace quadpips;
using namespace quadpips::hal;
using can::CanBus;
using can::FdCanBus;

namespace {

std::string source_dir() { return ::quadpips::testing::source_dir(); }

// Two buses, one per pair of legs; ids restart on each bus. Right hips turn the other way, knees
// have a 1.5 belt ratio (and the bigger AK10-9), hind thighs a zero offset.
const char* kYaml = R"(
buses:
  - {name: front, interface: can0}
  - {name: hind, interface: can1, bitrate: 1000000}
model: AK80-9
joints:
  - {bus: front, id: 1}
  - {bus: front, id: 2}
  - {bus: front, id: 3, model: AK10-9, ratio: 1.5}
  - {bus: front, id: 4, direction: -1}
  - {bus: front, id: 5}
  - {bus: front, id: 6, model: AK10-9, ratio: 1.5}
  - {bus: hind, id: 1}
  - {bus: hind, id: 2, offset: 0.1}
  - {bus: hind, id: 3, model: AK10-9, ratio: 1.5}
  - {bus: hind, id: 4, direction: -1}
  - {bus: hind, id: 5, offset: 0.1}
  - {bus: hind, id: 6, model: AK10-9, ratio: 1.5, range: {v_min: -65, v_max: 65}}
)";

CanConfig test_config(const std::string& extra = "") {
  const auto n = config::Node::load_string(
      std::string(kYaml) + "robot: " + source_dir() + "/config/robots/go2.yaml\n" + extra, "can.yaml");
  return read_can_config(n);
}

// A set of MIT-mode motors on the far end of the buses. Each answers a command with a reply that
// reports the commanded position and velocity and the commanded torque (perfect tracking).
struct FakeMotors {
  struct Motor {
    can::MotorRange range;
    can::MitCommand last{};
    can::Payload last_raw{};
    int commands = 0, enters = 0, exits = 0, zeros = 0;
    bool silent = false;
    std::size_t reply_len = 8;
    std::uint8_t error = 0;
  };
  std::vector<std::unique_ptr<FdCanBus>> ends;
  std::vector<std::map<std::uint8_t, Motor>> motors;  // per bus

  void poll() {
    for (std::size_t b = 0; b < ends.size(); ++b) {
      can_frame f{};
      while (ends[b]->receive(f) == CanBus::Rx::kFrame) {
        auto it = motors[b].find(static_cast<std::uint8_t>(f.can_id));
        if (it == motors[b].end()) continue;
        Motor& m = it->second;
        switch (can::classify(f.data, f.len)) {
          case can::Special::kEnter:
            ++m.enters;
            continue;
          case can::Special::kExit:
            ++m.exits;
            continue;
          case can::Special::kZero:
            ++m.zeros;
            continue;
          case can::Special::kNone:
            break;
        }
        can::Payload p{};
        std::memcpy(p.data(), f.data, 8);
        m.last_raw = p;
        m.last = can::unpack_command(p, m.range);
        ++m.commands;
        if (m.silent) continue;
        can::MitReply rep;
        rep.id = it->first;
        rep.p = m.last.p;
        rep.v = m.last.v;
        rep.t = m.last.t;
        rep.temperature = 30.0 + it->first;
        rep.error = m.error;
        can_frame r{};
        r.can_id = 0;  // master id
        r.len = static_cast<std::uint8_t>(can::encode_reply(rep, m.range, m.reply_len, r.data));
        ends[b]->send(r);
      }
    }
  }
  Motor& at(std::size_t bus, std::uint8_t id) { return motors[bus].at(id); }
};

struct Rig {
  std::unique_ptr<CanHal> hal;
  FakeMotors fake;
  CanConfig cfg;
};

Rig make_rig(const CanConfig& cfg) {
  Rig r;
  r.cfg = cfg;
  std::vector<std::unique_ptr<CanBus>> buses;
  for (const auto& b : cfg.buses) {
    auto [mine, theirs] = can::make_socketpair_buses(b.name);
    buses.push_back(std::move(mine));
    r.fake.ends.push_back(std::move(theirs));
    r.fake.motors.emplace_back();
  }
  for (const auto& j : cfg.joints) r.fake.motors[j.bus][j.id].range = j.range;
  r.hal = make_can_hal(cfg, std::move(buses));
  r.fake.poll();  // consume "enter motor mode"
  return r;
}

msg::JointCommand active_command() {
  msg::JointCommand c;
  c.mode = msg::CommandMode::kActive;
  for (std::size_t j = 0; j < 12; ++j) {
    const std::size_t k = j % 3;
    c.q[j] = (k == 0 ? 0.05 : (k == 1 ? 0.8 : -1.5)) + 0.01 * static_cast<double>(j);
    c.dq[j] = 0.2 * static_cast<double>(j) - 1.0;
    c.kp[j] = 30.0 + static_cast<double>(j);
    c.kd[j] = 1.0 + 0.1 * static_cast<double>(j);
    c.tau_ff[j] = 0.5 * static_cast<double>(j) - 2.0;
  }
  return c;
}

void inject(FdCanBus& end, canid_t id, std::uint8_t len, std::initializer_list<std::uint8_t> bytes) {
  can_frame f{};
  f.can_id = id;
  f.len = len;
  std::size_t i = 0;
  for (auto b : bytes) f.data[i++] = b;
  ASSERT_TRUE(end.send(f));
}

}  // namespace

TEST(CanConfig, ReadsTheMap) {
  const CanConfig c = test_config();
  ASSERT_EQ(c.buses.size(), 2u);
  EXPECT_EQ(c.buses[1].socket.interface, "can1");
  EXPECT_EQ(c.buses[0].reply_can_id, -1);
  EXPECT_EQ(c.joints[8].bus, 1u);
  EXPECT_EQ(c.joints[8].id, 3);
  EXPECT_EQ(c.joints[8].range.t_max, 65.0);
  EXPECT_EQ(c.joints[0].range.t_max, 18.0);
  EXPECT_EQ(c.joints[3].direction, -1.0);
  EXPECT_EQ(c.joints[7].offset, 0.1);
  EXPECT_EQ(c.joints[11].range.v_max, 65.0);
  EXPECT_TRUE(c.enter_motor_mode);
  EXPECT_NEAR(c.limits.joint[0].q_max, 1.0472, 1e-4);
}

TEST(CanConfig, ErrorsNameTheJoint) {
  auto expect_error = [](const std::string& yaml, const std::string& needle) {
    try {
      read_can_config(config::Node::load_string(yaml, "can.yaml"));
      FAIL() << "expected a ConfigError for " << needle;
    } catch (const config::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  std::string dup = kYaml;
  dup.replace(dup.find("{bus: front, id: 2}"), 19, "{bus: front, id: 1}");
  expect_error(dup + "robot: x.yaml\n", "already used by LF_HAA");
  std::string nobus = kYaml;
  nobus.replace(nobus.find("{bus: hind, id: 1}"), 18, "{bus: mid, id: 1}");
  expect_error(nobus, "LH_HAA: no bus named 'mid'");
  std::string model = kYaml;
  model.replace(model.find("model: AK80-9"), 13, "model: AK60-6");
  expect_error(model, "expected one of AK80-9");
}

TEST(CanHal, EntersMotorModeAndExitsOnClose) {
  Rig r = make_rig(test_config());
  for (const auto& j : r.cfg.joints) EXPECT_EQ(r.fake.at(j.bus, j.id).enters, 1);
  FakeMotors fake = std::move(r.fake);
  r.hal.reset();
  fake.poll();
  for (const auto& j : r.cfg.joints) EXPECT_EQ(fake.at(j.bus, j.id).exits, 1);
}

TEST(CanHal, CommandsReachTheRightMotorsMapped) {
  Rig r = make_rig(test_config());
  const msg::JointCommand c = active_command();
  r.hal->write_command(c);
  r.fake.poll();
  EXPECT_EQ(r.hal->counters().commands, 1u);
  EXPECT_EQ(r.hal->stats().frames_sent, 24u);  // 12 enter + 12 commands
  for (std::size_t j = 0; j < 12; ++j) {
    const CanJoint& cj = r.cfg.joints[j];
    const auto& m = r.fake.at(cj.bus, cj.id);
    const can::MotorRange& mr = cj.range;
    ASSERT_EQ(m.commands, 1) << j;
    const double p = cj.direction * (c.q[j] - cj.offset) * cj.ratio;
    EXPECT_NEAR(m.last.p, p, can::quantisation_bound(mr.p_min, mr.p_max, 16) + 1e-12) << j;
    EXPECT_NEAR(m.last.v, cj.direction * c.dq[j] * cj.ratio,
                can::quantisation_bound(mr.v_min, mr.v_max, 12) + 1e-12)
        << j;
    EXPECT_NEAR(m.last.kp, c.kp[j] / (cj.ratio * cj.ratio),
                can::quantisation_bound(mr.kp_min, mr.kp_max, 12) + 1e-12)
        << j;
    EXPECT_NEAR(m.last.kd, c.kd[j] / (cj.ratio * cj.ratio),
                can::quantisation_bound(mr.kd_min, mr.kd_max, 12) + 1e-12)
        << j;
    EXPECT_NEAR(m.last.t, cj.direction * c.tau_ff[j] / cj.ratio,
                can::quantisation_bound(mr.t_min, mr.t_max, 12) + 1e-12)
        << j;
  }
  // Spot checks against hand values: RF_HAA (front id 4) turns the other way.
  EXPECT_NEAR(r.fake.at(0, 4).last.p, -(0.05 + 0.03), 2e-4);
  // LH_HFE (hind id 2): offset 0.1.
  EXPECT_NEAR(r.fake.at(1, 2).last.p, 0.8 + 0.07 - 0.1, 2e-4);
}

TEST(CanHal, RepliesBecomeSnapshots) {
  Rig r = make_rig(test_config());
  msg::SensorSnapshot s;
  EXPECT_FALSE(r.hal->read_sensors(s));
  EXPECT_EQ(r.hal->counters().stale_reads, 1u);
  r.fake.at(0, 2).reply_len = 6;  // the short variants too
  r.fake.at(1, 5).reply_len = 7;
  const msg::JointCommand c = active_command();
  r.hal->write_command(c);
  r.fake.poll();
  r.hal->sync(0);
  ASSERT_TRUE(r.hal->read_sensors(s));
  EXPECT_EQ(s.seq, 1u);
  EXPECT_EQ(s.fault_flags, can::fault::kNoImu);  // every motor answered, no errors
  EXPECT_GE(s.t_sample, 0);
  EXPECT_LT(s.t_sample, kNsPerSec);  // on the logical clock after sync(0)
  for (std::size_t j = 0; j < 12; ++j) {
    const CanJoint& cj = r.cfg.joints[j];
    const can::MotorRange& mr = cj.range;
    // Command and reply each quantise once; the mapping divides position by the ratio.
    EXPECT_NEAR(s.q[j], c.q[j], 2 * can::quantisation_bound(mr.p_min, mr.p_max, 16) / cj.ratio + 1e-9) << j;
    EXPECT_NEAR(s.dq[j], c.dq[j], 2 * can::quantisation_bound(mr.v_min, mr.v_max, 12) / cj.ratio + 1e-9) << j;
    EXPECT_NEAR(s.tau[j], c.tau_ff[j], 2 * can::quantisation_bound(mr.t_min, mr.t_max, 12) * cj.ratio + 1e-9)
        << j;
  }
  EXPECT_EQ(r.hal->stats().replies, 12u);
  EXPECT_EQ(r.hal->stats().motor_temperature[3], 34.0);  // front id 4
  EXPECT_EQ(r.hal->stats().motor_temperature[1], 0.0);   // 6-byte reply: none
  EXPECT_FALSE(r.hal->read_sensors(s));                  // nothing new
}

TEST(CanHal, SilentMotorAndMotorErrorAreFlagged) {
  Rig r = make_rig(test_config());
  r.fake.at(0, 3).silent = true;  // LF_KFE
  r.fake.at(1, 4).error = 1;      // RH_HAA over-temperature
  r.hal->write_command(active_command());
  r.fake.poll();
  msg::SensorSnapshot s;
  ASSERT_TRUE(r.hal->read_sensors(s));
  EXPECT_EQ(s.fault_flags & can::fault::kNoReplyMask, 1u << 2);
  EXPECT_EQ(s.fault_flags & (1u << (can::fault::kMotorErrorShift + 9)),
            1u << (can::fault::kMotorErrorShift + 9));
  EXPECT_EQ(r.hal->stats().motor_error[9], 1);
}

TEST(CanHal, MalformedAndUnknownFramesAreCountedAndDropped) {
  Rig r = make_rig(test_config());
  FdCanBus& front = *r.fake.ends[0];
  // Not one can_frame: 5 raw bytes on the socket.
  const std::uint8_t junk[5] = {1, 2, 3, 4, 5};
  ASSERT_EQ(::write(front.fd(), junk, sizeof junk), 5);
  inject(front, 0, 3, {1, 2, 3});                                    // too short for a reply
  inject(front, CAN_EFF_FLAG | 0x100, 8, {1, 0, 0, 0, 0, 0, 0, 0});  // extended frame
  inject(front, CAN_RTR_FLAG, 0, {});                                // remote request
  inject(front, 0, 8, {42, 0x80, 0, 0x80, 0x08, 0, 30, 0});          // id 42: nobody's
  inject(front, 0, 8, {1, 0x80, 0x00, 0x80, 0x08, 0x00, 25, 0});     // LF_HAA at p = 0: valid
  msg::SensorSnapshot s;
  ASSERT_TRUE(r.hal->read_sensors(s));
  EXPECT_EQ(r.hal->counters().bad_messages, 5u);
  EXPECT_EQ(r.hal->stats().malformed, 4u);
  EXPECT_EQ(r.hal->stats().unknown_id, 1u);
  EXPECT_EQ(r.hal->stats().replies, 1u);
  EXPECT_NEAR(s.q[0], 0.0, 2e-4);
  EXPECT_EQ(s.fault_flags & can::fault::kNoReplyMask, 0xFFEu);  // only LF_HAA answered
}

TEST(CanHal, ReplyIdFilter) {
  CanConfig cfg = test_config();
  cfg.buses[0].reply_can_id = 0x10;
  Rig r = make_rig(cfg);
  inject(*r.fake.ends[0], 0x00, 8, {1, 0x80, 0, 0x80, 0x08, 0, 25, 0});  // wrong arbitration id
  inject(*r.fake.ends[0], 0x10, 8, {2, 0x80, 0, 0x80, 0x08, 0, 25, 0});
  msg::SensorSnapshot s;
  ASSERT_TRUE(r.hal->read_sensors(s));
  EXPECT_EQ(r.hal->stats().unknown_id, 1u);
  EXPECT_EQ(r.hal->stats().replies, 1u);
}

TEST(CanHal, RefusedCommandResendsThePreviousOne) {
  Rig r = make_rig(test_config());
  r.hal->write_command(active_command());
  r.fake.poll();
  const can::Payload before = r.fake.at(1, 6).last_raw;
  msg::JointCommand bad = active_command();
  bad.q[0] += 0.3;
  bad.tau_ff[11] = std::numeric_limits<double>::quiet_NaN();
  r.hal->write_command(bad);
  r.fake.poll();
  EXPECT_EQ(r.hal->counters().rejected_commands, 1u);
  EXPECT_EQ(r.hal->stats().last_rejection, CommandCheck::kNonFinite);
  EXPECT_EQ(r.fake.at(1, 6).commands, 2);  // the drives keep getting (and answering) commands
  EXPECT_EQ(r.fake.at(1, 6).last_raw, before);
  msg::JointCommand far = active_command();
  far.q[1] = 5.0;  // beyond LF_HFE's URDF limit
  r.hal->write_command(far);
  EXPECT_EQ(r.hal->stats().last_rejection, CommandCheck::kPositionLimit);
}

TEST(CanHal, PassiveAndDamp) {
  Rig r = make_rig(test_config());
  msg::JointCommand c = active_command();
  c.mode = msg::CommandMode::kDamp;
  r.hal->write_command(c);
  r.fake.poll();
  for (std::size_t j = 0; j < 12; ++j) {
    const CanJoint& cj = r.cfg.joints[j];
    const auto& m = r.fake.at(cj.bus, cj.id);
    EXPECT_NEAR(m.last.kp, 0.0, 0.07) << j;  // 500 / 4095 / 2
    EXPECT_NEAR(m.last.kd, c.kd[j] / (cj.ratio * cj.ratio), 1e-3) << j;
    EXPECT_NEAR(m.last.v, 0.0, 0.02) << j;
    EXPECT_NEAR(m.last.t, 0.0, 0.02) << j;
  }
  c.mode = msg::CommandMode::kPassive;
  r.hal->write_command(c);
  r.fake.poll();
  for (const auto& cj : r.cfg.joints) {
    const auto& m = r.fake.at(cj.bus, cj.id);
    EXPECT_EQ(m.last_raw[3] & 0x0F, 0);  // kp = 0
    EXPECT_EQ(m.last_raw[4], 0);
    EXPECT_EQ(m.last_raw[5], 0);  // kd = 0
    EXPECT_EQ(m.last_raw[6] & 0xF0, 0);
    EXPECT_NEAR(m.last.t, 0.0, 0.02);
  }
}

TEST(CanHal, ClampsToTheDriveRange) {
  Rig r = make_rig(test_config());
  msg::JointCommand c = active_command();
  c.tau_ff[0] = 20.0;  // within the URDF's 23.7 N m, beyond the AK80-9's 18
  r.hal->write_command(c);
  r.fake.poll();
  EXPECT_EQ(r.hal->stats().clamped, 1u);
  EXPECT_NEAR(r.fake.at(0, 1).last.t, 18.0, 1e-9);
}

TEST(CanHal, ReadIsBounded) {
  CanConfig cfg = test_config();
  cfg.max_frames_per_read = 8;
  Rig r = make_rig(cfg);
  for (int i = 0; i < 20; ++i) inject(*r.fake.ends[0], 0, 8, {1, 0x80, 0, 0x80, 0x08, 0, 25, 0});
  msg::SensorSnapshot s;
  ASSERT_TRUE(r.hal->read_sensors(s));
  EXPECT_EQ(r.hal->stats().replies, 8u);
  ASSERT_TRUE(r.hal->read_sensors(s));
  ASSERT_TRUE(r.hal->read_sensors(s));
  EXPECT_EQ(r.hal->stats().replies, 20u);
  EXPECT_FALSE(r.hal->read_sensors(s));
}

TEST(CanHal, ControlLoopIsAllocationFree) {
  Rig r = make_rig(test_config());
  const msg::JointCommand c = active_command();
  msg::SensorSnapshot s;
  std::uint64_t allocs = 0;
  int snaps = 0;
  for (int i = 0; i < 200; ++i) {
    {
      quadpips::testing::AllocationCounter a;
      r.hal->write_command(c);
      allocs += a.count();
    }
    r.fake.poll();  // the fake motors are not measured
    {
      quadpips::testing::AllocationCounter a;
      snaps += r.hal->read_sensors(s) ? 1 : 0;
      r.hal->sync(i * kNsPerMs);
      allocs += a.count();
    }
  }
  EXPECT_EQ(allocs, 0u);
  EXPECT_EQ(snaps, 200);
}

TEST(SocketCan, MissingInterfaceIsAClearError) {
  try {
    (void)can::open_socketcan({"nosuchcan7", 1'000'000, false});
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("nosuchcan7"), std::string::npos) << e.what();
  }
}

// The real SocketCAN path, on a virtual bus. Needs an existing vcan0 (modprobe vcan;
// ip link add dev vcan0 type vcan; ip link set vcan0 up): skipped where there is none.
TEST(SocketCan, VcanRoundTrip) {
  if (if_nametoindex("vcan0") == 0) {
    GTEST_SKIP() << "no vcan0 interface here (the vcan kernel module is missing or vcan0 was not created); "
                    "the socketpair seam covers the same code above";
  }
  CanConfig cfg = test_config();
  cfg.buses.resize(1);
  for (std::size_t j = 0; j < 12; ++j) {
    cfg.joints[j].bus = 0;
    cfg.joints[j].id = static_cast<std::uint8_t>(j + 1);
  }
  std::vector<std::unique_ptr<CanBus>> buses;
  buses.push_back(can::open_socketcan({"vcan0", 1'000'000, false}));
  FakeMotors fake;
  fake.ends.push_back(can::open_socketcan({"vcan0", 1'000'000, false}));
  fake.motors.emplace_back();
  for (const auto& j : cfg.joints) fake.motors[0][j.id].range = j.range;
  auto h = make_can_hal(cfg, std::move(buses));
  const msg::JointCommand c = active_command();
  msg::SensorSnapshot s;
  bool got = false;
  for (int i = 0; i < 100 && !got; ++i) {
    h->write_command(c);
    usleep(1000);
    fake.poll();
    usleep(1000);
    got = h->read_sensors(s) && (s.fault_flags & can::fault::kNoReplyMask) == 0;
  }
  ASSERT_TRUE(got);
  for (std::size_t j = 0; j < 12; ++j) EXPECT_NEAR(s.q[j], c.q[j], 1e-3) << j;
}
