#include "sim_stub/depth_camera.hpp"

#include "common/msg/pose.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace quadpips::sim {

namespace {

constexpr int kTile = 16;
constexpr int kSuper = 4;  // tiles per super tile side: a first culling pass over 64 x 64 pixels
constexpr std::size_t kNormalBits = 14;
constexpr std::size_t kNormalSize = std::size_t{1} << kNormalBits;

// Inward unit normals of the pyramid of rays with x/z in [ax0, ax1] and y/z in [ay0, ay1].
std::array<Eigen::Vector3d, 4> pyramid(double ax0, double ax1, double ay0, double ay1) {
  return {Eigen::Vector3d(1, 0, -ax0).normalized(), Eigen::Vector3d(-1, 0, ax1).normalized(),
          Eigen::Vector3d(0, 1, -ay0).normalized(), Eigen::Vector3d(0, -1, ay1).normalized()};
}

// The oriented box (centre c, axes A, half extents h; camera frame) lies wholly outside one of the
// planes n . x >= 0.
bool outside(const std::array<Eigen::Vector3d, 4>& planes, const Eigen::Vector3d& c, const Eigen::Matrix3d& A,
             const Eigen::Vector3d& h) {
  for (const auto& n : planes) {
    const Eigen::Vector3d na = A.transpose() * n;
    if (n.dot(c) + h.dot(na.cwiseAbs()) < 0.0) return true;
  }
  return false;
}

}  // namespace

const std::vector<float>& normal_table() {
  static const std::vector<float> table = [] {
    std::vector<float> t(kNormalSize);
    for (std::size_t i = 0; i < kNormalSize / 2; ++i) {
      // Newton on Phi(x) = p for the upper half (p > 0.5), from x = 0: monotone, converges.
      const double p = (static_cast<double>(kNormalSize / 2 + i) + 0.5) / static_cast<double>(kNormalSize);
      double x = 0.0;
      for (int it = 0; it < 40; ++it) {
        const double f = 0.5 * std::erfc(-x / std::sqrt(2.0)) - p;
        const double df = std::exp(-0.5 * x * x) / std::sqrt(2.0 * M_PI);
        const double step = f / df;
        x -= step;
        if (std::abs(step) < 1e-12) break;
      }
      t[kNormalSize / 2 + i] = static_cast<float>(x);
      t[kNormalSize / 2 - 1 - i] = static_cast<float>(-x);
    }
    return t;
  }();
  return table;
}

DepthCamera::DepthCamera(const TerrainScene& scene, const CameraIntrinsics& k, const DepthNoise& noise,
                         std::uint64_t seed)
    : scene_(scene), k_(k), noise_(noise), rng_(seed, kStreamDepth) {
  const auto w = static_cast<std::size_t>(k.width), h = static_cast<std::size_t>(k.height);
  ray_x_.resize(w);
  ray_y_.resize(h);
  for (std::size_t u = 0; u < w; ++u) ray_x_[u] = (static_cast<double>(u) - k.cx) / k.fx;
  for (std::size_t v = 0; v < h; ++v) ray_y_[v] = (static_cast<double>(v) - k.cy) / k.fy;
  tiles_x_ = (k.width + kTile - 1) / kTile;
  tiles_y_ = (k.height + kTile - 1) / kTile;
  for (int ty = 0; ty < tiles_y_; ++ty) {
    for (int tx = 0; tx < tiles_x_; ++tx) {
      const auto u0 = static_cast<std::size_t>(tx * kTile), v0 = static_cast<std::size_t>(ty * kTile);
      const std::size_t u1 = std::min(w, u0 + kTile) - 1, v1 = std::min(h, v0 + kTile) - 1;
      tiles_.push_back({pyramid(ray_x_[u0], ray_x_[u1], ray_y_[v0], ray_y_[v1])});
    }
  }
  supers_x_ = (tiles_x_ + kSuper - 1) / kSuper;
  supers_y_ = (tiles_y_ + kSuper - 1) / kSuper;
  for (int sy = 0; sy < supers_y_; ++sy) {
    for (int sx = 0; sx < supers_x_; ++sx) {
      const auto u0 = static_cast<std::size_t>(sx * kSuper * kTile), v0 = static_cast<std::size_t>(sy * kSuper * kTile);
      const std::size_t u1 = std::min(w, u0 + kSuper * kTile) - 1, v1 = std::min(h, v0 + kSuper * kTile) - 1;
      supers_.push_back({pyramid(ray_x_[u0], ray_x_[u1], ray_y_[v0], ray_y_[v1])});
    }
  }
  image_planes_ = {pyramid(ray_x_.front(), ray_x_.back(), ray_y_.front(), ray_y_.back())};
  const std::size_t n = scene.geoms().size();
  frame_.reserve(n);
  super_.reserve(n);
  tile_.reserve(n);
  centres_.resize(n);
  axes_.resize(n);
  clean_.resize(w * h);
  (void)normal_table();
}

