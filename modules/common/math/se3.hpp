#pragma once
// Small rigid-body math on Eigen (fixed-size, allocation-free). Frames: REP-103 world and base
// (x forward, y left, z up); camera optical frame x right, y down, z forward (docs/architecture.md s.4).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace quadpips::math {

using Vec3 = Eigen::Vector3d;
using Quat = Eigen::Quaterniond;
using Mat3 = Eigen::Matrix3d;

// A rigid transform a_T_b: maps points of frame b into frame a (p_a = R * p_b + t).
struct Pose {
  Quat rotation = Quat::Identity();
  Vec3 translation = Vec3::Zero();

  static Pose identity() { return Pose{}; }
  Vec3 operator*(const Vec3& p) const { return rotation * p + translation; }
  Pose operator*(const Pose& o) const {
    return Pose{(rotation * o.rotation).normalized(), rotation * o.translation + translation};
  }
  Pose inverse() const {
    const Quat qi = rotation.conjugate();
    return Pose{qi, -(qi * translation)};
  }
  Vec3 rotate(const Vec3& v) const { return rotation * v; }  // directions (normals)
  Eigen::Isometry3d isometry() const {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = rotation.toRotationMatrix();
    T.translation() = translation;
    return T;
  }
};

inline double wrap_angle(double a) {
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a < 0) a += 2.0 * M_PI;
  return a - M_PI;
}

// Z-Y-X (yaw-pitch-roll) convention: R = Rz(yaw) * Ry(pitch) * Rx(roll).
inline Quat quat_from_rpy(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
          Eigen::AngleAxisd(roll, Vec3::UnitX()))
      .normalized();
}

inline Vec3 rpy_from_quat(const Quat& q) {
  const Mat3 R = q.toRotationMatrix();
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return Vec3(roll, pitch, yaw);
}

inline double yaw_of(const Quat& q) {
  const Mat3 R = q.toRotationMatrix();
  return std::atan2(R(1, 0), R(0, 0));
}

// Heading-only part of a pose (gravity-aligned, same position and yaw): the frame the egocan and
// the planners follow.
inline Pose gravity_aligned(const Pose& p) {
  return Pose{Quat(Eigen::AngleAxisd(yaw_of(p.rotation), Vec3::UnitZ())), p.translation};
}

inline Mat3 skew(const Vec3& v) {
  Mat3 S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

}  // namespace quadpips::math
