// Writes the binary seed corpora of the fuzz targets (tests/fuzz/corpus/<target>/): valid inputs
// each target's fuzzing starts from. Run after a format changes:
//   build-fuzz/tests/fuzz/fuzz_make_seeds tests/fuzz/corpus
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "hal/can/can_protocol.hpp"
#include "hal/go2/go2_protocol.hpp"
#include "hal/log/log_format.hpp"

namespace {
using namespace quadpips;
namespace fs = std::filesystem;

void write(const fs::path& p, const void* data, std::size_t n) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary).write(static_cast<const char*>(data), static_cast<std::streamsize>(n));
}

msg::SensorSnapshot standing(double t) {
  msg::SensorSnapshot s;
  s.q = {0, 0.8, -1.5, 0, 0.8, -1.5, 0, 0.8, -1.5, 0, 0.8, -1.5};
  s.dq[1] = 0.3 * t;
  s.tau[2] = -4.0;
  s.imu.orientation = {1, 0, 0, 0};
  s.imu.accel = {0, 0, 9.81};
  return s;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_make_seeds <corpus dir>\n");
    return 2;
  }
  const fs::path dir = argv[1];
  // go2_state: a flag byte (CRC kept as encoded), then two LowStates.
  {
    std::vector<std::uint8_t> b{0};
    for (int k = 0; k < 2; ++k) {
      hal::go2::LowStateC s{};
      hal::go2::encode_state(standing(k), 1.0, s);
      const auto* p = reinterpret_cast<const std::uint8_t*>(&s);
      b.insert(b.end(), p, p + sizeof s);
    }
    write(dir / "go2_state" / "standing", b.data(), b.size());
  }
  // can_reply: a length byte before each frame, replies of 6, 7 and 8 bytes.
  {
    std::vector<std::uint8_t> b;
    const hal::can::MotorRange range{};
    for (std::size_t len : {6u, 7u, 8u}) {
      hal::can::MitReply r;
      r.id = static_cast<std::uint8_t>(len);
      r.p = 0.5;
      r.v = -1.0;
      r.t = 2.0;
      r.has_temperature = len >= 7;
      r.temperature = 40;
      r.has_error = len == 8;
      std::uint8_t frame[8]{};
      const std::size_t n = hal::can::encode_reply(r, range, len, frame);
      b.push_back(static_cast<std::uint8_t>(n));
      b.insert(b.end(), frame, frame + n);
    }
    write(dir / "can_reply" / "replies", b.data(), b.size());
  }
  // log_reader: a small closed log, sensors and commands over 5 ms.
  {
    const fs::path p = dir / "log_reader" / "short.qlog";
    fs::create_directories(p.parent_path());
    hal::log::LogWriter w;
    hal::log::LogMeta meta;
    meta.robot = "go2";
    meta.backend = "sim";
    meta.config_text = "robot: robots/go2.yaml\n";
    meta.seed = 1;
    w.open(p.string(), meta, 1u << 16);
    for (std::uint64_t k = 0; k < 5; ++k) {
      const TimeNs t = static_cast<TimeNs>(k) * kNsPerMs;
      w.write(hal::log::RecordType::kSync, t, k, nullptr, 0);
      msg::SensorSnapshot s = standing(static_cast<double>(k));
      s.t_sample = t;
      s.seq = k;
      w.write(hal::log::RecordType::kSensors, t, k, &s, sizeof s);
      msg::JointCommand c{};
      c.t_sample = t;
      c.q = s.q;
      w.write(hal::log::RecordType::kCommand, t, k, &c, sizeof c);
    }
    w.close();
  }
  return 0;
}