void DepthCamera::render(const math::Pose& world_T_camera, TimeNs t, msg::DepthImage& out, msg::LabelImage* labels) {
  out.t_sample = t;
  out.width = k_.width;
  out.height = k_.height;
  out.fx = static_cast<float>(k_.fx);
  out.fy = static_cast<float>(k_.fy);
  out.cx = static_cast<float>(k_.cx);
  out.cy = static_cast<float>(k_.cy);
  out.world_T_camera = msg::to_data(world_T_camera);
  if (labels) {
    labels->t_sample = t;
    labels->width = k_.width;
    labels->height = k_.height;
  }
  render(world_T_camera, out.depth.data(), labels ? labels->label.data() : nullptr);
}

void DepthCamera::render(const math::Pose& world_T_camera, float* depth, std::uint8_t* labels) {
  const Eigen::Matrix3d R = world_T_camera.rotation.toRotationMatrix();
  const Eigen::Vector3d p = world_T_camera.translation;
  const auto& geoms = scene_.geoms();
  const double zmax = k_.max_range;

  // Frame culling by each geom's oriented bounding box, then sort by the box's nearest depth
  // (index breaks ties: deterministic).
  frame_.clear();
  for (std::size_t i = 1; i < geoms.size(); ++i) {
    const TerrainGeom& g = geoms[i];
    const Eigen::Vector3d c = R.transpose() * (g.centre - p);
    const Eigen::Matrix3d A = R.transpose() * g.R;
    centres_[i] = c;
    axes_[i] = A;
    const double dz = g.half.dot(A.row(2).transpose().cwiseAbs());
    if (c.z() + dz <= 0.0 || c.z() - dz > zmax) continue;
    if (outside(image_planes_.n, c, A, g.half)) continue;
    frame_.push_back({static_cast<int>(i), c.z() - dz});
  }
  std::sort(frame_.begin(), frame_.end(), [](const Candidate& a, const Candidate& b) {
    return a.near < b.near || (a.near == b.near && a.terrain < b.terrain);
  });

  float* out = noise_.enabled ? clean_.data() : depth;
  for (int sy = 0; sy < supers_y_; ++sy) {
    for (int sx = 0; sx < supers_x_; ++sx) {
      super_.clear();
      const TilePlanes& sp = supers_[static_cast<std::size_t>(sy * supers_x_ + sx)];
      for (const Candidate& c : frame_) {
        const auto i = static_cast<std::size_t>(c.terrain);
        if (!outside(sp.n, centres_[i], axes_[i], geoms[i].half)) super_.push_back(c);
      }
      for (int ty = sy * kSuper; ty < std::min(tiles_y_, (sy + 1) * kSuper); ++ty) {
        for (int tx = sx * kSuper; tx < std::min(tiles_x_, (sx + 1) * kSuper); ++tx) {
          render_tile(tx, ty, R, p, out, labels);
        }
      }
    }
  }
  if (noise_.enabled) {
    std::copy(clean_.begin(), clean_.end(), depth);
    add_noise(depth, labels);
  }
}

void DepthCamera::render_tile(int tx, int ty, const Eigen::Matrix3d& R, const Eigen::Vector3d& p, float* out,
                              std::uint8_t* labels) {
  const auto& geoms = scene_.geoms();
  const TilePlanes& planes = tiles_[static_cast<std::size_t>(ty * tiles_x_ + tx)];
  tile_.clear();
  for (const Candidate& c : super_) {
    const auto i = static_cast<std::size_t>(c.terrain);
    if (!outside(planes.n, centres_[i], axes_[i], geoms[i].half)) tile_.push_back(c);
  }
  const mjtNum pnt[3] = {p.x(), p.y(), p.z()};
  const Eigen::Vector3d r0 = R.col(0), r1 = R.col(1), r2 = R.col(2);
  const auto w = static_cast<std::size_t>(k_.width), h = static_cast<std::size_t>(k_.height);
  const double zmax = k_.max_range;
  const double z0 = scene_.ground_z();
  const bool above_ground = p.z() > z0;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const auto u0 = static_cast<std::size_t>(tx * kTile), v0 = static_cast<std::size_t>(ty * kTile);
  const std::size_t u1 = std::min(w, u0 + kTile), v1 = std::min(h, v0 + kTile);
  for (std::size_t v = v0; v < v1; ++v) {
    const Eigen::Vector3d base = r2 + ray_y_[v] * r1;
    for (std::size_t u = u0; u < u1; ++u) {
      // Unnormalised ray with unit optical-axis component: the ray parameter is the depth z.
      const Eigen::Vector3d dir = base + ray_x_[u] * r0;
      const mjtNum vec[3] = {dir.x(), dir.y(), dir.z()};
      // The ground plane z = z0, seen from above (as MuJoCo's ray_plane: only rays going down).
      double best = std::numeric_limits<double>::infinity();
      int hit = -1;
      if (above_ground && dir.z() < 0.0) {
        best = (z0 - p.z()) / dir.z();
        hit = 0;
      }
      for (const Candidate& c : tile_) {
        if (c.near >= best) break;  // sorted by nearest possible depth: nothing later can be nearer
        const double x = scene_.ray_geom(c.terrain, pnt, vec);
        if (x >= 0.0 && x < best) {
          best = x;
          hit = c.terrain;
        }
      }
      const std::size_t idx = v * w + u;
      const bool valid = hit >= 0 && best >= k_.min_range && best <= zmax;
      out[idx] = valid ? static_cast<float>(best) : nan;
      if (labels) {
        labels[idx] = hit >= 0 && best <= zmax ? static_cast<std::uint8_t>(scene_.label_at(hit, p + best * dir))
                                               : static_cast<std::uint8_t>(msg::Steppability::kUnknown);
      }
    }
  }
}

