#pragma once
// Scalar interpolation shared by the planners.
#include <algorithm>

namespace quadpips::math {

// 3 s^2 - 2 s^3 on [0, 1], clamped outside: from 0 to 1 at rest at both ends.
inline double smoothstep(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * (3.0 - 2.0 * s);
}
// d smoothstep / ds (0 outside [0, 1]).
inline double smoothstep_rate(double s) {
  if (s <= 0.0 || s >= 1.0) return 0.0;
  return 6.0 * s * (1.0 - s);
}

}  // namespace quadpips::math
