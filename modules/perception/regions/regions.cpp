#include "perception/regions/regions.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "common/config/config.hpp"

namespace quadpips::perception {

namespace {

// m: the edge clearance of a region whose every edge is internal (a floor tile amid others).
constexpr double kNoRealEdge = 10.0;

double cross(const Vec2& o, const Vec2& a, const Vec2& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

msg::Quatd to_quat(const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  return {q.w(), q.x(), q.y(), q.z()};
}

}  // namespace

// ---------------------------------------------------------------- toolkit

std::size_t convex_hull(Vec2* pts, std::size_t n, Vec2* hull) {
  if (n == 0) return 0;
  std::sort(pts, pts + n, [](const Vec2& a, const Vec2& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  if (n < 3) {
    for (std::size_t i = 0; i < n; ++i) hull[i] = pts[i];
    return n;
  }
  std::size_t k = 0;
  for (std::size_t i = 0; i < n; ++i) {  // lower chain
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  const std::size_t lower = k + 1;
  for (std::size_t i = n - 1; i-- > 0;) {  // upper chain
    while (k >= lower && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  return k - 1;  // the last point repeats the first
}

std::size_t clip_half_plane(const Vec2* in, std::size_t n, const Vec2& m, double c, Vec2* out) {
  std::size_t k = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2& a = in[i];
    const Vec2& b = in[(i + 1) % n];
    const double da = m.dot(a) - c, db = m.dot(b) - c;
    if (da <= 0) out[k++] = a;
    if ((da < 0 && db > 0) || (da > 0 && db < 0)) out[k++] = a + (b - a) * (da / (da - db));
  }
  return k;
}

double polygon_area(const Vec2* p, std::size_t n) {
  double a = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2& q = p[i];
    const Vec2& r = p[(i + 1) % n];
    a += q.x() * r.y() - r.x() * q.y();
  }
  return 0.5 * a;
}

Vec2 polygon_centroid(const Vec2* p, std::size_t n) {
  if (n == 0) return Vec2::Zero();
  double a = 0;
  Vec2 c = Vec2::Zero();
  const Vec2 o = p[0];  // relative to a vertex for accuracy
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 q = p[i] - o;
    const Vec2 r = p[(i + 1) % n] - o;
    const double w = q.x() * r.y() - r.x() * q.y();
    a += w;
    c += (q + r) * w;
  }
  if (std::fabs(a) < 1e-18) {
    Vec2 m = Vec2::Zero();
    for (std::size_t i = 0; i < n; ++i) m += p[i];
    return m / static_cast<double>(n);
  }
  return o + c / (3.0 * a);
}

std::size_t simplify_convex(Vec2* p, std::size_t n, std::size_t max_vertices, double min_triangle) {
  while (n > 3) {
    double best = INFINITY;
    std::size_t bi = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double t = 0.5 * std::fabs(cross(p[(i + n - 1) % n], p[i], p[(i + 1) % n]));
      if (t < best) {
        best = t;
        bi = i;
      }
    }
    if (n <= max_vertices && best >= min_triangle) break;
    for (std::size_t i = bi; i + 1 < n; ++i) p[i] = p[i + 1];
    --n;
  }
  return n;
}

bool point_in_convex(const Vec2* p, std::size_t n, const Vec2& q, double margin) {
  if (n < 3) return false;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2& a = p[i];
    const Vec2& b = p[(i + 1) % n];
    const Vec2 d = b - a;
    const double len = d.norm();
    if (len <= 0) continue;
    // Signed distance to the left of a->b (inside for CCW).
    if ((d.x() * (q.y() - a.y()) - d.y() * (q.x() - a.x())) / len < -margin) return false;
  }
  return true;
}

PlaneBasis plane_basis(const Eigen::Vector3d& origin, const Eigen::Vector3d& normal) {
  PlaneBasis b;
  b.origin = origin;
  b.n = normal.normalized();
  Eigen::Vector3d e1 = Eigen::Vector3d::UnitX() - b.n.x() * b.n;
  if (e1.norm() < 1e-6) e1 = Eigen::Vector3d::UnitY() - b.n.y() * b.n;
  b.e1 = e1.normalized();
  b.e2 = b.n.cross(b.e1);
  return b;
}

bool write_region(const PlaneBasis& basis, const Vec2* poly, std::size_t n, std::uint32_t id,
                  std::uint32_t support, msg::PlanarRegion& out) {
  if (n < 3 || n > msg::kMaxRegionVertices) return false;
  const double area = polygon_area(poly, n);
  if (!(area > 0)) return false;
  const Vec2 c = polygon_centroid(poly, n);
  const Eigen::Vector3d origin = basis.origin + c.x() * basis.e1 + c.y() * basis.e2;
  Eigen::Matrix3d R;
  R.col(0) = basis.e1;
  R.col(1) = basis.e2;
  R.col(2) = basis.n;
  out = msg::PlanarRegion{};
  out.id = id;
  out.world_T_region.rotation = to_quat(R);
  out.world_T_region.translation = {origin.x(), origin.y(), origin.z()};
  out.normal = {basis.n.x(), basis.n.y(), basis.n.z()};
  out.n_vertices = static_cast<std::uint8_t>(n);
  for (std::size_t i = 0; i < n; ++i) out.boundary[i] = {poly[i].x() - c.x(), poly[i].y() - c.y()};
  out.area = area;
  out.support = support;
  out.label = msg::Steppability::kSteppable;
  return true;
}

// ---------------------------------------------------------------- regions from superpixels

RegionsConfig regions_config_from_yaml(const config::Node& map) {
  map.expect_only({"inset", "probe", "support_tolerance", "grow_internal", "min_area", "max_vertices",
                   "crease_deg", "crease_reach", "wall_inset", "wall_reach", "wall_slope_deg"});
  RegionsConfig c;
  c.inset = static_cast<float>(map.get_double_or("inset", c.inset, 0.0, 0.5));
  c.probe = static_cast<float>(map.get_double_or("probe", c.probe, 0.0, 0.5));
  c.support_tolerance =
      static_cast<float>(map.get_double_or("support_tolerance", c.support_tolerance, 1e-4, 0.5));
  c.grow_internal = map.get_bool_or("grow_internal", c.grow_internal);
  c.min_area = map.get_double_or("min_area", c.min_area, 0.0, 10.0);
  c.max_vertices = static_cast<int>(map.get_int_or("max_vertices", c.max_vertices, 3,
                                                   static_cast<std::int64_t>(msg::kMaxRegionVertices)));
  c.crease_deg = static_cast<float>(map.get_double_or("crease_deg", c.crease_deg, 0.0, 90.0));
  c.crease_reach = static_cast<float>(map.get_double_or("crease_reach", c.crease_reach, 0.0, 1.0));
  c.wall_inset = static_cast<float>(map.get_double_or("wall_inset", c.wall_inset, 0.0, 5.0));
  c.wall_reach = static_cast<float>(map.get_double_or("wall_reach", c.wall_reach, 0.0, 10.0));
  c.wall_slope_deg = static_cast<float>(map.get_double_or("wall_slope_deg", c.wall_slope_deg, 0.0, 89.0));
  return c;
}

RegionSettings load_region_settings(const std::string& path) {
  const config::Node root = config::Node::load_file(path);
  root.expect_only({"superpixels", "regions", "elevation_map", "em_planes"});
  RegionSettings s;
  if (const auto m = root.find("superpixels")) s.superpixels = superpixels_config_from_yaml(*m);
  if (const auto m = root.find("regions")) s.regions = regions_config_from_yaml(*m);
  return s;
}

ConvexRegions::ConvexRegions(const RegionsConfig& cfg)
    : cfg_(cfg),
      count_(std::make_unique<std::int32_t[]>(Superpixels::kMaxSegments + 1)),
      cursor_(std::make_unique<std::int32_t[]>(Superpixels::kMaxSegments + 1)),
      pool_(std::make_unique<std::int32_t[]>(msg::EgocanFloorImage::kPixels)),
      pts_(std::make_unique<Vec2[]>(msg::EgocanFloorImage::kPixels)),
      hull_(std::make_unique<Vec2[]>(msg::EgocanFloorImage::kPixels + 1)),
      hull_off_(std::make_unique<std::int32_t[]>(Superpixels::kMaxSegments + 1)),
      basis_(std::make_unique<PlaneBasis[]>(Superpixels::kMaxSegments)),
      radius_(std::make_unique<double[]>(Superpixels::kMaxSegments)),
      poly_a_(std::make_unique<Vec2[]>(msg::EgocanFloorImage::kPixels + 8)),
      poly_b_(std::make_unique<Vec2[]>(msg::EgocanFloorImage::kPixels + 8)),
      real_lines_(std::make_unique<Eigen::Vector3d[]>(msg::EgocanFloorImage::kPixels + 1)) {
  cfg_.max_vertices = std::clamp(cfg_.max_vertices, 3, static_cast<int>(msg::kMaxRegionVertices));
}

ConvexRegions::~ConvexRegions() = default;

void ConvexRegions::convexify(const Superpixels& sp, msg::PlanarRegions& out) {
  stats_ = Stats{};
  out.t_sample = sp.t_sample();
  out.count = 0;
  const int W = sp.size();
  const std::size_t S = sp.segment_count();
  stats_.segments = S;
  if (W == 0 || S == 0) return;
  const std::int16_t* seg = sp.segment_labels();
  const FloorPixel* state = sp.state();

  // Row-run ends: the only pixels that can be hull vertices.
  std::fill(count_.get(), count_.get() + S + 1, 0);
  auto for_each_run_end = [&](auto&& visit) {
    for (int v = 0; v < W; ++v) {
      const std::size_t row = static_cast<std::size_t>(v) * static_cast<std::size_t>(W);
      for (int u = 0; u < W; ++u) {
        const std::size_t i = row + static_cast<std::size_t>(u);
        const std::int16_t s = seg[i];
        if (s < 0) continue;
        const bool left = u == 0 || seg[i - 1] != s;
        const bool right = u + 1 == W || seg[i + 1] != s;
        if (left || right) visit(static_cast<std::size_t>(s), i);
      }
    }
  };
  for_each_run_end([&](std::size_t s, std::size_t) { ++count_[s + 1]; });
  for (std::size_t s = 0; s < S; ++s) count_[s + 1] += count_[s];
  {
    std::int32_t* cursor = cursor_.get();
    for (std::size_t s = 0; s < S; ++s) cursor[s] = count_[s];
    for_each_run_end([&](std::size_t s, std::size_t i) {
      pool_[static_cast<std::size_t>(cursor[s]++)] = static_cast<std::int32_t>(i);
    });
  }

  const math::Pose& wTe = sp.world_T_egocan();
  const Eigen::Matrix3d R = wTe.rotation.toRotationMatrix();
  const Eigen::Matrix3d Rt = R.transpose();
  const double tol = cfg_.support_tolerance;

  // Pass 1: every segment's plane frame and hull (the crease test needs its neighbours').
  hull_off_[0] = 0;
  for (std::size_t s = 0; s < S; ++s) {
    const SuperpixelCluster& g = sp.segment(s);
    const Eigen::Vector3d pE = g.p.cast<double>();
    const Eigen::Vector3d nE = g.n.cast<double>().normalized();
    basis_[s] = plane_basis(R * pE + wTe.translation, R * nE);
    const Eigen::Vector3d e1E = Rt * basis_[s].e1, e2E = Rt * basis_[s].e2;
    const auto begin = static_cast<std::size_t>(count_[s]);
    const auto m = static_cast<std::size_t>(count_[s + 1]) - begin;
    for (std::size_t j = 0; j < m; ++j) {
      const auto i = static_cast<std::size_t>(pool_[begin + j]);
      const Eigen::Vector3d d = sp.point(i).cast<double>() - pE;
      pts_[j] = Vec2(e1E.dot(d), e2E.dot(d));
    }
    Vec2* hull = hull_.get() + hull_off_[s];
    std::size_t nh = convex_hull(pts_.get(), m, hull);
    if (nh < 3) nh = 0;
    double r2 = 0;
    for (std::size_t k = 0; k < nh; ++k) r2 = std::max(r2, hull[k].squaredNorm());
    radius_[s] = std::sqrt(r2);
    hull_off_[s + 1] = hull_off_[s] + static_cast<std::int32_t>(nh);
  }

  const double cos_crease = std::cos(static_cast<double>(cfg_.crease_deg) * 0.017453292519943295);
  const bool creases = cfg_.crease_deg > 0.0f;
  const int near_px = std::max(1, static_cast<int>(std::lround(sp.grid_step())));
  const double reach = cfg_.crease_reach;
  const double tan_wall = std::tan(static_cast<double>(cfg_.wall_slope_deg) * 0.017453292519943295);

  for (std::size_t s = 0; s < S && out.count < msg::kMaxRegions; ++s) {
    const SuperpixelCluster& g = sp.segment(s);
    const Eigen::Vector3d pE = g.p.cast<double>();
    const Eigen::Vector3d nE = g.n.cast<double>().normalized();
    const PlaneBasis& basis = basis_[s];
    const Eigen::Vector3d e1E = Rt * basis.e1, e2E = Rt * basis.e2;
    const Vec2* hull = hull_.get() + hull_off_[s];
    const auto nh = static_cast<std::size_t>(hull_off_[s + 1] - hull_off_[s]);
    if (nh < 3) {
      ++stats_.dropped_small;
      continue;
    }

    // Edge support and the moved half-planes.
    const double pixel = std::max(1e-4, pE.y() / sp.f_low());  // metres per pixel at the segment
    const double probe = std::max(static_cast<double>(cfg_.probe), 1.5 * pixel);
    const double grow = cfg_.grow_internal ? 0.5 * pixel : 0.0;
    const double inset = cfg_.inset;
    const double wall_inset = static_cast<double>(cfg_.wall_inset) * cfg_.foot_radius;
    const double wall_reach = static_cast<double>(cfg_.wall_reach) * cfg_.foot_radius;
    const bool wall_test = wall_inset > 0.0 && wall_reach > 0.0;
    Vec2 lo = hull[0], hi = hull[0];
    for (std::size_t k = 1; k < nh; ++k) {
      lo = lo.cwiseMin(hull[k]);
      hi = hi.cwiseMax(hull[k]);
    }
    const double pad = grow + 0.01;
    Vec2* a = poly_a_.get();
    Vec2* b = poly_b_.get();
    std::size_t na = 4, n_real = 0;
    a[0] = Vec2(lo.x() - pad, lo.y() - pad);
    a[1] = Vec2(hi.x() + pad, lo.y() - pad);
    a[2] = Vec2(hi.x() + pad, hi.y() + pad);
    a[3] = Vec2(lo.x() - pad, hi.y() + pad);
    for (std::size_t k = 0; k < nh && na >= 3; ++k) {
      const Vec2& p0 = hull[k];
      const Vec2& p1 = hull[(k + 1) % nh];
      const Vec2 d = p1 - p0;
      const double len = d.norm();
      if (len < 1e-9) continue;
      const Vec2 out_n(d.y() / len, -d.x() / len);  // outward for a CCW polygon
      int supported = 0;
      for (int q = 1; q <= 3; ++q) {
        const Vec2 x = p0 + d * (0.25 * q) + out_n * probe;
        const Eigen::Vector3f pq = (pE + x.x() * e1E + x.y() * e2E).cast<float>();
        float fu = 0, fv = 0;
        if (!sp.project(pq, fu, fv)) continue;
        const std::size_t i = static_cast<std::size_t>(static_cast<int>(fv)) * static_cast<std::size_t>(W) +
                              static_cast<std::size_t>(static_cast<int>(fu));
        if (state[i] == FloorPixel::kNoPoint) continue;
        const double dist = nE.dot(sp.point(i).cast<double>() - pE);
        if (std::fabs(dist) <= tol) ++supported;
      }
      const bool internal = supported >= 2;
      (internal ? stats_.edges_internal : stats_.edges_real) += 1;
      // The wall test: the floor points seen at three depths beyond the edge's quarter points,
      // kept or rejected (a riser's face is rejected for its normal).
      bool wall = false;
      for (int q = 1; wall_test && q <= 3 && !wall; ++q) {
        for (int j = 1; j <= 3 && !wall; ++j) {
          const Vec2 x = p0 + d * (0.25 * q) + out_n * (probe + wall_reach * (j / 3.0));
          const Eigen::Vector3f pq = (pE + x.x() * e1E + x.y() * e2E).cast<float>();
          float fu = 0, fv = 0;
          if (!sp.project(pq, fu, fv)) continue;
          const std::size_t i = static_cast<std::size_t>(static_cast<int>(fv)) * static_cast<std::size_t>(W) +
                                static_cast<std::size_t>(static_cast<int>(fu));
          Eigen::Vector3f seen = sp.point(i);
          if (state[i] == FloorPixel::kNoPoint && !sp.rejected_point(i, seen)) continue;
          const Eigen::Vector3d hit = seen.cast<double>() - pE;
          const double height = nE.dot(hit);
          const double beyond = out_n.dot(Vec2(e1E.dot(hit), e2E.dot(hit)) - p0);  // from the edge, in the plane
          wall = height > tol && height > tan_wall * beyond;
        }
      }
      if (wall) ++stats_.edges_wall;
      const double offset = wall ? -inset - wall_inset : internal ? grow : -inset;
      if (!internal) real_lines_[n_real++] = Eigen::Vector3d(out_n.x(), out_n.y(), out_n.dot(p0) + offset);
      na = clip_half_plane(a, na, out_n, out_n.dot(p0) + offset, b);
      std::swap(a, b);
    }

    // Creases: cut at the intersection line with each nearby segment of another orientation.
    for (std::size_t t = 0; creases && t < S && na >= 3; ++t) {
      if (t == s || hull_off_[t + 1] == hull_off_[t]) continue;
      const SuperpixelCluster& h = sp.segment(t);
      if (h.u_min > g.u_max + near_px || g.u_min > h.u_max + near_px || h.v_min > g.v_max + near_px ||
          g.v_min > h.v_max + near_px) {
        continue;
      }
      const PlaneBasis& o = basis_[t];
      if (basis.n.dot(o.n) >= cos_crease) continue;
      // The line in this region's plane: m . x = c (x in its plane coordinates).
      const Vec2 m(o.n.dot(basis.e1), o.n.dot(basis.e2));
      const double c = o.n.dot(o.origin - basis.origin);
      const double mn = m.norm();
      if (mn < 1e-9) continue;
      // The other centroid, projected on this plane, lies across the line.
      const Eigen::Vector3d d_o = o.origin - basis.origin;
      const double side_self = -c;
      const double side_other = m.dot(Vec2(basis.e1.dot(d_o), basis.e2.dot(d_o))) - c;
      if (side_self * side_other >= 0) continue;
      // The line passes within reach of the other hull (in its plane coordinates).
      const Vec2 m_o(basis.n.dot(o.e1), basis.n.dot(o.e2));
      const double c_o = basis.n.dot(basis.origin - o.origin);
      const double mn_o = m_o.norm();
      if (mn_o < 1e-9 || std::fabs(c_o) / mn_o > radius_[t] + reach) continue;
      {
        const Vec2* ho = hull_.get() + hull_off_[t];
        const auto no = static_cast<std::size_t>(hull_off_[t + 1] - hull_off_[t]);
        double lo_o = INFINITY, hi_o = -INFINITY;
        for (std::size_t k = 0; k < no; ++k) {
          const double f = (m_o.dot(ho[k]) - c_o) / mn_o;
          lo_o = std::min(lo_o, f);
          hi_o = std::max(hi_o, f);
        }
        if (lo_o > reach || hi_o < -reach) continue;
      }
      // Keep this region's side (its centroid, x = 0).
      const double sgn = side_self < 0 ? 1.0 : -1.0;
      bool cuts = false;
      for (std::size_t k = 0; k < na && !cuts; ++k) cuts = sgn * (m.dot(a[k]) - c) > 0;
      if (!cuts) continue;
      na = clip_half_plane(a, na, sgn * m, sgn * c, b);
      std::swap(a, b);
      ++stats_.crease_clips;
    }
    if (na < 3) {
      ++stats_.dropped_small;
      continue;
    }
    na = simplify_convex(a, na, static_cast<std::size_t>(cfg_.max_vertices), 1e-10);
    if (polygon_area(a, na) < cfg_.min_area) {
      ++stats_.dropped_small;
      continue;
    }
    msg::PlanarRegion& r = out.regions[out.count];
    if (write_region(basis, a, na, static_cast<std::uint32_t>(s), g.support, r)) {
      // The origin's distance inside the real edges' lines (internal edges continue the surface).
      const Vec2 c = polygon_centroid(a, na);
      double clearance = kNoRealEdge;
      for (std::size_t k = 0; k < n_real; ++k) {
        clearance = std::min(clearance, real_lines_[k].z() - real_lines_[k].head<2>().dot(c));
      }
      r.edge_clearance = std::max(0.0, clearance);
      ++out.count;
    }
  }
  stats_.regions = out.count;
}

}  // namespace quadpips::perception
