#pragma once
// Hand-made static-walk plans for the swing TO tests and benchmarks: the robot's nominal stance
// (feet from the leg kinematics at the nominal posture), then one foot at a time (LH, LF, RH, RF)
// stepping `step` forward, the torso following the mean of the feet. Flat ground is one large
// region; stepping stones are one small square region per foothold at jittered heights.
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <memory>

#include "common/msg/messages.hpp"
#include "control/mpc/ocp.hpp"

namespace quadpips::planning::swing_to::testing {

struct PlanScene {
  std::unique_ptr<msg::PlanarRegions> regions = std::make_unique<msg::PlanarRegions>();
  msg::FootholdPlan plan{};
};

inline std::uint32_t add_square(msg::PlanarRegions& r, const Eigen::Vector3d& c, double side) {
  msg::PlanarRegion& reg = r.regions[r.count];
  reg.id = 1000 + r.count;
  reg.world_T_region.translation = {c.x(), c.y(), c.z()};
  reg.normal = {0.0, 0.0, 1.0};
  reg.n_vertices = 4;
  reg.boundary[0] = {-side / 2, -side / 2};
  reg.boundary[1] = {side / 2, -side / 2};
  reg.boundary[2] = {side / 2, side / 2};
  reg.boundary[3] = {-side / 2, side / 2};
  reg.area = side * side;
  ++r.count;
  return reg.id;
}

// stones: false = flat ground (one 6 m x 3 m region at z = 0); true = 0.12 m stones at heights
// within +-3 cm. `stances` >= 2.
inline PlanScene static_walk(const control::mpc::SrbdModel& m, bool stones, double step, std::size_t stances) {
  PlanScene s;
  std::array<Eigen::Vector3d, 4> ground;
  for (std::size_t i = 0; i < 4; ++i) {
    control::mpc::LegKinematics lk;
    Eigen::Vector3d q(m.nominal_joints[3 * i], m.nominal_joints[3 * i + 1], m.nominal_joints[3 * i + 2]);
    control::mpc::leg_kinematics(m.legs[i], q, lk);
    ground[i] = Eigen::Vector3d(lk.foot.x(), lk.foot.y(), 0.0);
  }
  std::uint32_t flat_id = 0;
  if (!stones) flat_id = add_square(*s.regions, Eigen::Vector3d(1.5, 0.0, 0.0), 6.0);
  int stone = 0;
  auto place = [&](std::size_t leg) -> std::uint32_t {
    if (!stones) return flat_id;
    ground[leg].z() = 0.03 * std::sin(1.7 * stone + 0.4);
    ++stone;
    return add_square(*s.regions, ground[leg], 0.12);
  };
  std::array<std::uint32_t, 4> region{};
  for (std::size_t i = 0; i < 4; ++i) region[i] = place(i);
  const std::array<std::size_t, 4> order{2, 0, 3, 1};  // LH, LF, RH, RF
  const Eigen::Vector3d mean0 = 0.25 * (ground[0] + ground[1] + ground[2] + ground[3]);
  for (std::size_t k = 0; k < stances; ++k) {
    if (k > 0) {
      const std::size_t leg = order[(k - 1) % 4];
      ground[leg].x() += step;
      region[leg] = place(leg);
    }
    msg::Stance& st = s.plan.stances[k];
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < 4; ++i) {
      st.in_contact[i] = true;
      st.foot[i] = {ground[i].x(), ground[i].y(), ground[i].z()};
      st.region[i] = region[i];
      mean += 0.25 * ground[i];
    }
    const Eigen::Vector3d torso = mean - mean0 + Eigen::Vector3d(0.0, 0.0, m.nominal_base_height);
    st.torso.translation = {torso.x(), torso.y(), torso.z()};
  }
  s.plan.count = static_cast<std::uint32_t>(stances);
  s.plan.status = msg::PlanStatus::kReachedGoal;
  return s;
}

// One trot step on flat ground (one 6 m x 3 m region at z = 0): from the nominal stance, the
// diagonal LF + RH moves `step` forward while RF + LH stand.
inline PlanScene trot_step(const control::mpc::SrbdModel& m, double step) {
  PlanScene s = static_walk(m, false, 0.0, 2);
  msg::Stance& b = s.plan.stances[1];
  for (std::size_t i : {0u, 3u}) b.foot[i][0] += step;
  b.torso.translation[0] += 0.5 * step;
  return s;
}

}  // namespace quadpips::planning::swing_to::testing
