#include "control/mpc/blind_footholds.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

namespace quadpips::control::mpc {

Eigen::Vector2d raibert_foothold(const Eigen::Vector2d& base_xy, double yaw, const Eigen::Vector2d& nominal_xy,
                                 const Eigen::Vector2d& velocity_error, double height, double gravity,
                                 const BlindFootholdConfig& cfg) noexcept {
  const Eigen::Rotation2Dd R(yaw);
  Eigen::Vector2d fb = cfg.feedback_gain * std::sqrt(std::max(height, 0.0) / std::max(gravity, 1e-6)) * velocity_error;
  fb = fb.cwiseMax(-cfg.max_feedback).cwiseMin(cfg.max_feedback);
  return base_xy + R * nominal_xy + fb;
}

namespace {

// Inward unit normal and offset of edge i: inside is n' q >= c.
void edge(const std::array<std::array<double, 2>, msg::kMaxRegionVertices>& v, std::size_t n, std::size_t i,
          double margin, Eigen::Vector2d& nrm, double& c) {
  const Eigen::Vector2d a(v[i][0], v[i][1]);
  const Eigen::Vector2d b(v[(i + 1) % n][0], v[(i + 1) % n][1]);
  const Eigen::Vector2d d = b - a;
  const double len = d.norm();
  nrm = len > 1e-12 ? Eigen::Vector2d(Eigen::Vector2d(-d.y(), d.x()) / len) : Eigen::Vector2d::Zero();
  c = nrm.dot(a) + margin;
}

bool inside(const std::array<std::array<double, 2>, msg::kMaxRegionVertices>& v, std::size_t n, double margin,
            const Eigen::Vector2d& q, double tol) {
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Vector2d nrm;
    double c = 0;
    edge(v, n, i, margin, nrm, c);
    if (nrm.squaredNorm() > 0 && nrm.dot(q) < c - tol) return false;
  }
  return true;
}

}  // namespace

Eigen::Vector2d closest_in_polygon(const std::array<std::array<double, 2>, msg::kMaxRegionVertices>& v, std::size_t n,
                                   double margin, const Eigen::Vector2d& q) noexcept {
  constexpr double kTol = 1e-9;
  if (inside(v, n, margin, q, kTol)) return q;
  // Outside: the nearest point is on an edge of the shrunk polygon, or one of its vertices.
  double best = std::numeric_limits<double>::infinity();
  Eigen::Vector2d out = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Vector2d ni;
    double ci = 0;
    edge(v, n, i, margin, ni, ci);
    if (ni.squaredNorm() == 0) continue;
    const Eigen::Vector2d proj = q - (ni.dot(q) - ci) * ni;
    if (inside(v, n, margin, proj, 1e-7) && (proj - q).squaredNorm() < best) {
      best = (proj - q).squaredNorm();
      out = proj;
    }
    Eigen::Vector2d nj;
    double cj = 0;
    edge(v, n, (i + 1) % n, margin, nj, cj);
    const double det = ni.x() * nj.y() - ni.y() * nj.x();
    if (std::fabs(det) < 1e-12) continue;
    const Eigen::Vector2d corner((ci * nj.y() - cj * ni.y()) / det, (ni.x() * cj - nj.x() * ci) / det);
    if (inside(v, n, margin, corner, 1e-7) && (corner - q).squaredNorm() < best) {
      best = (corner - q).squaredNorm();
      out = corner;
    }
  }
  if (std::isfinite(best)) return out;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < n; ++i) mean += Eigen::Vector2d(v[i][0], v[i][1]);
  return mean / static_cast<double>(std::max<std::size_t>(n, 1));
}

RegionSnap snap_to_regions(const msg::PlanarRegions& regions, const Eigen::Vector3d& p,
                           const BlindFootholdConfig& cfg) noexcept {
  RegionSnap best;
  best.cost = std::numeric_limits<double>::infinity();
  const std::size_t count = std::min<std::size_t>(regions.count, msg::kMaxRegions);
  for (std::size_t r = 0; r < count; ++r) {
    const msg::PlanarRegion& reg = regions.regions[r];
    if (reg.label != msg::Steppability::kSteppable || reg.n_vertices < 3) continue;
    const auto& rq = reg.world_T_region.rotation;
    const auto& rt = reg.world_T_region.translation;
    const Eigen::Matrix3d R = Eigen::Quaterniond(rq[0], rq[1], rq[2], rq[3]).normalized().toRotationMatrix();
    const Eigen::Vector3d t(rt[0], rt[1], rt[2]);
    // Vertical projection of p onto the plane, in the region frame.
    const Eigen::Vector3d nz = R.col(2);
    if (std::fabs(nz.z()) < 1e-3) continue;  // a wall
    Eigen::Vector3d onplane = p;
    onplane.z() = t.z() - (nz.x() * (p.x() - t.x()) + nz.y() * (p.y() - t.y())) / nz.z();
    const Eigen::Vector3d local = R.transpose() * (onplane - t);
    const Eigen::Vector2d q2 = closest_in_polygon(reg.boundary, reg.n_vertices, cfg.region_margin, local.head<2>());
    const Eigen::Vector3d world = t + R * Eigen::Vector3d(q2.x(), q2.y(), 0.0);
    const double cost = (world - p).head<2>().norm() + cfg.height_weight * std::fabs(world.z() - p.z());
    if (cost < best.cost) {
      best.cost = cost;
      best.region = static_cast<int>(r);
      best.point = world;
      best.normal = nz;
    }
  }
  // A local adjustment (the paper's "nearby planar regions"): a region farther than
  // max_snap_distance is no foothold for this foot, which keeps its heuristic touchdown.
  if (best.region >= 0 && best.cost > cfg.max_snap_distance) best = RegionSnap{};
  if (best.region < 0) {
    best.point = p;
    best.cost = 0.0;
  }
  return best;
}

std::size_t region_halfspaces(const msg::PlanarRegion& region, double margin,
                              std::array<Eigen::Vector4d, msg::kMaxRegionVertices>& out) noexcept {
  const auto& rq = region.world_T_region.rotation;
  const auto& rt = region.world_T_region.translation;
  const Eigen::Matrix3d R = Eigen::Quaterniond(rq[0], rq[1], rq[2], rq[3]).normalized().toRotationMatrix();
  const Eigen::Vector3d t(rt[0], rt[1], rt[2]);
  const std::size_t n = std::min<std::size_t>(region.n_vertices, msg::kMaxRegionVertices);
  std::size_t m = 0;
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Vector2d nrm;
    double c = 0;
    edge(region.boundary, n, i, margin, nrm, c);
    if (nrm.squaredNorm() == 0) continue;
    // nrm' (q_local) - c >= 0 with q_local = (R' (p - t)).xy
    const Eigen::Vector3d a = R * Eigen::Vector3d(nrm.x(), nrm.y(), 0.0);
    out[m++] = Eigen::Vector4d(a.x(), a.y(), a.z(), -a.dot(t) - c);
  }
  return m;
}

}  // namespace quadpips::control::mpc
