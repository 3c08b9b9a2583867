#include "tests/perception/egocan/sim_frames.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include "common/testing/source_tree.hpp"

namespace quadpips::testing::simframes {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string source_dir() { return ::quadpips::testing::source_dir(); }

// The box axis that points most nearly up, and its sign.
void up_axis(const Eigen::Matrix3d& R, int& axis, double& sign) {
  axis = 0;
  for (int a = 1; a < 3; ++a) {
    if (std::abs(R(2, a)) > std::abs(R(2, axis))) axis = a;
  }
  sign = R(2, axis) > 0 ? 1.0 : -1.0;
}

}  // namespace

SimWorld::SimWorld(const std::string& robot, const std::string& world) {
  const std::string root = source_dir();
  sim::SimOptions opt;
  opt.noise = true;
  opt.settle_time = 0.0;
  sim_ = sim::Simulator::from_files(root + "/config/robots/" + robot + ".yaml",
                                    root + "/config/worlds/" + robot + "/" + world + ".yaml", opt);
  base_T_camera_ = sim_->base_pose().inverse() * sim_->camera_pose();
  base_height_ = sim_->robot().nominal_base_height;
  const sim::CameraIntrinsics k = sim_->camera().intrinsics();
  sim::DepthNoise none = sim_->camera().noise();
  none.enabled = false;
  clean_ = std::make_unique<sim::DepthCamera>(sim_->terrain(), k, none, 1);
  sim::DepthNoise noise = sim_->camera().noise();
  noise.enabled = true;
  noisy_ = std::make_unique<sim::DepthCamera>(sim_->terrain(), k, noise, 1);
}

SimWorld::~SimWorld() = default;

void SimWorld::render(const math::Pose& world_T_camera, bool noise, std::uint64_t seed, msg::DepthImage& out,
                      msg::LabelImage* labels, TimeNs t) {
  sim::DepthCamera& cam = noise ? *noisy_ : *clean_;
  cam.reseed(seed);
  cam.render(world_T_camera, t, out, labels);
  const sim::CameraIntrinsics& k = cam.intrinsics();
  if (!labels || sim_->world().ground.role != sim::Role::kHazard) return;
  // A hazard ground (a pit floor) is no terrain: any contact fails the trial. sim_stub's auto
  // label policy still calls the ground steppable, so its pixels are relabelled non-passable,
  // what a steppability labeller must say of a pit floor (the world file's role is the truth).
  const Eigen::Matrix3d R = world_T_camera.rotation.toRotationMatrix();
  const double z_pit = sim_->terrain().ground_z() + 0.05;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(k.width) + static_cast<std::size_t>(u);
      const double z = out.depth[i];
      if (!(z > 0)) continue;
      const Eigen::Vector3d ray((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      if ((world_T_camera.translation + z * (R * ray)).z() < z_pit) {
        labels->label[i] = static_cast<std::uint8_t>(msg::Steppability::kNonPassable);
      }
    }
  }
}

double SimWorld::height_at(double x, double y, int* terrain) const { return sim_->terrain().height_at(x, y, -1, terrain); }

math::Pose SimWorld::base_at(double x, double y, double yaw) const {
  const Eigen::Matrix2d Rz = Eigen::Rotation2Dd(yaw).toRotationMatrix();
  std::array<Eigen::Vector3d, 4> feet;
  const double fx[4] = {0.19, 0.19, -0.19, -0.19}, fy[4] = {0.13, -0.13, 0.13, -0.13};
  for (int f = 0; f < 4; ++f) {
    const Eigen::Vector2d c = Eigen::Vector2d(x, y) + Rz * Eigen::Vector2d(fx[f], fy[f]);
    double h = -kInf;
    for (int i = -2; i <= 2; ++i) {
      for (int j = -2; j <= 2; ++j) h = std::max(h, height_at(c.x() + 0.03 * i, c.y() + 0.03 * j));
    }
    feet[static_cast<std::size_t>(f)] = Eigen::Vector3d(c.x(), c.y(), h);
  }
  // A foot over a hole (stepping stones) would step elsewhere: it takes the highest foot's height
  // when more than a swing height (0.15 m) below it.
  double top = -kInf;
  for (const auto& p : feet) top = std::max(top, p.z());
  for (auto& p : feet) {
    if (p.z() < top - 0.15) p.z() = top;
  }
  const double z = 0.25 * (feet[0].z() + feet[1].z() + feet[2].z() + feet[3].z());
  const double front = 0.5 * (feet[0].z() + feet[1].z()), hind = 0.5 * (feet[2].z() + feet[3].z());
  const double left = 0.5 * (feet[0].z() + feet[2].z()), right = 0.5 * (feet[1].z() + feet[3].z());
  const double pitch = -std::atan2(front - hind, 0.38);  // nose up is negative pitch (rotation about +y)
  const double roll = std::atan2(left - right, 0.26);
  return math::Pose{math::quat_from_rpy(roll, pitch, yaw), Eigen::Vector3d(x, y, z + base_height_)};
}

