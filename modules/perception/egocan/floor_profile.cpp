#include "perception/egocan/floor_profile.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "common/config/config.hpp"
#include "common/msg/pose.hpp"

namespace quadpips::perception {

FloorProfileSettings floor_profile_settings_from_yaml(const config::Node& m) {
  FloorProfileSettings s;
  m.expect_only({"corridor", "max_rise", "min_points"});
  s.corridor = m.get_double_or("corridor", s.corridor, 0.0, 1.0);
  s.max_rise = m.get_double_or("max_rise", s.max_rise, 0.0, 2.0);
  s.min_points = static_cast<int>(m.get_int_or("min_points", s.min_points, 1, 8));
  return s;
}

double highest_floor_between(const msg::EgocanFloorImage& floor, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             const FloorProfileSettings& s) noexcept {
  constexpr double kNone = -std::numeric_limits<double>::infinity();
  const int S = floor.size;
  if (S <= 0 || S > msg::kFloorMaxSize || !(floor.f_low > 0.0) || !a.allFinite() || !b.allFinite()) return kNone;
  const math::Pose world_T_E = msg::to_pose(floor.world_T_egocan);
  const math::Pose E_T_world = world_T_E.inverse();
  const Eigen::Vector3d ae = E_T_world * a, be = E_T_world * b;
  // Depths searched: from max_rise above the higher end down to a foot's corridor below the lower.
  const double y_lo = std::max(0.02, std::min(ae.y(), be.y()) - s.max_rise);
  const double y_hi = std::max(ae.y(), be.y()) + s.corridor;
  if (y_hi <= y_lo) return kNone;
  // Pixel box of every ray that meets the corridor's box at a depth in [y_lo, y_hi].
  const double c = 0.5 * static_cast<double>(S), f = floor.f_low;
  const double x0 = std::min(ae.x(), be.x()) - s.corridor, x1 = std::max(ae.x(), be.x()) + s.corridor;
  const double z0 = std::min(ae.z(), be.z()) - s.corridor, z1 = std::max(ae.z(), be.z()) + s.corridor;
  const auto lo_px = [&](double v0) { return f * std::min(v0 / y_lo, v0 / y_hi) + c; };
  const auto hi_px = [&](double v1) { return f * std::max(v1 / y_lo, v1 / y_hi) + c; };
  const double u0 = lo_px(x0), u1 = hi_px(x1), v0 = lo_px(z0), v1 = hi_px(z1);
  const double last = static_cast<double>(S - 1);  // the part of the box inside the image
  const int ub = static_cast<int>(std::clamp(u0, 0.0, last)), ue = static_cast<int>(std::clamp(u1, 0.0, last));
  const int vb = static_cast<int>(std::clamp(v0, 0.0, last)), ve = static_cast<int>(std::clamp(v1, 0.0, last));

  const Eigen::Vector2d pa(ae.x(), ae.z()), d(be.x() - ae.x(), be.z() - ae.z());
  const double dd = d.squaredNorm();
  const double c2 = s.corridor * s.corridor;
  const Eigen::Matrix3d R = world_T_E.rotation.toRotationMatrix();
  const double r20 = R(2, 0), r21 = R(2, 1), r22 = R(2, 2), tz = world_T_E.translation.z();
  const int k = std::clamp(s.min_points, 1, 8);
  std::array<double, 8> top{};  // the k highest world z so far, descending
  top.fill(kNone);
  for (int v = vb; v <= ve; ++v) {
    const double av = (static_cast<double>(v) + 0.5 - c) / f;
    for (int u = ub; u <= ue; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(S) + static_cast<std::size_t>(u);
      if (!(floor.flags[i] & msg::floor_flags::kValid)) continue;
      const double ay = static_cast<double>(floor.abs_y[i]);
      if (!(ay >= y_lo && ay <= y_hi)) continue;
      const double au = (static_cast<double>(u) + 0.5 - c) / f;
      const Eigen::Vector2d q(au * ay, av * ay);
      // Between the ends only (a rectangle, not a capsule): the next stair's tread just past the
      // touchdown is not in the swing's way.
      const double t = dd > 0.0 ? (q - pa).dot(d) / dd : 0.0;
      if (t < 0.0 || t > 1.0 || (q - pa - t * d).squaredNorm() > c2) continue;
      const double z = r20 * q.x() + r21 * ay + r22 * q.y() + tz;
      if (z <= top[static_cast<std::size_t>(k - 1)]) continue;
      std::size_t j = static_cast<std::size_t>(k - 1);
      while (j > 0 && top[j - 1] < z) {
        top[j] = top[j - 1];
        --j;
      }
      top[j] = z;
    }
  }
  return top[static_cast<std::size_t>(k - 1)];
}

}  // namespace quadpips::perception
