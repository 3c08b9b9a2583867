#include "sim_stub/terrain.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "common/math/se3.hpp"
#include "sim_stub/mjcf.hpp"

namespace quadpips::sim {

using msg::Steppability;

namespace {

constexpr std::size_t kGroundIndex = SIZE_MAX;
constexpr int kEdgeSamples = 9;
constexpr double kProbeOffset = 0.02;  // m outside a face where the neighbouring terrain is read
constexpr int kFootprintSamples = 16;  // directions around a round object's footprint

Steppability fixed_label(LabelPolicy p) {
  switch (p) {
    case LabelPolicy::kSteppable: return Steppability::kSteppable;
    case LabelPolicy::kPassable: return Steppability::kPassable;
    case LabelPolicy::kNonPassable: return Steppability::kNonPassable;
    case LabelPolicy::kAuto: break;
  }
  return Steppability::kUnknown;
}

Steppability by_discontinuity(double h) {
  return h <= kSwingHeightMax ? Steppability::kPassable : Steppability::kNonPassable;
}

Steppability worst(Steppability a, Steppability b) { return a == Steppability::kNonPassable ? a : b; }

}  // namespace

TerrainScene::TerrainScene(const mjModel* m, const World& world) {
  ground_z_ = world.ground.z;
  top_z_ = ground_z_;
  auto fill_mj = [&](TerrainGeom& t, const std::string& name) {
    t.mj_id = mj_name2id(m, mjOBJ_GEOM, name.c_str());
    if (t.mj_id < 0) throw std::runtime_error("sim: compiled model lacks geom '" + name + "'");
    const auto id = static_cast<std::size_t>(t.mj_id);
    t.mj_type = m->geom_type[id];
    for (std::size_t k = 0; k < 3; ++k) {
      t.pos[k] = m->geom_pos[3 * id + k];
      t.size[k] = m->geom_size[3 * id + k];
    }
    mju_quat2Mat(t.mat.data(), m->geom_quat + 4 * id);
  };

  TerrainGeom ground;
  ground.world_index = kGroundIndex;
  ground.role = world.ground.role;
  ground.centre = Eigen::Vector3d(0, 0, ground_z_);
  ground.bound_radius = std::numeric_limits<double>::infinity();
  fill_mj(ground, "ground");
  geoms_.push_back(ground);

  for (std::size_t i = 0; i < world.geoms.size(); ++i) {
    const WorldGeom& g = world.geoms[i];
    TerrainGeom t;
    t.world_index = i;
    t.shape = g.shape;
    t.role = g.role;
    t.centre = g.pos;
    t.R = math::quat_from_rpy(g.rpy.x(), g.rpy.y(), g.rpy.z()).toRotationMatrix();
    t.half = g.size / 2;
    switch (g.shape) {
      case Shape::kBox:
      case Shape::kWedge: t.bound_radius = t.half.norm(); break;
      case Shape::kCylinder: t.bound_radius = std::hypot(g.radius, g.length / 2); break;
      case Shape::kSphere: t.bound_radius = g.radius; break;
      case Shape::kCapsule: t.bound_radius = g.length / 2; break;
    }
    t.bound_radius += 1e-9;
    fill_mj(t, terrain_geom_name(i));
    // Highest point: the bounding box of the rotated extents.
    const Eigen::Vector3d ext = t.R.cwiseAbs() * t.half;
    top_z_ = std::max(top_z_, g.pos.z() + ext.z());
    t.pole = g.shape == Shape::kCylinder && std::abs(t.R(2, 2)) < std::cos(M_PI / 4);
    geoms_.push_back(t);
  }
  resolve_labels(world);
}

namespace {
// The wedge as the convex solid it is (in its frame: -hz <= z <= x hz / hx, x <= hx, |y| <= hy),
// clipped against the ray (Cyrus-Beck). Exact in double; the same answer as mj_rayMesh on the
// six-vertex mesh MuJoCo collides with (float vertices: within 1e-7 m), at a fraction of the cost.
double ray_wedge(const TerrainGeom& t, const mjtNum pnt[3], const mjtNum vec[3]) {
  const Eigen::Vector3d o = t.R.transpose() * (Eigen::Vector3d(pnt[0], pnt[1], pnt[2]) - t.centre);
  const Eigen::Vector3d v = t.R.transpose() * Eigen::Vector3d(vec[0], vec[1], vec[2]);
  const Eigen::Vector3d& h = t.half;
  const double slope = h.z() / h.x();
  // Half-spaces a . p <= b as (b - a . o, a . v): bottom, top, high end, left, right.
  const double num[5] = {h.z() + o.z(), slope * o.x() - o.z(), h.x() - o.x(), h.y() - o.y(), h.y() + o.y()};
  const double den[5] = {-v.z(), v.z() - slope * v.x(), v.x(), v.y(), -v.y()};
  double t0 = -std::numeric_limits<double>::infinity(), t1 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 5; ++k) {
    if (den[k] == 0.0) {
      if (num[k] < 0.0) return -1.0;  // parallel and outside
      continue;
    }
    const double s = num[k] / den[k];
    if (den[k] < 0.0) {
      t0 = std::max(t0, s);  // entering
    } else {
      t1 = std::min(t1, s);  // leaving
    }
  }
  if (t0 > t1 || t1 < 0.0) return -1.0;
  return t0 >= 0.0 ? t0 : t1;
}
}  // namespace