bool SimWorld::face_normal(int terrain, const Eigen::Vector3d& p, Eigen::Vector3d& n, double& edge_distance) const {
  const auto& geoms = sim_->terrain().geoms();
  if (terrain < 0 || static_cast<std::size_t>(terrain) >= geoms.size()) return false;
  if (terrain == 0) {
    n = Eigen::Vector3d::UnitZ();
    edge_distance = kInf;
    return true;
  }
  const sim::TerrainGeom& g = geoms[static_cast<std::size_t>(terrain)];
  const Eigen::Vector3d l = g.R.transpose() * (p - g.centre);
  const Eigen::Vector3d& h = g.half;
  Eigen::Vector3d nl = Eigen::Vector3d::Zero();
  switch (g.shape) {
    case sim::Shape::kBox: {
      // The face p lies on: the axis with the smallest gap to its face; the edge distance is the
      // smallest gap of the other two axes.
      Eigen::Vector3d gap;
      for (int a = 0; a < 3; ++a) gap[a] = h[a] - std::abs(l[a]);
      int a = 0;
      for (int k = 1; k < 3; ++k) {
        if (std::abs(gap[k]) < std::abs(gap[a])) a = k;
      }
      nl[a] = l[a] > 0 ? 1.0 : -1.0;
      edge_distance = kInf;
      for (int k = 0; k < 3; ++k) {
        if (k != a) edge_distance = std::min(edge_distance, gap[k]);
      }
      break;
    }
    case sim::Shape::kCylinder: {
      if (g.pole) return false;
      const double r = std::hypot(l.x(), l.y());
      const double d_side = h.x() - r, d_cap = h.z() - std::abs(l.z());
      if (std::abs(d_cap) < std::abs(d_side)) {
        nl.z() = l.z() > 0 ? 1.0 : -1.0;
        edge_distance = d_side;
      } else {
        nl = Eigen::Vector3d(l.x() / r, l.y() / r, 0.0);
        edge_distance = d_cap;
      }
      break;
    }
    case sim::Shape::kWedge: {
      const Eigen::Vector3d nt = Eigen::Vector3d(-h.z(), 0.0, h.x()).normalized();
      const std::array<double, 5> dist = {std::abs(nt.dot(l - Eigen::Vector3d(-h.x(), 0, -h.z()))),
                                          std::abs(l.z() + h.z()), std::abs(l.x() - h.x()),
                                          std::abs(l.y() - h.y()), std::abs(l.y() + h.y())};
      const auto f = static_cast<std::size_t>(std::min_element(dist.begin(), dist.end()) - dist.begin());
      const Eigen::Vector3d normals[5] = {nt, -Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(),
                                          Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitY()};
      nl = normals[f];
      edge_distance = kInf;
      for (std::size_t k = 0; k < 5; ++k) {
        if (k != f) edge_distance = std::min(edge_distance, dist[k]);
      }
      break;
    }
    default: return false;
  }
  n = g.R * nl;
  return true;
}

int SimWorld::entry_at(const Eigen::Vector3d& p, double tol) const {
  const auto& geoms = sim_->terrain().geoms();
  int best = -1;
  double best_d = tol;
  for (std::size_t i = 0; i < geoms.size(); ++i) {
    const sim::TerrainGeom& g = geoms[i];
    double d = kInf;
    if (i == 0) {
      d = std::abs(p.z() - sim_->terrain().ground_z());
    } else {
      if ((p - g.centre).norm() > g.bound_radius + tol) continue;
      const Eigen::Vector3d l = g.R.transpose() * (p - g.centre);
      const Eigen::Vector3d& h = g.half;
      switch (g.shape) {
        case sim::Shape::kBox: {
          // Signed distance to the box surface (negative inside).
          const Eigen::Vector3d q = l.cwiseAbs() - h;
          d = std::abs(q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0));
          break;
        }
        case sim::Shape::kCylinder: {
          const double qr = std::hypot(l.x(), l.y()) - h.x(), qz = std::abs(l.z()) - h.z();
          d = std::abs(std::hypot(std::max(qr, 0.0), std::max(qz, 0.0)) + std::min(std::max(qr, qz), 0.0));
          break;
        }
        case sim::Shape::kWedge: {
          const Eigen::Vector3d nt = Eigen::Vector3d(-h.z(), 0.0, h.x()).normalized();
          // Convex solid: max of the face planes' signed distances (exact inside, a bound outside).
          const double s = std::max({nt.dot(l - Eigen::Vector3d(-h.x(), 0, -h.z())), -(l.z() + h.z()), l.x() - h.x(),
                                     l.y() - h.y(), -(l.y() + h.y())});
          d = std::abs(s);
          break;
        }
        default: break;
      }
    }
    if (d <= best_d) {
      best_d = d;
      best = static_cast<int>(i);
    }
  }
  return best;
}

