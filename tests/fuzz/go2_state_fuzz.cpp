// libFuzzer target: the Go2 LowState decoder (hal/go2) on arbitrary bytes, as a sequence of
// LowStates through one decoder (its motor-lost counters carry over). The first byte chooses
// whether the CRC is made valid, so the value checks behind it are reached too. Whatever arrives,
// decode returns a status; on kOk everything it wrote is finite and inside the plausibility bounds.
#include <cmath>
#include <cstdint>
#include <cstring>

#include "hal/go2/go2_protocol.hpp"

namespace {
using namespace quadpips;

hal::go2::StateCheck check() {
  hal::go2::StateCheck c;
  c.q_lo.fill(-3.0);
  c.q_hi.fill(3.0);
  return c;
}

void require(bool ok) {
  if (!ok) __builtin_trap();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const bool fix_crc = (data[0] & 1u) != 0;
  ++data;
  --size;
  const hal::go2::StateCheck c = check();
  hal::go2::StateDecoder decoder(c);
  for (std::size_t at = 0; at < size; at += sizeof(hal::go2::LowStateC)) {
    hal::go2::LowStateC in{};
    std::memcpy(&in, data + at, std::min(size - at, sizeof in));
    if (fix_crc) in.crc = hal::go2::crc_of(in);
    msg::SensorSnapshot out{};
    if (decoder.decode(in, out) != hal::go2::DecodeStatus::kOk) continue;
    for (std::size_t j = 0; j < msg::kJoints; ++j) {
      require(std::isfinite(out.q[j]) && std::isfinite(out.dq[j]) && std::isfinite(out.tau[j]));
      require(out.q[j] >= c.q_lo[j] - c.q_margin && out.q[j] <= c.q_hi[j] + c.q_margin);
      require(std::fabs(out.dq[j]) <= c.dq_max && std::fabs(out.tau[j]) <= c.tau_max);
    }
    for (std::size_t i = 0; i < 3; ++i) {
      require(std::isfinite(out.imu.gyro[i]) && std::fabs(out.imu.gyro[i]) <= c.gyro_max);
      require(std::isfinite(out.imu.accel[i]) && std::fabs(out.imu.accel[i]) <= c.accel_max);
    }
  }
  return 0;
}