void DepthCamera::add_noise(float* depth, std::uint8_t* /*labels*/) {
  const auto w = static_cast<std::size_t>(k_.width), h = static_cast<std::size_t>(k_.height);
  const std::vector<float>& table = normal_table();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const auto edge_p = static_cast<std::uint64_t>(noise_.edge_dropout * 65536.0);
  const auto drop_p = static_cast<std::uint64_t>(noise_.pixel_dropout * 65536.0 * 65536.0);
  const float q = static_cast<float>(noise_.quantum), inv_q = q > 0.0f ? 1.0f / q : 0.0f;
  const auto jump0 = static_cast<float>(noise_.edge_jump), jump_rel = static_cast<float>(noise_.edge_jump_rel);
  const auto s0 = static_cast<float>(noise_.sigma_const), s2 = static_cast<float>(noise_.sigma_quad);
  const auto zmin = static_cast<float>(k_.min_range), zmax = static_cast<float>(k_.max_range);
  // One 64-bit draw per frame from the camera's stream; per pixel a counter-based splitmix64 of it
  // (fast, and the same pixel gets the same deviate whatever the others did).
  const std::uint64_t frame_key = rng_.bits();
  for (std::size_t v = 0; v < h; ++v) {
    for (std::size_t u = 0; u < w; ++u) {
      const std::size_t i = v * w + u;
      const float z = clean_[i];
      if (std::isnan(z)) continue;
      const std::uint64_t b = splitmix64(frame_key + i);
      // 14 bits: normal deviate; 16 bits: edge decision; 32 bits: pixel dropout.
      const float n = table[b & (kNormalSize - 1)];
      const std::uint64_t e = (b >> kNormalBits) & 0xFFFF;
      const std::uint64_t dcut = b >> 32;
      const float thr = jump0 + jump_rel * z;
      auto jump = [&](float nb) { return !(std::abs(z - nb) <= thr); };  // NaN neighbour: an edge
      const bool edge = (u > 0 && jump(clean_[i - 1])) || (u + 1 < w && jump(clean_[i + 1])) ||
                        (v > 0 && jump(clean_[i - w])) || (v + 1 < h && jump(clean_[i + w]));
      if ((edge && e < edge_p) || dcut < drop_p) {
        depth[i] = nan;
        continue;
      }
      float zn = z + (s0 + s2 * z * z) * n;
      if (q > 0.0f) zn = static_cast<float>(static_cast<std::int64_t>(zn * inv_q + 0.5f)) * q;  // zn > 0
      depth[i] = (zn >= zmin && zn <= zmax) ? zn : nan;
    }
  }
  // Holes: elliptical blobs.
  const int holes = static_cast<int>(rng_.uniform() * (2.0 * noise_.holes_mean + 1.0));
  for (int k = 0; k < holes; ++k) {
    const double cu = rng_.uniform(0.0, static_cast<double>(w)), cv = rng_.uniform(0.0, static_cast<double>(h));
    const double ru = rng_.uniform(noise_.hole_radius_min, noise_.hole_radius_max);
    const double rv = rng_.uniform(noise_.hole_radius_min, noise_.hole_radius_max);
    const auto v_lo = static_cast<std::size_t>(std::max(0.0, std::floor(cv - rv)));
    const auto v_hi = static_cast<std::size_t>(std::min(static_cast<double>(h - 1), std::ceil(cv + rv)));
    const auto u_lo = static_cast<std::size_t>(std::max(0.0, std::floor(cu - ru)));
    const auto u_hi = static_cast<std::size_t>(std::min(static_cast<double>(w - 1), std::ceil(cu + ru)));
    for (std::size_t v = v_lo; v <= v_hi; ++v) {
      for (std::size_t u = u_lo; u <= u_hi; ++u) {
        const double du = (static_cast<double>(u) - cu) / ru, dv = (static_cast<double>(v) - cv) / rv;
        if (du * du + dv * dv <= 1.0) depth[v * w + u] = nan;
      }
    }
  }
}

}  // namespace quadpips::sim