double SimWorld::top_distance(int k, const Eigen::Vector3d& p) const {
  const auto& geoms = sim_->terrain().geoms();
  if (k == 0) return std::abs(p.z() - sim_->terrain().ground_z());
  const sim::TerrainGeom& g = geoms[static_cast<std::size_t>(k)];
  const Eigen::Vector3d l = g.R.transpose() * (p - g.centre);
  const Eigen::Vector3d& h = g.half;
  switch (g.shape) {
    case sim::Shape::kBox: {
      int a = 2;
      double s = 1.0;
      up_axis(g.R, a, s);
      Eigen::Vector3d q = l;
      for (int b = 0; b < 3; ++b) q[b] = b == a ? s * h[a] : std::clamp(l[b], -h[b], h[b]);
      return (l - q).norm();
    }
    case sim::Shape::kCylinder: {
      if (g.pole) return kInf;
      const double s = g.R(2, 2) > 0 ? 1.0 : -1.0;
      const double r = std::hypot(l.x(), l.y());
      const double dr = std::max(0.0, r - h.x());
      return std::hypot(dr, l.z() - s * h.z());
    }
    case sim::Shape::kWedge: {
      // Top face: the rectangle from (-hx, y, -hz) to (hx, y, hz), |y| <= hy.
      const Eigen::Vector3d a(-h.x(), 0, -h.z()), e = Eigen::Vector3d(2 * h.x(), 0, 2 * h.z());
      const double t = std::clamp((l - a).dot(e) / e.squaredNorm(), 0.0, 1.0);
      Eigen::Vector3d q = a + t * e;
      q.y() = std::clamp(l.y(), -h.y(), h.y());
      return (l - q).norm();
    }
    default: return kInf;
  }
}

bool SimWorld::top_point(int k, double x, double y, Eigen::Vector3d& q) const {
  const auto& geoms = sim_->terrain().geoms();
  if (k == 0) {
    q = Eigen::Vector3d(x, y, sim_->terrain().ground_z());
    return true;
  }
  const sim::TerrainGeom& g = geoms[static_cast<std::size_t>(k)];
  const Eigen::Vector3d& h = g.half;
  Eigen::Vector3d n, q0;
  if (g.shape == sim::Shape::kBox) {
    int a = 2;
    double s = 1.0;
    up_axis(g.R, a, s);
    n = s * g.R.col(a);
    q0 = g.centre + n * h[a];
  } else if (g.shape == sim::Shape::kCylinder && !g.pole) {
    n = (g.R(2, 2) > 0 ? 1.0 : -1.0) * g.R.col(2);
    q0 = g.centre + n * h.z();
  } else if (g.shape == sim::Shape::kWedge) {
    n = g.R * Eigen::Vector3d(-h.z(), 0.0, h.x()).normalized();
    q0 = g.centre;  // the top plane passes through the box centre
  } else {
    return false;
  }
  if (n.z() < 0.5) return false;
  q = Eigen::Vector3d(x, y, (n.dot(q0) - n.x() * x - n.y() * y) / n.z());
  return top_distance(k, q) < 1e-6;
}

msg::Steppability SimWorld::top_label(int k) const {
  const auto& geoms = sim_->terrain().geoms();
  const sim::TerrainGeom& g = geoms[static_cast<std::size_t>(k)];
  if (k == 0) return g.face_label[0];
  switch (g.shape) {
    case sim::Shape::kBox: {
      int a = 2;
      double s = 1.0;
      up_axis(g.R, a, s);
      return g.face_label[static_cast<std::size_t>(2 * a + (s > 0 ? 1 : 0))];
    }
    case sim::Shape::kCylinder:
      if (g.pole) return g.face_label[0];
      return g.face_label[g.R(2, 2) > 0 ? 2u : 1u];
    case sim::Shape::kWedge: return g.face_label[0];
    default: return g.face_label[0];
  }
}

}  // namespace quadpips::testing::simframes
