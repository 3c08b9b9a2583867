#include "hal/go2/go2_protocol.hpp"

#include <cmath>
#include <cstring>

namespace quadpips::hal::go2 {

namespace {

constexpr std::uint32_t kPoly = 0x04C11DB7u;

// MSB-first CRC table: entry b is the register after feeding byte b into a zero register.
constexpr std::array<std::uint32_t, 256> make_table() {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t b = 0; b < 256; ++b) {
    std::uint32_t r = b << 24;
    for (int k = 0; k < 8; ++k) r = (r & 0x80000000u) != 0 ? (r << 1) ^ kPoly : r << 1;
    t[b] = r;
  }
  return t;
}
constexpr std::array<std::uint32_t, 256> kTable = make_table();

bool finite3(const std::array<float, 3>& v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}
double norm3(const std::array<float, 3>& v) {
  const double x = static_cast<double>(v[0]), y = static_cast<double>(v[1]), z = static_cast<double>(v[2]);
  return std::sqrt(x * x + y * y + z * z);
}

void stop_motor(MotorCmdC& m) {
  m.mode = kModeStop;
  m.q = kPosStop;
  m.dq = kVelStop;
  m.tau = 0.0f;
  m.kp = 0.0f;
  m.kd = 0.0f;
}

}  // namespace

std::uint32_t crc32_words(const std::uint8_t* bytes, std::size_t n_words) noexcept {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::size_t w = 0; w < n_words; ++w) {
    const std::uint8_t* p = bytes + 4 * w;
    // Little-endian word, fed most significant byte (and bit) first: bytes 3, 2, 1, 0.
    for (int k = 3; k >= 0; --k) {
      const std::uint8_t in = p[k];
      crc = (crc << 8) ^ kTable[((crc >> 24) ^ in) & 0xFFu];
    }
  }
  return crc;
}

// The object representation, read through unsigned char (always allowed).
std::uint32_t crc_of(const LowCmdC& m) noexcept {
  return crc32_words(reinterpret_cast<const std::uint8_t*>(&m), offsetof(LowCmdC, crc) / 4);
}

std::uint32_t crc_of(const LowStateC& m) noexcept {
  return crc32_words(reinterpret_cast<const std::uint8_t*>(&m), offsetof(LowStateC, crc) / 4);
}

void encode_command(const msg::JointCommand& cmd, LowCmdC& out) noexcept {
  std::memset(&out, 0, sizeof out);  // padding included: it is under the CRC
  out.head = {kHead0, kHead1};
  out.level_flag = kLevelLow;
  for (MotorCmdC& m : out.motor_cmd) stop_motor(m);
  for (std::size_t j = 0; j < msg::kJoints; ++j) {
    MotorCmdC& m = out.motor_cmd[go2_motor_of_joint(j)];
    switch (cmd.mode) {
      case msg::CommandMode::kActive:
        m.mode = kModeServo;
        m.kp = static_cast<float>(cmd.kp[j]);
        m.kd = static_cast<float>(cmd.kd[j]);
        m.q = cmd.kp[j] != 0.0 ? static_cast<float>(cmd.q[j]) : kPosStop;
        m.dq = cmd.kd[j] != 0.0 ? static_cast<float>(cmd.dq[j]) : kVelStop;
        m.tau = static_cast<float>(cmd.tau_ff[j]);
        break;
      case msg::CommandMode::kDamp:
        m.mode = kModeServo;
        m.kp = 0.0f;
        m.q = kPosStop;
        m.kd = static_cast<float>(cmd.kd[j]);
        m.dq = 0.0f;
        m.tau = 0.0f;
        break;
      case msg::CommandMode::kPassive:
      default:
        break;  // stopped above
    }
  }
  out.crc = crc_of(out);
}

const char* to_string(DecodeStatus s) noexcept {
  switch (s) {
    case DecodeStatus::kOk:
      return "ok";
    case DecodeStatus::kBadHead:
      return "bad head";
    case DecodeStatus::kBadCrc:
      return "bad crc";
    case DecodeStatus::kNonFinite:
      return "non-finite value";
    case DecodeStatus::kImplausible:
      return "implausible value";
  }
  return "?";
}