double TerrainScene::ray_geom(int terrain, const mjtNum pnt[3], const mjtNum vec[3]) const {
  const TerrainGeom& t = geoms_[static_cast<std::size_t>(terrain)];
  if (t.shape == Shape::kWedge) return ray_wedge(t, pnt, vec);
  return mju_rayGeom(t.pos.data(), t.mat.data(), t.size.data(), pnt, vec, t.mj_type);
}

RayHit TerrainScene::ray(const Eigen::Vector3d& pnt, const Eigen::Vector3d& vec, int exclude) const {
  RayHit best;
  const mjtNum p[3] = {pnt.x(), pnt.y(), pnt.z()};
  const mjtNum v[3] = {vec.x(), vec.y(), vec.z()};
  const double vv = vec.squaredNorm();
  for (std::size_t i = 0; i < geoms_.size(); ++i) {
    if (static_cast<int>(i) == exclude) continue;
    const TerrainGeom& t = geoms_[i];
    if (i != 0) {
      // Bounding-sphere rejection: the ray's closest approach to the centre.
      const Eigen::Vector3d w = t.centre - pnt;
      const double s = std::max(0.0, w.dot(vec) / vv);
      if ((w - s * vec).squaredNorm() > t.bound_radius * t.bound_radius) continue;
    }
    const double x = ray_geom(static_cast<int>(i), p, v);
    if (x >= 0.0 && (best.distance < 0.0 || x < best.distance)) {
      best.distance = x;
      best.terrain = static_cast<int>(i);
    }
  }
  return best;
}

double TerrainScene::height_at(double x, double y, int exclude, int* terrain) const {
  const double z0 = top_z_ + 1.0;
  const RayHit h = ray(Eigen::Vector3d(x, y, z0), Eigen::Vector3d(0, 0, -1), exclude);
  if (terrain) *terrain = h.terrain;
  return h.distance < 0.0 ? -std::numeric_limits<double>::infinity() : z0 - h.distance;
}

double TerrainScene::side_discontinuity(int self, const std::vector<Eigen::Vector3d>& edge,
                                        const std::vector<Eigen::Vector3d>& outward) const {
  double worst_h = -std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < edge.size(); ++k) {
    Eigen::Vector3d n(outward[k].x(), outward[k].y(), 0.0);
    if (n.norm() < 1e-6) n = outward[k];
    const Eigen::Vector3d q = edge[k] + kProbeOffset * n.normalized();
    worst_h = std::max(worst_h, edge[k].z() - height_at(q.x(), q.y(), self));
  }
  return worst_h;
}

