#pragma once
// Shared pieces of the hal/log tests: a deterministic fake backend that allocates nothing, exact
// (bitwise) comparisons of the message structs, and a driving loop that keeps what it was handed.
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <unistd.h>
#include <vector>

#include <gtest/gtest.h>

#include "hal/hal.hpp"
#include "hal/log/log_format.hpp"

namespace quadpips::hal::testing {

// Each sync() offers one snapshot and one ground truth; every `depth_every` syncs a depth frame.
class FakeHal final : public Hal {
 public:
  int depth_every = 10;
  int depth_width = 64, depth_height = 48;
  bool have_ground_truth = true;
  msg::JointCommand last_command{};

  const char* backend() const override { return "fake"; }
  void sync(TimeNs t) override {
    now_ = t;
    ++tick_;
    fresh_sensors_ = true;
    if (depth_every > 0 && tick_ % depth_every == 0) fresh_depth_ = true;
  }
  bool read_sensors(msg::SensorSnapshot& out) override {
    if (!fresh_sensors_) {
      ++c_.stale_reads;
      return false;
    }
    fresh_sensors_ = false;
    const double k = static_cast<double>(tick_);
    out.t_sample = now_;
    out.seq = static_cast<std::uint64_t>(tick_);
    for (std::size_t j = 0; j < msg::kJoints; ++j) {
      const double jj = static_cast<double>(j);
      out.q[j] = std::sin(0.01 * k + jj);
      out.dq[j] = std::cos(0.013 * k + jj);
      out.tau[j] = 0.1 * jj - 0.001 * k;
    }
    out.imu.orientation = {std::cos(0.001 * k), 0.0, std::sin(0.001 * k), 0.0};
    out.imu.gyro = {0.01 * k, -0.02, 0.03};
    out.imu.accel = {0.1, 0.2, 9.81 + 1e-3 * k};
    out.foot_force = {10 + k, 20, 30, 40};
    out.fault_flags = static_cast<std::uint32_t>(tick_ & 0xff);
    ++c_.snapshots;
    return true;
  }
  bool read_depth(msg::DepthImage& out) override {
    if (!fresh_depth_) return false;
    fresh_depth_ = false;
    out.t_sample = now_;
    out.width = depth_width;
    out.height = depth_height;
    out.fx = 300.0f;
    out.fy = 301.0f;
    out.cx = static_cast<float>(depth_width) / 2;
    out.cy = static_cast<float>(depth_height) / 2;
    out.world_T_camera.translation = {0.001 * static_cast<double>(tick_), 0.0, 0.4};
    const std::size_t n = static_cast<std::size_t>(depth_width) * static_cast<std::size_t>(depth_height);
    for (std::size_t i = 0; i < n; ++i) {
      out.depth[i] = i % 7 == 0 ? std::numeric_limits<float>::quiet_NaN()
                                : 0.5f + 0.001f * static_cast<float>(i % 1000) + static_cast<float>(tick_);
    }
    ++c_.depth_frames;
    return true;
  }
  bool ground_truth(msg::GroundTruth& out) override {
    if (!have_ground_truth) return false;
    const double k = static_cast<double>(tick_);
    out.t_sample = now_;
    out.world_T_base.translation = {0.001 * k, 0.0, 0.3};
    out.linear_velocity = {1.0, 0.0, 0.0};
    out.angular_velocity = {0.0, 0.0, 0.01 * k};
    out.foot_contact = {true, tick_ % 2 == 0, true, false};
    for (std::size_t i = 0; i < msg::kLegs; ++i) out.foot_position[i] = {static_cast<double>(i), k, 0.0};
    return true;
  }
  void write_command(const msg::JointCommand& cmd) override {
    last_command = cmd;
    ++c_.commands;
  }
  HalCounters counters() const override { return c_; }