DecodeStatus StateDecoder::decode(const LowStateC& in, msg::SensorSnapshot& out) noexcept {
  if (check_.check_head && (in.head[0] != kHead0 || in.head[1] != kHead1)) return DecodeStatus::kBadHead;
  std::uint32_t flags = 0;
  if (crc_of(in) != in.crc) {
    if (check_.check_crc) return DecodeStatus::kBadCrc;
    flags |= fault::kCrcUnchecked;
  }
  const ImuStateC& imu = in.imu_state;
  if (!std::isfinite(imu.quaternion[0]) || !std::isfinite(imu.quaternion[1]) ||
      !std::isfinite(imu.quaternion[2]) || !std::isfinite(imu.quaternion[3]) || !finite3(imu.gyroscope) ||
      !finite3(imu.accelerometer)) {
    return DecodeStatus::kNonFinite;
  }
  double qn2 = 0.0;
  for (float c : imu.quaternion) qn2 += static_cast<double>(c) * static_cast<double>(c);
  if (std::abs(std::sqrt(qn2) - 1.0) > check_.quat_norm_tol || norm3(imu.gyroscope) > check_.gyro_max ||
      norm3(imu.accelerometer) > check_.accel_max) {
    return DecodeStatus::kImplausible;
  }
  for (std::size_t j = 0; j < msg::kJoints; ++j) {
    const MotorStateC& m = in.motor_state[go2_motor_of_joint(j)];
    if (!std::isfinite(m.q) || !std::isfinite(m.dq) || !std::isfinite(m.tau_est))
      return DecodeStatus::kNonFinite;
    const double q = static_cast<double>(m.q);
    if (q < check_.q_lo[j] - check_.q_margin || q > check_.q_hi[j] + check_.q_margin ||
        std::abs(static_cast<double>(m.dq)) > check_.dq_max ||
        std::abs(static_cast<double>(m.tau_est)) > check_.tau_max) {
      return DecodeStatus::kImplausible;
    }
  }
  // Accepted: write everything.
  for (std::size_t j = 0; j < msg::kJoints; ++j) {
    const MotorStateC& m = in.motor_state[go2_motor_of_joint(j)];
    out.q[j] = static_cast<double>(m.q);
    out.dq[j] = static_cast<double>(m.dq);
    out.tau[j] = static_cast<double>(m.tau_est);
    if (have_lost_ && m.lost != lost_[j]) flags |= 1u << j;
    lost_[j] = m.lost;
  }
  have_lost_ = true;
  for (std::size_t i = 0; i < 4; ++i) out.imu.orientation[i] = static_cast<double>(imu.quaternion[i]);
  for (std::size_t i = 0; i < 3; ++i) {
    out.imu.gyro[i] = static_cast<double>(imu.gyroscope[i]);
    out.imu.accel[i] = static_cast<double>(imu.accelerometer[i]);
  }
  for (std::size_t leg = 0; leg < msg::kLegs; ++leg) {
    out.foot_force[leg] = static_cast<double>(in.foot_force[go2_foot_of_leg(leg)]) * check_.foot_force_scale;
  }
  out.fault_flags = flags;
  return DecodeStatus::kOk;
}

void encode_state(const msg::SensorSnapshot& s, double foot_force_scale, LowStateC& out) noexcept {
  std::memset(&out, 0, sizeof out);
  out.head = {kHead0, kHead1};
  out.level_flag = kLevelLow;
  for (std::size_t i = 0; i < 4; ++i) out.imu_state.quaternion[i] = static_cast<float>(s.imu.orientation[i]);
  for (std::size_t i = 0; i < 3; ++i) {
    out.imu_state.gyroscope[i] = static_cast<float>(s.imu.gyro[i]);
    out.imu_state.accelerometer[i] = static_cast<float>(s.imu.accel[i]);
  }
  for (std::size_t j = 0; j < msg::kJoints; ++j) {
    MotorStateC& m = out.motor_state[go2_motor_of_joint(j)];
    m.mode = kModeServo;
    m.q = static_cast<float>(s.q[j]);
    m.dq = static_cast<float>(s.dq[j]);
    m.tau_est = static_cast<float>(s.tau[j]);
    m.q_raw = m.q;
    m.dq_raw = m.dq;
  }
  for (std::size_t leg = 0; leg < msg::kLegs; ++leg) {
    const double raw = foot_force_scale != 0.0 ? s.foot_force[leg] / foot_force_scale : 0.0;
    const double clamped = std::fmin(std::fmax(raw, -32768.0), 32767.0);
    out.foot_force[go2_foot_of_leg(leg)] = static_cast<std::int16_t>(std::lround(clamped));
  }
  out.crc = crc_of(out);
}

}  // namespace quadpips::hal::go2