double TerrainScene::footprint_support(int self, const WorldGeom& g) const {
  const TerrainGeom& t = geoms_[static_cast<std::size_t>(self)];
  // Horizontal footprint of a sphere (radius r) or of a segment of half length h along the local
  // z axis swept by r (capsule, lying cylinder): its support function in direction d is
  // |h a.d| + r, a the axis projected on the ground.
  double h = 0.0;
  if (t.shape == Shape::kCapsule) h = std::max(0.0, g.length / 2 - g.radius);
  if (t.shape == Shape::kCylinder) h = g.length / 2;
  const Eigen::Vector3d axis = t.R.col(2);
  double lowest = std::numeric_limits<double>::infinity();
  for (int k = 0; k < kFootprintSamples; ++k) {
    const double a = 2.0 * M_PI * k / kFootprintSamples;
    const Eigen::Vector2d d(std::cos(a), std::sin(a));
    const double reach = std::abs(h * (axis.x() * d.x() + axis.y() * d.y())) + g.radius + kProbeOffset;
    int below = -1;
    const double z = height_at(t.centre.x() + reach * d.x(), t.centre.y() + reach * d.y(), self, &below);
    // A pit is no place to step from: a barrier lying across a beam is measured from the beam.
    if (below >= 0 && geoms_[static_cast<std::size_t>(below)].role == Role::kHazard) continue;
    lowest = std::min(lowest, z);
  }
  return std::isfinite(lowest) ? lowest : height_at(t.centre.x(), t.centre.y(), self);
}

void TerrainScene::resolve_labels(const World& world) {
  geoms_[0].face_label.fill(world.ground.label == LabelPolicy::kAuto ? Steppability::kSteppable
                                                                      : fixed_label(world.ground.label));
  for (std::size_t i = 1; i < geoms_.size(); ++i) {
    TerrainGeom& t = geoms_[i];
    const WorldGeom& g = world.geoms[t.world_index];
    const int self = static_cast<int>(i);
    if (g.label != LabelPolicy::kAuto) {
      t.face_label.fill(fixed_label(g.label));
      continue;
    }
    std::vector<Eigen::Vector3d> edge, out;
    auto sample_edge = [&](const Eigen::Vector3d& a_local, const Eigen::Vector3d& b_local, const Eigen::Vector3d& n_local) {
      edge.clear();
      out.clear();
      // Samples stop kProbeOffset short of the edge's ends: a probe off a corner reads the
      // terrain beside the neighbouring face (the floor beside a stair), not in front of this one.
      const double length = (b_local - a_local).norm();
      const double inset = length > 0.0 ? std::min(kProbeOffset, 0.25 * length) / length : 0.0;
      for (int k = 0; k < kEdgeSamples; ++k) {
        const double s = inset + (1.0 - 2.0 * inset) * static_cast<double>(k) / (kEdgeSamples - 1);
        edge.push_back(t.centre + t.R * (a_local + s * (b_local - a_local)));
        out.push_back(t.R * n_local);
      }
      return by_discontinuity(side_discontinuity(self, edge, out));
    };
    const Eigen::Vector3d& h = t.half;
    switch (t.shape) {
      case Shape::kBox: {
        // Top face: the one whose outward normal points most upward.
        int top = 0;
        for (int f = 1; f < 6; ++f) {
          const double sf = (f % 2) ? 1.0 : -1.0, st = (top % 2) ? 1.0 : -1.0;
          if (sf * t.R(2, f / 2) > st * t.R(2, top / 2)) top = f;
        }
        const int ta = top / 2;
        const double ts = (top % 2) ? 1.0 : -1.0;
        Steppability bottom = Steppability::kPassable;
        for (int f = 0; f < 6; ++f) {
          const int a = f / 2;
          if (a == ta) continue;
          const double s = (f % 2) ? 1.0 : -1.0;
          const int b = 3 - a - ta;
          Eigen::Vector3d p0 = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::Zero();
          p0[a] = s * h[a];
          p0[ta] = ts * h[ta];
          n[a] = s;
          Eigen::Vector3d p1 = p0;
          p0[b] = -h[b];
          p1[b] = h[b];
          t.face_label[static_cast<std::size_t>(f)] = sample_edge(p0, p1, n);
          bottom = worst(t.face_label[static_cast<std::size_t>(f)], bottom);
        }
        t.face_label[static_cast<std::size_t>(top)] = Steppability::kSteppable;
        t.face_label[static_cast<std::size_t>(2 * ta + (top % 2 ? 0 : 1))] = bottom;
        break;
      }
      case Shape::kWedge: {
        const Eigen::Vector3d lo_l(-h.x(), h.y(), -h.z()), hi_l(h.x(), h.y(), h.z());
        const Eigen::Vector3d lo_r(-h.x(), -h.y(), -h.z()), hi_r(h.x(), -h.y(), h.z());
        t.face_label[0] = Steppability::kSteppable;
        t.face_label[2] = sample_edge(hi_r, hi_l, Eigen::Vector3d::UnitX());
        t.face_label[3] = sample_edge(lo_l, hi_l, Eigen::Vector3d::UnitY());
        t.face_label[4] = sample_edge(lo_r, hi_r, -Eigen::Vector3d::UnitY());
        t.face_label[1] = worst(t.face_label[2], worst(t.face_label[3], t.face_label[4]));
        break;
      }
      case Shape::kCylinder:
        if (!t.pole) {
          const double st = t.R(2, 2) > 0 ? 1.0 : -1.0;
          edge.clear();
          out.clear();
          for (int k = 0; k < 16; ++k) {
            const double a = 2.0 * M_PI * k / 16.0;
            const Eigen::Vector3d radial(std::cos(a), std::sin(a), 0.0);
            edge.push_back(t.centre + t.R * (g.radius * radial + Eigen::Vector3d(0, 0, st * h.z())));
            out.push_back(t.R * radial);
          }
          t.face_label[0] = by_discontinuity(side_discontinuity(self, edge, out));
          t.face_label[st > 0 ? 2 : 1] = Steppability::kSteppable;
          t.face_label[st > 0 ? 1 : 2] = t.face_label[0];
          break;
        }
        [[fallthrough]];
      case Shape::kSphere:
      case Shape::kCapsule: {
        const double c = std::abs(t.R(2, 2));
        double top = t.centre.z();
        if (t.shape == Shape::kSphere) top += g.radius;
        if (t.shape == Shape::kCapsule) top += c * (g.length / 2 - g.radius) + g.radius;
        if (t.shape == Shape::kCylinder) top += c * g.length / 2 + g.radius * std::sqrt(std::max(0.0, 1 - c * c));
        // The step a foot meets is the top over the lowest terrain around the footprint, not
        // over what lies under the centre: in clutter the centre may sit inside another object
        // while the shape still rises its full height over the floor beside it.
        t.face_label.fill(by_discontinuity(top - footprint_support(self, g)));
        break;
      }
    }
  }
}