 private:
  TimeNs now_ = 0;
  std::int64_t tick_ = 0;
  bool fresh_sensors_ = true, fresh_depth_ = false;
  HalCounters c_{};
};

template <typename A>
bool bits(const A& a, const A& b) {  // arrays and padding-free aggregates of one scalar type
  return std::memcmp(&a, &b, sizeof a) == 0;
}
inline bool same(const msg::PoseData& a, const msg::PoseData& b) {
  return bits(a.rotation, b.rotation) && bits(a.translation, b.translation);
}
inline bool same(const msg::SensorSnapshot& a, const msg::SensorSnapshot& b) {
  return a.t_sample == b.t_sample && a.seq == b.seq && bits(a.q, b.q) && bits(a.dq, b.dq) && bits(a.tau, b.tau) &&
         bits(a.imu.orientation, b.imu.orientation) && bits(a.imu.gyro, b.imu.gyro) &&
         bits(a.imu.accel, b.imu.accel) && bits(a.foot_force, b.foot_force) && a.fault_flags == b.fault_flags;
}
inline bool same(const msg::GroundTruth& a, const msg::GroundTruth& b) {
  return a.t_sample == b.t_sample && same(a.world_T_base, b.world_T_base) && bits(a.linear_velocity, b.linear_velocity) &&
         bits(a.angular_velocity, b.angular_velocity) && bits(a.foot_contact, b.foot_contact) &&
         bits(a.foot_position, b.foot_position);
}
inline bool same(const msg::JointCommand& a, const msg::JointCommand& b) {
  return a.t_sample == b.t_sample && a.mode == b.mode && bits(a.q, b.q) && bits(a.dq, b.dq) && bits(a.kp, b.kp) &&
         bits(a.kd, b.kd) && bits(a.tau_ff, b.tau_ff);
}

// A depth frame by its fields and the bits of its used pixels.
struct DepthDigest {
  TimeNs t_sample = 0;
  int width = 0, height = 0;
  std::uint64_t hash = 0;
  bool operator==(const DepthDigest&) const = default;
};
inline DepthDigest digest(const msg::DepthImage& d) {
  DepthDigest g{d.t_sample, d.width, d.height, 0};
  const auto n = static_cast<std::size_t>(d.width) * static_cast<std::size_t>(d.height);
  std::uint64_t h = log::fnv1a64(std::string_view(reinterpret_cast<const char*>(d.depth.data()), n * sizeof(float)));
  for (const float f : {d.fx, d.fy, d.cx, d.cy}) h = (h ^ std::bit_cast<std::uint32_t>(f)) * 0x100000001b3ull;
  for (const double v : d.world_T_camera.translation) h = (h ^ std::bit_cast<std::uint64_t>(v)) * 0x100000001b3ull;
  for (const double v : d.world_T_camera.rotation) h = (h ^ std::bit_cast<std::uint64_t>(v)) * 0x100000001b3ull;
  g.hash = h;
  return g;
}

// What a run handed out and wrote, with the tick of each.
struct Trace {
  std::vector<std::pair<std::int64_t, msg::SensorSnapshot>> sensors;
  std::vector<std::pair<std::int64_t, msg::GroundTruth>> ground_truth;
  std::vector<std::pair<std::int64_t, DepthDigest>> depth;
  std::vector<std::pair<std::int64_t, msg::JointCommand>> commands;
};

// The controller: tick, newest snapshot, newest depth frame (nullptr before the first), the
// command to write; false: write nothing this tick.
using Controller = std::function<bool(std::int64_t, const msg::SensorSnapshot&, const msg::DepthImage*, msg::JointCommand&)>;

// The simple loop of a deterministic executive: sync, read sensors (+ ground truth), poll the
// camera every `depth_poll` ticks, compute and write the command.
inline Trace drive(Hal& hal, std::int64_t ticks, const Controller& ctrl, std::int64_t depth_poll = 5) {
  Trace tr;
  auto img = std::make_unique<msg::DepthImage>();
  bool have_img = false;
  msg::SensorSnapshot s{};
  for (std::int64_t k = 0; k < ticks; ++k) {
    hal.sync(k * kNsPerMs);
    if (hal.read_sensors(s)) tr.sensors.emplace_back(k, s);
    msg::GroundTruth gt{};
    if (hal.ground_truth(gt)) tr.ground_truth.emplace_back(k, gt);
    if (k % depth_poll == 0 && hal.read_depth(*img)) {
      have_img = true;
      tr.depth.emplace_back(k, digest(*img));
    }
    msg::JointCommand cmd{};
    if (ctrl(k, s, have_img ? img.get() : nullptr, cmd)) {
      hal.write_command(cmd);
      tr.commands.emplace_back(k, cmd);
    }
  }
  return tr;
}

inline std::filesystem::path temp_dir() {
  return std::filesystem::path(::testing::TempDir()) / ("quadpips_log_" + std::to_string(::getpid()));
}
inline std::string temp_log(const std::string& name) {
  std::filesystem::create_directories(temp_dir());
  return (temp_dir() / (name + ".qlog")).string();
}
// The logs (some with full-size depth frames) go when the test program ends.
struct TempLogCleanup : ::testing::Environment {
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(temp_dir(), ec);
  }
};
inline ::testing::Environment* const kTempLogCleanup = ::testing::AddGlobalTestEnvironment(new TempLogCleanup);

}  // namespace quadpips::hal::testing
