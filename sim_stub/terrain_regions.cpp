#include "sim_stub/terrain_regions.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace quadpips::sim {

namespace {

// A convex polygon (world points, counter-clockwise about `normal`) as a msg::PlanarRegion: the
// frame's origin at the area centroid, z along the normal, x along the first edge.
void make_region(const std::vector<Eigen::Vector3d>& v, const Eigen::Vector3d& normal, msg::PlanarRegion& r) {
  const Eigen::Vector3d n = normal.normalized();
  Eigen::Vector3d x = (v[1] - v[0]) - (v[1] - v[0]).dot(n) * n;
  x.normalize();
  const Eigen::Vector3d y = n.cross(x);
  Eigen::Matrix3d R;
  R << x, y, n;
  // Area centroid in the plane (shoelace over a fan from v[0]).
  double area = 0.0;
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> p(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) p[i] = (R.transpose() * (v[i] - v[0])).head<2>();
  for (std::size_t i = 0; i < v.size(); ++i) {
    const Eigen::Vector2d& a = p[i];
    const Eigen::Vector2d& b = p[(i + 1) % v.size()];
    const double cr = a.x() * b.y() - b.x() * a.y();
    area += cr;
    c += cr * (a + b);
  }
  area *= 0.5;
  c /= 6.0 * area;
  const Eigen::Vector3d origin = v[0] + R * Eigen::Vector3d(c.x(), c.y(), 0.0);
  r = msg::PlanarRegion{};
  const Eigen::Quaterniond q(R);
  r.world_T_region.rotation = {q.w(), q.x(), q.y(), q.z()};
  r.world_T_region.translation = {origin.x(), origin.y(), origin.z()};
  r.normal = {n.x(), n.y(), n.z()};
  r.n_vertices = static_cast<std::uint8_t>(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) r.boundary[i] = {p[i].x() - c.x(), p[i].y() - c.y()};
  r.area = area;
  r.support = 1;
  r.label = msg::Steppability::kSteppable;
}

struct Builder {
  const World& world;
  const TerrainScene& scene;
  const TerrainRegionOptions& opt;
  std::vector<msg::PlanarRegion>& out;
  TerrainRegionReport rep{};
  std::array<double, 4> corridor{};  // x0, x1, y0, y1

  // A tile point lies on the terrain's top at (x, y) (nothing rests on it there).
  bool exposed(const Eigen::Vector3d& p) const {
    return std::abs(scene.height_at(p.x(), p.y()) - p.z()) <= opt.surface_tolerance;
  }
  void add(const std::vector<Eigen::Vector3d>& v, const Eigen::Vector3d& normal) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& p : v) c += p / static_cast<double>(v.size());
    if (c.x() < corridor[0] || c.x() > corridor[1] || c.y() < corridor[2] || c.y() > corridor[3]) {
      ++rep.outside;
      return;
    }
    // The centre and the corners pulled 1 mm toward it (a corner on a neighbour's edge is fine).
    bool ok = exposed(c);
    for (const auto& p : v) ok = ok && exposed(p + 1e-3 * (c - p).normalized());
    if (!ok) {
      ++rep.covered;
      return;
    }
    out.emplace_back();
    make_region(v, normal, out.back());
    out.back().id = static_cast<std::uint32_t>(out.size());
  }
  // A rectangle c + s u + t v (|s| <= hu, |t| <= hv), u x v along the outward normal, in tiles.
  void tile_rect(const Eigen::Vector3d& c, const Eigen::Vector3d& u, double hu, const Eigen::Vector3d& v, double hv) {
    const Eigen::Vector3d n = u.cross(v).normalized();
    const int nu = std::max(1, static_cast<int>(std::ceil(2.0 * hu / opt.tile - 1e-9)));
    const int nv = std::max(1, static_cast<int>(std::ceil(2.0 * hv / opt.tile - 1e-9)));
    const double du = 2.0 * hu / nu, dv = 2.0 * hv / nv;
    for (int i = 0; i < nu; ++i) {
      for (int j = 0; j < nv; ++j) {
        const double s0 = -hu + i * du, t0 = -hv + j * dv;
        add({c + s0 * u + t0 * v, c + (s0 + du) * u + t0 * v, c + (s0 + du) * u + (t0 + dv) * v, c + s0 * u + (t0 + dv) * v}, n);
      }
    }
  }
};

}  // namespace

TerrainRegionReport terrain_regions(const World& world, const TerrainScene& scene, const TerrainRegionOptions& opt,
                                    msg::PlanarRegions& out) {
  std::vector<msg::PlanarRegion> all;
  TerrainRegionReport rep = terrain_regions(world, scene, opt, all);
  out.count = static_cast<std::uint32_t>(std::min(all.size(), msg::kMaxRegions));
  std::copy(all.begin(), all.begin() + out.count, out.regions.begin());
  rep.overflow = all.size() - out.count;
  rep.regions = out.count;
  return rep;
}

