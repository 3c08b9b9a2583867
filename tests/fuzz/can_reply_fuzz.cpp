// libFuzzer target: the CAN MIT-protocol reply decoder and frame classifier (hal/can) on
// arbitrary frames of 0..8 bytes (the first input byte gives the length). A reply of 6..8 bytes
// decodes into values inside its motor's range; any other length is refused, out untouched.
#include <cmath>
#include <cstdint>

#include "hal/can/can_protocol.hpp"

namespace {
void require(bool ok) {
  if (!ok) __builtin_trap();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadpips::hal::can;
  const MotorRange range{};
  while (size > 0) {
    const std::size_t len = std::min<std::size_t>(data[0] % 9u, size - 1);
    const std::uint8_t* frame = data + 1;
    (void)classify(frame, len);
    const auto id = reply_id(frame, len);
    require(id.has_value() == (len >= 6));
    MitReply r;
    r.p = 1234.0;
    const bool ok = decode_reply(frame, len, range, r);
    require(ok == (len >= 6 && len <= 8));
    if (ok) {
      require(std::isfinite(r.p) && r.p >= range.p_min - 1e-9 && r.p <= range.p_max + 1e-9);
      require(std::isfinite(r.v) && r.v >= range.v_min - 1e-9 && r.v <= range.v_max + 1e-9);
      require(std::isfinite(r.t) && r.t >= range.t_min - 1e-9 && r.t <= range.t_max + 1e-9);
      require(r.id == *id);
    } else {
      require(r.p == 1234.0);
    }
    data += 1 + len;
    size -= 1 + len;
  }
  return 0;
}