msg::Steppability TerrainScene::label_at(int terrain, const Eigen::Vector3d& p) const {
  if (terrain < 0 || static_cast<std::size_t>(terrain) >= geoms_.size()) return Steppability::kUnknown;
  const TerrainGeom& t = geoms_[static_cast<std::size_t>(terrain)];
  if (terrain == 0 || t.shape == Shape::kSphere || t.shape == Shape::kCapsule || t.pole) return t.face_label[0];
  const Eigen::Vector3d l = t.R.transpose() * (p - t.centre);
  const Eigen::Vector3d& h = t.half;
  switch (t.shape) {
    case Shape::kBox: {
      int a = 0;
      double best = -1.0;
      for (int k = 0; k < 3; ++k) {
        const double r = std::abs(l[k]) / h[k];
        if (r > best) {
          best = r;
          a = k;
        }
      }
      return t.face_label[static_cast<std::size_t>(2 * a + (l[a] > 0 ? 1 : 0))];
    }
    case Shape::kCylinder: {
      const double d_side = h.x() - std::hypot(l.x(), l.y());
      const double d_cap = h.z() - std::abs(l.z());
      if (d_cap < d_side) return t.face_label[l.z() > 0 ? 2 : 1];
      return t.face_label[0];
    }
    case Shape::kWedge: {
      // Top plane through (-hx, *, -hz) and (hx, *, hz).
      const Eigen::Vector3d nt = Eigen::Vector3d(-h.z(), 0.0, h.x()).normalized();
      const std::array<double, 5> dist = {std::abs(nt.dot(l - Eigen::Vector3d(-h.x(), 0, -h.z()))),
                                          std::abs(l.z() + h.z()), std::abs(l.x() - h.x()),
                                          std::abs(l.y() - h.y()), std::abs(l.y() + h.y())};
      const auto f = static_cast<std::size_t>(std::min_element(dist.begin(), dist.end()) - dist.begin());
      return t.face_label[f];
    }
    default: break;
  }
  return t.face_label[0];
}

}  // namespace quadpips::sim