LocalTerrainRegions::LocalTerrainRegions(std::vector<msg::PlanarRegion> all, double radius)
    : all_(std::move(all)), radius_(radius) {
  near_.reserve(all_.size());
}

std::size_t LocalTerrainRegions::select(double x, double y, msg::PlanarRegions& out) {
  near_.clear();
  const double r2 = radius_ * radius_;
  for (std::uint32_t i = 0; i < all_.size(); ++i) {
    const auto& t = all_[i].world_T_region.translation;
    const double d2 = (t[0] - x) * (t[0] - x) + (t[1] - y) * (t[1] - y);
    if (d2 <= r2) near_.emplace_back(d2, i);
  }
  const std::size_t n = std::min(near_.size(), msg::kMaxRegions);
  std::partial_sort(near_.begin(), near_.begin() + static_cast<std::ptrdiff_t>(n), near_.end());
  // Published in index order (stable ids, deterministic), the nearest n of them.
  std::sort(near_.begin(), near_.begin() + static_cast<std::ptrdiff_t>(n),
            [](const auto& a, const auto& b) { return a.second < b.second; });
  for (std::size_t k = 0; k < n; ++k) out.regions[k] = all_[near_[k].second];
  out.count = static_cast<std::uint32_t>(n);
  return near_.size() - n;
}

TerrainRegionReport terrain_regions(const World& world, const TerrainScene& scene, const TerrainRegionOptions& opt,
                                    std::vector<msg::PlanarRegion>& out) {
  out.clear();
  Builder b{world, scene, opt, out};
  const double m = opt.corridor_margin;
  b.corridor = {std::min(world.start.x, world.goal.x) - m, std::max(world.start.x, world.goal.x) + m,
                std::min(world.start.y, world.goal.y) - m, std::max(world.start.y, world.goal.y) + m};
  const double min_up = std::cos(opt.max_tilt_deg * M_PI / 180.0);
  for (const TerrainGeom& t : scene.geoms()) {
    if (t.role != Role::kTerrain) continue;
    if (t.world_index == SIZE_MAX) {  // the ground plane, over the corridor
      const auto& c = b.corridor;
      const double hx = 0.5 * (c[1] - c[0]), hy = 0.5 * (c[3] - c[2]);
      b.tile_rect(Eigen::Vector3d(c[0] + hx, c[2] + hy, scene.ground_z()), Eigen::Vector3d::UnitX(), hx,
                  Eigen::Vector3d::UnitY(), hy);
      continue;
    }
    const Eigen::Vector3d& h = t.half;
    switch (t.shape) {
      case Shape::kBox: {
        for (int a = 0; a < 3; ++a) {
          for (const double s : {-1.0, 1.0}) {
            const Eigen::Vector3d n = s * t.R.col(a);
            if (n.z() < min_up || t.face_label[static_cast<std::size_t>(2 * a + (s > 0 ? 1 : 0))] != msg::Steppability::kSteppable) continue;
            const int ua = (a + 1) % 3, va = (a + 2) % 3;
            Eigen::Vector3d u = t.R.col(ua), v = t.R.col(va);
            double hu = h[ua], hv = h[va];
            if (u.cross(v).dot(n) < 0) {
              std::swap(u, v);
              std::swap(hu, hv);
            }
            b.tile_rect(t.centre + n * h[a], u, hu, v, hv);
          }
        }
        break;
      }
      case Shape::kWedge: {  // top through (-hx, *, -hz) and (hx, *, hz) of its frame
        if (t.face_label[0] != msg::Steppability::kSteppable) break;
        const Eigen::Vector3d u = t.R * Eigen::Vector3d(h.x(), 0.0, h.z()).normalized();
        const Eigen::Vector3d v = t.R.col(1);
        if (u.cross(v).z() < min_up) break;
        b.tile_rect(t.centre, u, std::hypot(h.x(), h.z()), v, h.y());
        break;
      }
      case Shape::kCylinder: {
        if (t.pole) break;
        const double st = t.R(2, 2) > 0 ? 1.0 : -1.0;
        const Eigen::Vector3d n = st * t.R.col(2);
        if (n.z() < min_up || t.face_label[st > 0 ? 2 : 1] != msg::Steppability::kSteppable) break;
        const Eigen::Vector3d c = t.centre + n * h.z();
        const Eigen::Vector3d u = t.R.col(0), v = st * t.R.col(1);
        std::vector<Eigen::Vector3d> poly;
        for (int k = 0; k < opt.disc_vertices; ++k) {
          const double a = 2.0 * M_PI * k / opt.disc_vertices;
          poly.push_back(c + h.x() * (std::cos(a) * u + std::sin(a) * v));
        }
        b.add(poly, n);
        break;
      }
      default: break;  // spheres, capsules, poles: not planar
    }
  }
  b.rep.regions = out.size();
  return b.rep;
}

}  // namespace quadpips::sim
