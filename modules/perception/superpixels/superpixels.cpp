#include "common/msg/pose.hpp"
#include "perception/superpixels/superpixels.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "common/config/config.hpp"

namespace quadpips::perception {

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr float kDegToRad = 0.017453292519943295f;

// Four floats as one GCC generic vector (one SSE or NEON register): sums in four interleaved
// lanes, added in a fixed order at the end (float sums do not vectorise without reassociation).
using v4f = float __attribute__((vector_size(16)));

// splitmix64: a small, fast, well-mixed generator; seeded per (seed, cluster, round).
struct Rng {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Uniform in [0, m), 0 < m < 2^32, by multiply-shift of the high 32 bits (no division; the
  // tiny bias is irrelevant here).
  std::size_t below(std::size_t m) { return static_cast<std::size_t>(((next() >> 32) * static_cast<std::uint64_t>(m)) >> 32); }
};

// Least squares of y = a x + b + c z over points given by an index functor. Returns false when
// the points are degenerate in (x, z) (collinear or fewer than three).
struct PlaneFit {
  double a = 0, b = 0, c = 0;
  double mx = 0, my = 0, mz = 0;  // centroid of the fitted points
  std::size_t count = 0;
};

class PlaneAccumulator {
 public:
  void add(float x, float y, float z) {
    const double X = x, Y = y, Z = z;
    n_ += 1;
    sx_ += X; sy_ += Y; sz_ += Z;
    sxx_ += X * X; sxz_ += X * Z; szz_ += Z * Z; sxy_ += X * Y; szy_ += Z * Y;
  }
  std::size_t count() const { return n_; }
  bool solve(PlaneFit& f) const {
    if (n_ < 3) return false;
    const double n = static_cast<double>(n_);
    const double mx = sx_ / n, my = sy_ / n, mz = sz_ / n;
    const double cxx = sxx_ / n - mx * mx, cxz = sxz_ / n - mx * mz, czz = szz_ / n - mz * mz;
    const double cxy = sxy_ / n - mx * my, czy = szy_ / n - mz * my;
    const double det = cxx * czz - cxz * cxz;
    // Relative test: the (x, z) spread must span two dimensions.
    const double tr = cxx + czz;
    if (!(tr > 0) || det <= 1e-9 * tr * tr) return false;
    f.a = (cxy * czz - czy * cxz) / det;
    f.c = (czy * cxx - cxy * cxz) / det;
    f.b = my - f.a * mx - f.c * mz;
    f.mx = mx; f.my = my; f.mz = mz;
    f.count = n_;
    return true;
  }

 private:
  std::size_t n_ = 0;
  double sx_ = 0, sy_ = 0, sz_ = 0, sxx_ = 0, sxz_ = 0, szz_ = 0, sxy_ = 0, szy_ = 0;
};

// Float least squares of y = a x + b + c z about a reference point (cancellation stays small:
// the points of one cluster lie within a few decimetres of it).
struct FloatPlaneSums {
  float n = 0, sx = 0, sy = 0, sz = 0, sxx = 0, sxz = 0, szz = 0, sxy = 0, szy = 0;
  void add(float x, float y, float z) {
    n += 1.0f;
    sx += x; sy += y; sz += z;
    sxx += x * x; sxz += x * z; szz += z * z; sxy += x * y; szy += z * y;
  }
  // Plane in reference coordinates; false when degenerate in (x, z).
  bool solve(PlaneFit& f) const {
    if (n < 3.0f) return false;
    const double N = static_cast<double>(n);
    auto mean = [N](float v) { return static_cast<double>(v) / N; };
    const double mx = mean(sx), my = mean(sy), mz = mean(sz);
    const double cxx = mean(sxx) - mx * mx, cxz = mean(sxz) - mx * mz, czz = mean(szz) - mz * mz;
    const double cxy = mean(sxy) - mx * my, czy = mean(szy) - mz * my;
    const double det = cxx * czz - cxz * cxz;
    const double tr = cxx + czz;
    if (!(tr > 0) || det <= 1e-9 * tr * tr) return false;
    f.a = (cxy * czz - czy * cxz) / det;
    f.c = (czy * cxx - cxy * cxz) / det;
    f.b = my - f.a * mx - f.c * mz;
    f.mx = mx; f.my = my; f.mz = mz;
    f.count = static_cast<std::size_t>(n);
    return true;
  }
};

// The plane y = a x + b + c z as a unit normal toward the camera (-y) and a point.
void plane_to_cluster(const PlaneFit& f, SuperpixelCluster& c) {
  Eigen::Vector3d n(f.a, -1.0, f.c);
  n.normalize();
  c.n = n.cast<float>();
  c.p = Eigen::Vector3f(static_cast<float>(f.mx), static_cast<float>(f.a * f.mx + f.b + f.c * f.mz),
                        static_cast<float>(f.mz));
}

}  // namespace

// Per segment: pixel sums and the plane sums about its first pixel.
struct Superpixels::SegAcc {
  double su = 0, sv = 0;
  float ox = 0, oy = 0, oz = 0;
  std::size_t n = 0;
  FloatPlaneSums sums;
};

SuperpixelsConfig superpixels_config_from_yaml(const config::Node& map) {
  map.expect_only({"max_abs_y", "min_normal_up", "accept_unknown_label", "default_ground",
                   "default_ground_depth", "default_ground_radius", "default_ground_margin", "k_des", "n_iter", "w_n", "w_p", "w_w", "w_c", "d_n_max",
                   "d_p_max", "d_w_max", "d_c_max", "ransac_iterations", "ransac_samples",
                   "ransac_eval", "ransac_inlier", "ransac_confidence", "seed", "region_inlier", "region_normal_deg",
                   "min_support", "warm_start", "warm_n_iter", "warm_hysteresis"});
  SuperpixelsConfig c;
  auto f = [&](std::string_view key, float fallback, double lo, double hi) {
    return static_cast<float>(map.get_double_or(key, fallback, lo, hi));
  };
  auto i = [&](std::string_view key, int fallback, std::int64_t lo, std::int64_t hi) {
    return static_cast<int>(map.get_int_or(key, fallback, lo, hi));
  };
  c.max_abs_y = f("max_abs_y", c.max_abs_y, 0.01, 100.0);
  c.min_normal_up = f("min_normal_up", c.min_normal_up, 0.0, 1.0);
  c.accept_unknown_label = map.get_bool_or("accept_unknown_label", c.accept_unknown_label);
  c.default_ground = map.get_bool_or("default_ground", c.default_ground);
  c.default_ground_depth = f("default_ground_depth", c.default_ground_depth, 0.01, 10.0);
  c.default_ground_radius = f("default_ground_radius", c.default_ground_radius, 0.0, 1000.0);
  c.default_ground_margin = f("default_ground_margin", c.default_ground_margin, 0.0, 10.0);
  c.k_des = i("k_des", c.k_des, 1, static_cast<std::int64_t>(Superpixels::kMaxClusters) / 2);
  c.n_iter = i("n_iter", c.n_iter, 1, 50);
  c.w_n = f("w_n", c.w_n, 0.0, 1e6);
  c.w_p = f("w_p", c.w_p, 0.0, 1e6);
  c.w_w = f("w_w", c.w_w, 0.0, 1e6);
  c.w_c = f("w_c", c.w_c, 0.0, 1e6);
  c.d_n_max = f("d_n_max", c.d_n_max, 1e-6, 1e6);
  c.d_p_max = f("d_p_max", c.d_p_max, 1e-6, 1e6);
  c.d_w_max = f("d_w_max", c.d_w_max, 1e-6, 1e6);
  c.d_c_max = f("d_c_max", c.d_c_max, 0.0, 1e6);
  c.ransac_iterations = i("ransac_iterations", c.ransac_iterations, 1, 1000);
  c.ransac_samples = i("ransac_samples", c.ransac_samples, 3, 1000);
  c.ransac_eval = i("ransac_eval", c.ransac_eval, 0, 100000);
  c.ransac_inlier = f("ransac_inlier", c.ransac_inlier, 1e-5, 1.0);
  c.ransac_confidence = f("ransac_confidence", c.ransac_confidence, 0.0, 0.999999);
  c.seed = static_cast<std::uint32_t>(map.get_int_or("seed", c.seed, 0, 0xFFFFFFFFll));
  c.region_inlier = f("region_inlier", c.region_inlier, 1e-5, 1.0);
  c.region_normal_deg = f("region_normal_deg", c.region_normal_deg, 0.0, 90.0);
  c.min_support = i("min_support", c.min_support, 1, 65536);
  c.warm_start = map.get_bool_or("warm_start", c.warm_start);
  c.warm_n_iter = i("warm_n_iter", c.warm_n_iter, 1, 50);
  c.warm_hysteresis = f("warm_hysteresis", c.warm_hysteresis, 0.0, 0.9);
  return c;
}

Superpixels::Superpixels(const SuperpixelsConfig& cfg)
    : cfg_(cfg),
      state_(std::make_unique<FloorPixel[]>(msg::EgocanFloorImage::kPixels)),
      px_(std::make_unique<float[]>(msg::EgocanFloorImage::kPixels)),
      py_(std::make_unique<float[]>(msg::EgocanFloorImage::kPixels)),
      pz_(std::make_unique<float[]>(msg::EgocanFloorImage::kPixels)),
      nx_(std::make_unique<float[]>(msg::EgocanFloorImage::kPixels)),
      ny_(std::make_unique<float[]>(msg::EgocanFloorImage::kPixels)),
      nz_(std::make_unique<float[]>(msg::EgocanFloorImage::kPixels)),
      rejected_y_(std::make_unique<float[]>(msg::EgocanFloorImage::kPixels)),
      label_(std::make_unique<std::int32_t[]>(msg::EgocanFloorImage::kPixels)),
      prev_label_(std::make_unique<std::int32_t[]>(msg::EgocanFloorImage::kPixels)),
      sticky_(std::make_unique<std::int32_t[]>(msg::EgocanFloorImage::kPixels)),
      seg_label_(std::make_unique<std::int16_t[]>(msg::EgocanFloorImage::kPixels)),
      stack_(std::make_unique<std::int32_t[]>(msg::EgocanFloorImage::kPixels)),
      gx_(std::make_unique<float[]>(msg::EgocanFloorImage::kPixels)),
      gy_(std::make_unique<float[]>(msg::EgocanFloorImage::kPixels)),
      gz_(std::make_unique<float[]>(msg::EgocanFloorImage::kPixels)),
      acc_(std::make_unique<Acc[]>(kMaxClusters)),
      plane_(std::make_unique<float[]>(4 * kMaxClusters)),
      row_lo_(std::make_unique<std::int16_t[]>(msg::kFloorMaxSize)),
      row_hi_(std::make_unique<std::int16_t[]>(msg::kFloorMaxSize)),
      runs_(std::make_unique<Run[]>(msg::EgocanFloorImage::kPixels)),
      seg_acc_(std::make_unique<SegAcc[]>(kMaxSegments)),
      clusters_(std::make_unique<SuperpixelCluster[]>(kMaxClusters)),
      active_(std::make_unique<std::uint8_t[]>(kMaxClusters)),
      offset_(std::make_unique<std::int32_t[]>(kMaxClusters + 1)),
      prev_(std::make_unique<SuperpixelCluster[]>(kMaxClusters)),
      prev_src_(std::make_unique<std::int32_t[]>(kMaxClusters)),
      remap_(std::make_unique<std::int32_t[]>(kMaxClusters)),
      segments_(std::make_unique<SuperpixelCluster[]>(kMaxSegments)) {
  cfg_.k_des = std::clamp(cfg_.k_des, 1, static_cast<int>(kMaxClusters / 2));
  cfg_.n_iter = std::max(cfg_.n_iter, 1);
  cfg_.warm_n_iter = std::max(cfg_.warm_n_iter, 1);
  cfg_.ransac_samples = std::max(cfg_.ransac_samples, 3);
  cfg_.ransac_iterations = std::max(cfg_.ransac_iterations, 1);
  cfg_.min_support = std::max(cfg_.min_support, 1);
}

Superpixels::~Superpixels() = default;

void Superpixels::set_default_ground(double world_z, double x, double y) {
  ground_z_ = world_z;
  ground_x_ = x;
  ground_y_ = y;
  ground_radius_ = -1.0f;
  have_ground_ = true;
}

void Superpixels::set_default_ground(const StartFloor& floor) {
  set_default_ground(floor.height, floor.x, floor.y);
  ground_radius_ = static_cast<float>(floor.radius);
}

StartFloor start_floor(const msg::BaseState& state, double foot_radius, double margin) {
  StartFloor f;
  f.x = state.world_T_base.translation[0];
  f.y = state.world_T_base.translation[1];
  double z = 0.0, reach = 0.0;
  for (const auto& p : state.foot_position) {
    z += p[2];
    reach = std::max(reach, std::hypot(p[0] - f.x, p[1] - f.y));
  }
  f.height = z / static_cast<double>(state.foot_position.size()) - foot_radius;
  f.radius = reach + margin;
  return f;
}

void Superpixels::reset() {
  have_ground_ = false;
  have_prev_ = false;
  n_prev_ = 0;
}

Eigen::Vector3f Superpixels::ray(float fu, float fv) const {
  const float half = 0.5f * static_cast<float>(size_);
  const float inv_f = static_cast<float>(1.0 / f_low_);
  return {(fu - half) * inv_f, 1.0f, (fv - half) * inv_f};
}

bool Superpixels::project(const Eigen::Vector3f& p, float& fu, float& fv) const {
  if (!(p.y() > 1e-6f)) return false;
  const float half = 0.5f * static_cast<float>(size_);
  const float f = static_cast<float>(f_low_);
  fu = f * p.x() / p.y() + half;
  fv = f * p.z() / p.y() + half;
  const float w = static_cast<float>(size_);
  return fu >= 0.0f && fu < w && fv >= 0.0f && fv < w;
}

bool Superpixels::rejected_point(std::size_t i, Eigen::Vector3f& p) const {
  const float ay = rejected_y_[i];
  if (!(ay > 0.0f)) return false;
  const int W = size_;
  const int u = static_cast<int>(i % static_cast<std::size_t>(W)), v = static_cast<int>(i / static_cast<std::size_t>(W));
  p = ay * ray(static_cast<float>(u) + 0.5f, static_cast<float>(v) + 0.5f);
  return true;
}

// Sec. IV-D1 and IV-D2.
void Superpixels::health_check(const msg::EgocanFloorImage& floor) {
  const int W = size_;
  const float half = 0.5f * static_cast<float>(W);
  const float inv_f = static_cast<float>(1.0 / f_low_);

  // The start floor, a world plane n_w . q = z0 (n_w up), in E: n_E . p = d_E.
  if (cfg_.default_ground && !have_ground_) {
    ground_z_ = world_T_egocan_.translation.z() - static_cast<double>(cfg_.default_ground_depth);
    ground_x_ = world_T_egocan_.translation.x();
    ground_y_ = world_T_egocan_.translation.y();
    ground_radius_ = -1.0f;
    have_ground_ = true;
  }
  // Fill only within the radius: world xy of p is (R p + t).xy.
  const Eigen::Matrix3d Rw = world_T_egocan_.rotation.toRotationMatrix();
  const float r00 = static_cast<float>(Rw(0, 0)), r01 = static_cast<float>(Rw(0, 1)), r02 = static_cast<float>(Rw(0, 2));
  const float r10 = static_cast<float>(Rw(1, 0)), r11 = static_cast<float>(Rw(1, 1)), r12 = static_cast<float>(Rw(1, 2));
  const float cx = static_cast<float>(world_T_egocan_.translation.x() - ground_x_);
  const float cy = static_cast<float>(world_T_egocan_.translation.y() - ground_y_);
  const float radius = ground_radius_ >= 0.0f ? ground_radius_ : cfg_.default_ground_radius;
  const float r2 = radius > 0.0f ? radius * radius : std::numeric_limits<float>::infinity();
  const math::Vec3 n_E = world_T_egocan_.rotation.conjugate() * math::Vec3::UnitZ();
  const float gnx = static_cast<float>(n_E.x()), gny = static_cast<float>(n_E.y()),
              gnz = static_cast<float>(n_E.z());
  const float g_d = static_cast<float>(ground_z_ - world_T_egocan_.translation.z());
  const bool fill = cfg_.default_ground && have_ground_;
  const bool accept_unknown = cfg_.accept_unknown_label;
  const float max_y = cfg_.max_abs_y;
  const float min_up = cfg_.min_normal_up;

  for (int v = 0; v < W; ++v) {
    int lo = W, hi = -1;  // the row's span of non-empty pixels
    const float rz = (static_cast<float>(v) + 0.5f - half) * inv_f;
    for (int u = 0; u < W; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(W) +
                            static_cast<std::size_t>(u);
      const float rx = (static_cast<float>(u) + 0.5f - half) * inv_f;
      const std::uint8_t flags = floor.flags[i];
      FloorPixel s = FloorPixel::kNoPoint;
      rejected_y_[i] = std::numeric_limits<float>::quiet_NaN();
      if ((flags & msg::floor_flags::kValid) != 0) {
        const float ay = floor.abs_y[i];
        const auto& nn = floor.normal[i];
        const float nlen2 = nn[0] * nn[0] + nn[1] * nn[1] + nn[2] * nn[2];
        const auto label = static_cast<msg::Steppability>(floor.label[i]);
        const float inv = 1.0f / std::sqrt(nlen2);
        if (!(ay > 0.0f && ay <= max_y)) {
          ++stats_.rejected_invalid;
        } else if (!(nlen2 > 1e-12f) || !std::isfinite(nlen2) || !(-nn[1] * inv >= min_up)) {
          ++stats_.rejected_normal;
          rejected_y_[i] = ay;
        } else if (label != msg::Steppability::kSteppable &&
                   !(accept_unknown && label == msg::Steppability::kUnknown)) {
          ++stats_.rejected_label;
          rejected_y_[i] = ay;
        } else {
          px_[i] = ay * rx; py_[i] = ay; pz_[i] = ay * rz;
          nx_[i] = nn[0] * inv; ny_[i] = nn[1] * inv; nz_[i] = nn[2] * inv;
          s = FloorPixel::kMeasured;
          ++stats_.measured;
        }
      } else if ((flags & msg::floor_flags::kObserved) != 0) {
        ++stats_.rejected_invalid;  // observed, holds nothing now: stays empty
      } else if (fill) {
        const float denom = gnx * rx + gny + gnz * rz;
        if (denom < -1e-6f) {
          const float t = g_d / denom;
          const float wx = cx + t * (r00 * rx + r01 + r02 * rz);
          const float wy = cy + t * (r10 * rx + r11 + r12 * rz);
          if (t > 0.0f && t <= max_y && wx * wx + wy * wy <= r2) {
            px_[i] = t * rx; py_[i] = t; pz_[i] = t * rz;
            nx_[i] = gnx; ny_[i] = gny; nz_[i] = gnz;
            s = FloorPixel::kDefaultGround;
            ++stats_.default_ground;
          }
        }
      }
      state_[i] = s;
      if (s != FloorPixel::kNoPoint) {
        lo = std::min(lo, u);
        hi = u;
      } else {
        // NaN coordinates: every distance to an empty pixel is NaN, never below the best, so
        // the assignment loop needs no mask (and vectorises).
        constexpr float nan = std::numeric_limits<float>::quiet_NaN();
        px_[i] = py_[i] = pz_[i] = nan;
        nx_[i] = ny_[i] = nz_[i] = nan;
      }
    }
    row_lo_[static_cast<std::size_t>(v)] = static_cast<std::int16_t>(lo);
    row_hi_[static_cast<std::size_t>(v)] = static_cast<std::int16_t>(hi);
  }
}

// Moves a seed at (cu, cv) to the centroid of the valid pixels within +-half of it; its point and
// normal are those of the valid pixel nearest that centroid. False when the window has none.
bool Superpixels::refine_seed(float cu, float cv, SuperpixelCluster& c) const {
  const int W = size_;
  const int half = std::max(1, static_cast<int>(std::lround(step_ / 8.0f)));
  const int u0 = std::max(0, static_cast<int>(std::floor(cu)) - half);
  const int u1 = std::min(W - 1, static_cast<int>(std::floor(cu)) + half);
  const int v0 = std::max(0, static_cast<int>(std::floor(cv)) - half);
  const int v1 = std::min(W - 1, static_cast<int>(std::floor(cv)) + half);
  double su = 0, sv = 0;
  int n = 0;
  for (int v = v0; v <= v1; ++v) {
    for (int u = u0; u <= u1; ++u) {
      const std::size_t i = static_cast<std::size_t>(v * W + u);
      if (state_[i] == FloorPixel::kNoPoint) continue;
      su += u + 0.5;
      sv += v + 0.5;
      ++n;
    }
  }
  if (n == 0) return false;
  const float mu = static_cast<float>(su / n), mv = static_cast<float>(sv / n);
  float best = kInf;
  std::size_t bi = 0;
  for (int v = v0; v <= v1; ++v) {
    for (int u = u0; u <= u1; ++u) {
      const std::size_t i = static_cast<std::size_t>(v * W + u);
      if (state_[i] == FloorPixel::kNoPoint) continue;
      const float du = static_cast<float>(u) + 0.5f - mu, dv = static_cast<float>(v) + 0.5f - mv;
      const float d = du * du + dv * dv;
      if (d < best) {
        best = d;
        bi = i;
      }
    }
  }
  c = SuperpixelCluster{};
  c.u = mu;
  c.v = mv;
  c.p = point(bi);
  c.n = normal(bi);
  return true;
}

void Superpixels::seed_grid_cell(int gx, int gy, int n_grid) {
  if (n_clusters_ >= kMaxClusters) return;
  const float cell = static_cast<float>(size_) / static_cast<float>(n_grid);
  const float cu = (static_cast<float>(gx) + 0.5f) * cell;
  const float cv = (static_cast<float>(gy) + 0.5f) * cell;
  SuperpixelCluster c;
  bool ok = refine_seed(cu, cv, c);
  if (!ok) {
    // Sparse image: the seed fell on empty pixels. Take the valid pixel of the grid cell nearest
    // the seed, so that islands of data (stones) smaller than a cell still get a centre.
    const int W = size_;
    const int u0 = std::max(0, static_cast<int>(std::floor(static_cast<float>(gx) * cell)));
    const int u1 = std::min(W - 1, static_cast<int>(std::ceil(static_cast<float>(gx + 1) * cell)) - 1);
    const int v0 = std::max(0, static_cast<int>(std::floor(static_cast<float>(gy) * cell)));
    const int v1 = std::min(W - 1, static_cast<int>(std::ceil(static_cast<float>(gy + 1) * cell)) - 1);
    float best = kInf;
    int bu = -1, bv = -1;
    for (int v = v0; v <= v1; ++v) {
      for (int u = u0; u <= u1; ++u) {
        if (state_[static_cast<std::size_t>(v * W + u)] == FloorPixel::kNoPoint) continue;
        const float du = static_cast<float>(u) + 0.5f - cu, dv = static_cast<float>(v) + 0.5f - cv;
        const float d = du * du + dv * dv;
        if (d < best) {
          best = d;
          bu = u;
          bv = v;
        }
      }
    }
    if (bu < 0) return;
    ok = refine_seed(static_cast<float>(bu) + 0.5f, static_cast<float>(bv) + 0.5f, c);
    if (!ok) return;
  }
  clusters_[n_clusters_] = c;
  active_[n_clusters_] = 1;
  ++n_clusters_;
}

void Superpixels::seed_warm(const math::Pose& T_move) {
  const int n_grid = std::max(1, static_cast<int>(std::lround(static_cast<float>(size_) / step_)));
  const float cell = static_cast<float>(size_) / static_cast<float>(n_grid);
  const Eigen::Matrix3f R = T_move.rotation.toRotationMatrix().cast<float>();
  const Eigen::Vector3f t = T_move.translation.cast<float>();
  const float min_sep2 = 0.25f * step_ * step_;  // two centres closer than s/2 are one
  // Largest first, at most the grid's count: where motion crowds centres together in the image
  // (ground receding as the camera climbs), the small ones give way.
  std::int32_t* order = offset_.get();
  for (std::size_t j = 0; j < n_prev_; ++j) order[j] = static_cast<std::int32_t>(j);
  std::sort(order, order + n_prev_, [this](std::int32_t a, std::int32_t b) {
    const auto sa = prev_[static_cast<std::size_t>(a)].support, sb = prev_[static_cast<std::size_t>(b)].support;
    return sa > sb || (sa == sb && a < b);
  });
  const std::size_t cap = std::min(kMaxClusters, static_cast<std::size_t>(n_grid) * static_cast<std::size_t>(n_grid));
  std::fill(remap_.get(), remap_.get() + kMaxClusters, -1);
  for (std::size_t jj = 0; jj < n_prev_ && n_clusters_ < cap; ++jj) {
    const SuperpixelCluster& old = prev_[static_cast<std::size_t>(order[jj])];
    SuperpixelCluster c{};
    c.p = R * old.p + t;
    c.n = (R * old.n).normalized();
    if (!project(c.p, c.u, c.v)) continue;
    bool crowded = false;
    for (std::size_t k = 0; k < n_clusters_; ++k) {
      const float du = clusters_[k].u - c.u, dv = clusters_[k].v - c.v;
      if (du * du + dv * dv < min_sep2) {
        crowded = true;
        break;
      }
    }
    if (crowded) continue;
    remap_[static_cast<std::size_t>(prev_src_[static_cast<std::size_t>(order[jj])])] = static_cast<std::int32_t>(n_clusters_);
    clusters_[n_clusters_] = c;
    active_[n_clusters_] = 1;
    ++n_clusters_;
  }
  stats_.warm_seeds = n_clusters_;
  // A grid seed only where no carried centre is within 0.75 s of the cell's centre: a regular
  // layout of spacing s leaves no point farther than s / sqrt(2) from a centre, so the count
  // stays at the grid's instead of creeping up as the centres wander.
  const float gap2 = 0.5625f * step_ * step_;
  const std::size_t warm_count = n_clusters_;
  for (int gy = 0; gy < n_grid; ++gy) {
    for (int gx = 0; gx < n_grid; ++gx) {
      const float cu = (static_cast<float>(gx) + 0.5f) * cell, cv = (static_cast<float>(gy) + 0.5f) * cell;
      bool covered = false;
      for (std::size_t k = 0; k < warm_count && !covered; ++k) {
        const float du = clusters_[k].u - cu, dv = clusters_[k].v - cv;
        covered = du * du + dv * dv < gap2;
      }
      if (!covered) seed_grid_cell(gx, gy, n_grid);
    }
  }
}

namespace {

// The assignment keeps, per pixel, one int32 key: the bits of d_total >= 0 (positive floats order
// like their bit patterns) with the low kLabelBits replaced by the cluster index, so "nearest
// centre" is a plain integer min that vectorises (no conditional stores). The dropped mantissa
// bits are a relative 2^-14 of d_total: ties closer than that go to the lower index. Empty pixels
// carry NaN coordinates; their key (|NaN|'s bits, above +inf's) never wins.
constexpr int kLabelBits = 9;  // >= log2(Superpixels::kMaxClusters)
constexpr std::int32_t kLabelMask = (1 << kLabelBits) - 1;
constexpr std::int32_t kNoKey = std::numeric_limits<std::int32_t>::max();
static_assert((std::size_t{1} << kLabelBits) >= Superpixels::kMaxClusters, "cluster index must fit the key");
constexpr std::int32_t kNoSticky = 0x7FFF;  // sticky label of a pixel no carried cluster held
static_assert(static_cast<std::size_t>(kNoSticky) > Superpixels::kMaxClusters, "no cluster index");
static_assert(Superpixels::kMaxClusters <= 32767, "cluster index must fit the int16 segment labels");

// On x86-64 the row loop also comes as an AVX2 clone, picked at load time where the CPU has it
// (eight pixels a step instead of four). The clones give bit-identical results: ISO C++ mode
// contracts nothing into FMAs, and sqrt is exact in both.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define QUADPIPS_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define QUADPIPS_VECTOR_CLONES
#endif

// Pixels u0..u1 of one row (inlined into the window loop below, in each clone's instruction set).
template <bool kWithPixelTerm, bool kSticky>
[[gnu::always_inline]] inline void assign_row(int u0, int u1, float cu, float dv2, const float* __restrict px,
                                              const float* __restrict py, const float* __restrict pz,
                                              const float* __restrict nx, const float* __restrict ny,
                                              const float* __restrict nz, const std::int32_t* __restrict sticky,
                                              std::int32_t* __restrict key, const float* __restrict k,
                                              std::int32_t lab) {
  const float knx = k[0], kny = k[1], knz = k[2], kpx = k[3], kpy = k[4], kpz = k[5], kd = k[6];
  const float an = k[7], ap = k[8], aw = k[9], ac = k[10], drop = 1.0f - k[11];
  for (int u = u0; u <= u1; ++u) {
    const float d_n = 1.0f - (knx * nx[u] + kny * ny[u] + knz * nz[u]);
    const float d_p = std::fabs(knx * px[u] + kny * py[u] + knz * pz[u] - kd);
    const float ex = kpx - px[u], ey = kpy - py[u], ez = kpz - pz[u];
    float dist = aw * std::sqrt(ex * ex + ey * ey + ez * ez);
    if constexpr (kWithPixelTerm) {
      const float du = static_cast<float>(u) + 0.5f - cu;
      dist += ac * std::sqrt(du * du + dv2);
    }
    // Hysteresis on the spatial terms only: the plane and normal terms still decide between
    // surfaces, the previous cluster wins ties between coplanar neighbours.
    if constexpr (kSticky) {
      // sticky[u] == lab without a comparison (GCC's -O2 does not if-convert one here): both lie
      // in [0, kNoSticky], so x - 1 is negative exactly when x = sticky ^ lab is 0.
      const std::int32_t same = ((sticky[u] ^ lab) - 1) >> 31;  // -1 or 0
      dist *= 1.0f + drop * static_cast<float>(same);
    }
    const float d = an * d_n + ap * d_p + dist;
    const std::int32_t q = (std::bit_cast<std::int32_t>(std::fabs(d)) & ~kLabelMask) | lab;
    key[u] = std::min(key[u], q);
  }
}

// One centre's window: rows v0..v1, columns u0..u1, each row cut to its span of non-empty
// pixels and run in whole steps of 8 pixels, the last one overlapping where the span is not a
// multiple (the min is idempotent), so no scalar tail.
struct Window {
  int u0, u1, v0, v1, W;
  float cu, cv;
};
template <bool kWithPixelTerm, bool kSticky>
QUADPIPS_VECTOR_CLONES void assign_window(const Window& w, const std::int16_t* row_lo, const std::int16_t* row_hi,
                                          const float* px, const float* py, const float* pz, const float* nx,
                                          const float* ny, const float* nz, const std::int32_t* sticky,
                                          std::int32_t* key, const float* k, std::int32_t lab) {
  for (int v = w.v0; v <= w.v1; ++v) {
    const int a = std::max<int>(w.u0, row_lo[v]);
    const int b = std::min<int>(w.u1, row_hi[v]);
    if (a > b) continue;
    const std::size_t row = static_cast<std::size_t>(v) * static_cast<std::size_t>(w.W);
    const float dv = static_cast<float>(v) + 0.5f - w.cv;
    const int len = b - a + 1;
    const int whole = len >= 8 ? a + (len & ~7) - 1 : b;
    assign_row<kWithPixelTerm, kSticky>(a, whole, w.cu, dv * dv, px + row, py + row, pz + row, nx + row, ny + row,
                                        nz + row, sticky + row, key + row, k, lab);
    if (whole < b) {
      assign_row<kWithPixelTerm, kSticky>(b - 7, b, w.cu, dv * dv, px + row, py + row, pz + row, nx + row, ny + row,
                                          nz + row, sticky + row, key + row, k, lab);
    }
  }
}

}  // namespace

// Assignment over the 2s x 2s window of every centre (eq. d_total).
void Superpixels::assign(bool sticky) {
  const int W = size_;
  const std::size_t n = static_cast<std::size_t>(W) * static_cast<std::size_t>(W);
  std::int32_t* key = label_.get();
  std::fill(key, key + n, kNoKey);
  const int S = std::max(1, static_cast<int>(std::lround(step_)));  // the 2s x 2s window
  const float d_c_max = cfg_.d_c_max > 0.0f ? cfg_.d_c_max : std::sqrt(2.0f) * step_;
  float k[12];
  k[7] = cfg_.w_n / cfg_.d_n_max;
  k[8] = cfg_.w_p / cfg_.d_p_max;
  k[9] = cfg_.w_w / cfg_.d_w_max;
  k[10] = cfg_.w_c / d_c_max;
  k[11] = 1.0f - cfg_.warm_hysteresis;
  const bool with_c = k[10] > 0.0f;
  const std::int32_t* st = sticky_.get();
  auto* const pass = with_c ? (sticky ? &assign_window<true, true> : &assign_window<true, false>)
                            : (sticky ? &assign_window<false, true> : &assign_window<false, false>);
  for (std::size_t c = 0; c < n_clusters_; ++c) {
    if (active_[c] == 0) continue;
    const SuperpixelCluster& cl = clusters_[c];
    const int cu = static_cast<int>(std::floor(cl.u)), cv = static_cast<int>(std::floor(cl.v));
    const Window win{std::max(0, cu - S), std::min(W - 1, cu + S), std::max(0, cv - S), std::min(W - 1, cv + S), W,
                     cl.u, cl.v};
    k[0] = cl.n.x(); k[1] = cl.n.y(); k[2] = cl.n.z();
    k[3] = cl.p.x(); k[4] = cl.p.y(); k[5] = cl.p.z();
    k[6] = k[0] * k[3] + k[1] * k[4] + k[2] * k[5];
    pass(win, row_lo_.get(), row_hi_.get(), px_.get(), py_.get(), pz_.get(), nx_.get(), ny_.get(), nz_.get(), st, key, k,
         static_cast<std::int32_t>(c));
  }
  // Keys to labels: a key still unset or carrying |NaN| (an empty pixel) means none.
  constexpr std::int32_t kInfBits = 0x7F800000;
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t q = key[i];
    key[i] = (q & ~kLabelMask) > kInfBits ? -1 : (q & kLabelMask);
  }
}

namespace {

// Calls visit(label, u0, u1) for every run u0..u1-1 of one label >= 0 in a row. Per-cluster
// bookkeeping per run rather than per pixel: neighbouring pixels mostly share a cluster, and a
// counter bumped per pixel would chain every pixel through memory.
template <typename Visit>
void for_each_run(const std::int32_t* row, int W, Visit&& visit) {
  int u = 0;
  while (u < W) {
    const std::int32_t l = row[u];
    int e = u + 1;
    while (e < W && row[e] == l) ++e;
    if (l >= 0) visit(static_cast<std::size_t>(l), u, e);
    u = e;
  }
}

}  // namespace

// RANSAC refit of cluster k's plane from its m points (gx_, gy_, gz_ from offset_[k]).
void Superpixels::fit_plane_ransac(std::size_t k, std::size_t m, std::uint32_t round) {
  SuperpixelCluster& c = clusters_[k];
  const std::size_t off = static_cast<std::size_t>(offset_[k]);
  const float* __restrict X = gx_.get() + off;
  const float* __restrict Y = gy_.get() + off;
  const float* __restrict Z = gz_.get() + off;
  // Everything relative to the cluster's first point.
  const float ox = X[0], oy = Y[0], oz = Z[0];
  PlaneFit best{};
  bool have = false;
  const float tau = cfg_.ransac_inlier;
  if (m >= 3) {
    Rng rng{(static_cast<std::uint64_t>(cfg_.seed) << 32) ^ (static_cast<std::uint64_t>(k) << 8) ^ round};
    // Hypotheses are scored on a fixed-stride subset of at most ransac_eval points, copied
    // contiguous (the scoring loop vectorises).
    const std::size_t eval = cfg_.ransac_eval > 0 ? std::min<std::size_t>(static_cast<std::size_t>(cfg_.ransac_eval), kEvalMax) : kEvalMax;
    const std::size_t stride = std::max<std::size_t>(1, (m + eval - 1) / eval);
    std::size_t ne = 0;
    for (std::size_t j = 0; j < m && ne < kEvalMax; j += stride, ++ne) {
      ex_[ne] = X[j] - ox;
      ey_[ne] = Y[j] - oy;
      ez_[ne] = Z[j] - oz;
    }
    const float* __restrict EX = ex_.data();
    const float* __restrict EY = ey_.data();
    const float* __restrict EZ = ez_.data();
    std::size_t best_count = 0;
    // Adaptive termination (Hartley and Zisserman, alg. 4.5): after a hypothesis with inlier
    // ratio w, N = log(1 - confidence) / log(1 - w^samples) draws suffice.
    const double log_miss = std::log(1.0 - static_cast<double>(cfg_.ransac_confidence));
    double needed = static_cast<double>(cfg_.ransac_iterations);
    for (int it = 0; it < cfg_.ransac_iterations && static_cast<double>(it) < needed; ++it) {
      FloatPlaneSums acc;
      for (int s = 0; s < cfg_.ransac_samples; ++s) {
        const std::size_t j = rng.below(m);
        acc.add(X[j] - ox, Y[j] - oy, Z[j] - oz);
      }
      PlaneFit h;
      if (!acc.solve(h)) continue;
      const auto a = static_cast<float>(h.a), b = static_cast<float>(h.b), cc = static_cast<float>(h.c);
      int count = 0;
      for (std::size_t j = 0; j < ne; ++j) count += std::fabs(EY[j] - (a * EX[j] + b + cc * EZ[j])) < tau ? 1 : 0;
      if (!have || static_cast<std::size_t>(count) > best_count) {
        best = h;
        best_count = static_cast<std::size_t>(count);
        have = true;
        if (cfg_.ransac_confidence > 0.0f) {
          const double w = static_cast<double>(best_count) / static_cast<double>(ne);
          const double all_in = std::pow(w, cfg_.ransac_samples);
          needed = all_in >= 1.0 ? 0.0 : (all_in <= 0.0 ? needed : log_miss / std::log(1.0 - all_in));
        }
      }
    }
    FloatPlaneSums acc;
    if (have) {
      // Refit on every inlier of the best hypothesis.
      const auto a = static_cast<float>(best.a), b = static_cast<float>(best.b), cc = static_cast<float>(best.c);
      // Four interleaved partial sums per moment (lane l takes points j = l mod 4), v4f; the
      // lanes are added in a fixed order, so the result is the same on every run.
      const float tau2 = tau * tau;
      const v4f one = v4f{} + 1.0f;
      v4f s0{}, s1{}, s2{}, s3{}, s4{}, s5{}, s6{}, s7{}, s8{};
      std::size_t j = 0;
      for (; j + 4 <= m; j += 4) {
        v4f x, y, z;
        std::memcpy(&x, X + j, sizeof x);
        std::memcpy(&y, Y + j, sizeof y);
        std::memcpy(&z, Z + j, sizeof z);
        x -= ox;
        y -= oy;
        z -= oz;
        const v4f r = y - (a * x + b + cc * z);
        const v4f w = r * r < tau2 ? one : v4f{};
        const v4f wx = w * x, wz = w * z;
        s0 += w;
        s1 += wx; s2 += w * y; s3 += wz;
        s4 += wx * x; s5 += wx * z; s6 += wz * z;
        s7 += wx * y; s8 += wz * y;
      }
      for (int l = 0; l < 4; ++l) {
        acc.n += s0[l];
        acc.sx += s1[l]; acc.sy += s2[l]; acc.sz += s3[l];
        acc.sxx += s4[l]; acc.sxz += s5[l]; acc.szz += s6[l];
        acc.sxy += s7[l]; acc.szy += s8[l];
      }
      for (; j < m; ++j) {
        const float x = X[j] - ox, y = Y[j] - oy, z = Z[j] - oz;
        const float r = y - (a * x + b + cc * z);
        if (r * r < tau2) acc.add(x, y, z);
      }
      PlaneFit refit;
      if (acc.solve(refit)) best = refit;
    } else {
      for (std::size_t j = 0; j < m; ++j) acc.add(X[j] - ox, Y[j] - oy, Z[j] - oz);
      have = acc.solve(best);
    }
  }
  if (have) {
    // Back from reference coordinates: y - oy = a (x - ox) + b + c (z - oz).
    const auto dx = static_cast<double>(ox), dy = static_cast<double>(oy), dz = static_cast<double>(oz);
    best.b += dy - best.a * dx - best.c * dz;
    best.mx += dx;
    best.my += dy;
    best.mz += dz;
    plane_to_cluster(best, c);
  } else if (m > 0) {
    // Too few or collinear points: the mean point; the normal stays.
    Eigen::Vector3f sp = Eigen::Vector3f::Zero();
    for (std::size_t j = 0; j < m; ++j) sp += Eigen::Vector3f(X[j], Y[j], Z[j]);
    c.p = sp / static_cast<float>(m);
  }
}

// Centroid update and plane refit of every cluster from the last assignment.
void Superpixels::update_clusters(std::uint32_t round) {
  const int W = size_;
  const std::size_t K = n_clusters_;
  // One scan of the label image (each row's span of non-empty pixels) into row runs, with the
  // pixel counts and sums per cluster; then offsets, and the points gathered by cluster from the
  // runs.
  std::fill(offset_.get(), offset_.get() + K + 1, 0);
  for (std::size_t k = 0; k < K; ++k) acc_[k] = Acc{};
  std::size_t n_runs = 0;
  for (int v = 0; v < W; ++v) {
    const int lo = row_lo_[static_cast<std::size_t>(v)], hi = row_hi_[static_cast<std::size_t>(v)];
    if (lo > hi) continue;
    const std::size_t row = static_cast<std::size_t>(v) * static_cast<std::size_t>(W);
    for_each_run(label_.get() + row + static_cast<std::size_t>(lo), hi - lo + 1, [&](std::size_t L, int a, int b) {
      const int u0 = lo + a, u1 = lo + b;
      const auto len = static_cast<std::size_t>(u1 - u0);
      offset_[L + 1] += u1 - u0;
      // Sum of u over the run and of v: closed forms.
      acc_[L].su += 0.5 * static_cast<double>(u0 + u1 - 1) * static_cast<double>(len);
      acc_[L].sv += static_cast<double>(v) * static_cast<double>(len);
      Run& r = runs_[n_runs++];
      r.v = static_cast<std::int16_t>(v);
      r.u0 = static_cast<std::int16_t>(u0);
      r.u1 = static_cast<std::int16_t>(u1);
      r.label = static_cast<std::int16_t>(L);
    });
  }
  for (std::size_t k = 0; k < K; ++k) offset_[k + 1] += offset_[k];
  std::int32_t* cursor = stack_.get();
  for (std::size_t k = 0; k < K; ++k) cursor[k] = offset_[k];
  for (std::size_t q = 0; q < n_runs; ++q) {
    const Run& r = runs_[q];
    const auto L = static_cast<std::size_t>(r.label);
    const auto len = static_cast<std::size_t>(r.u1 - r.u0);
    const auto slot = static_cast<std::size_t>(cursor[L]);
    cursor[L] += r.u1 - r.u0;
    const std::size_t i0 = static_cast<std::size_t>(r.v) * static_cast<std::size_t>(W) + static_cast<std::size_t>(r.u0);
    std::copy(px_.get() + i0, px_.get() + i0 + len, gx_.get() + slot);
    std::copy(py_.get() + i0, py_.get() + i0 + len, gy_.get() + slot);
    std::copy(pz_.get() + i0, pz_.get() + i0 + len, gz_.get() + slot);
  }
  for (std::size_t k = 0; k < K; ++k) {
    SuperpixelCluster& c = clusters_[k];
    const auto m = static_cast<std::size_t>(offset_[k + 1] - offset_[k]);
    if (m == 0) {
      active_[k] = 0;
      c.support = 0;
      continue;
    }
    const double dm = static_cast<double>(m);
    c.u = static_cast<float>(acc_[k].su / dm) + 0.5f;
    c.v = static_cast<float>(acc_[k].sv / dm) + 0.5f;
    c.support = static_cast<std::uint32_t>(m);
    c.cluster = static_cast<std::int32_t>(k);
    fit_plane_ransac(k, m, round);
  }
}

// Segments: inliers of each cluster's plane, split into 4-connected pieces. Connected-component
// labelling over row runs (union-find on runs that touch across rows with the same cluster):
// sequential passes, no per-pixel queue.
void Superpixels::extract_segments() {
  const int W = size_;
  const std::size_t n = static_cast<std::size_t>(W) * static_cast<std::size_t>(W);
  const float cos_tol = std::cos(cfg_.region_normal_deg * kDegToRad);
  const float tol = cfg_.region_inlier;
  // Candidates: seg_label_ holds the cluster of every inlier pixel, -1 elsewhere.
  std::size_t assigned = 0;
  for (std::size_t k = 0; k < n_clusters_; ++k) {
    const SuperpixelCluster& c = clusters_[k];
    plane_[4 * k] = c.n.x();
    plane_[4 * k + 1] = c.n.y();
    plane_[4 * k + 2] = c.n.z();
    plane_[4 * k + 3] = c.n.dot(c.p);
  }
  std::fill(seg_label_.get(), seg_label_.get() + n, static_cast<std::int16_t>(-1));
  for (int v = 0; v < W; ++v) {
    const std::size_t row = static_cast<std::size_t>(v) * static_cast<std::size_t>(W);
    const int lo = row_lo_[static_cast<std::size_t>(v)], hi = row_hi_[static_cast<std::size_t>(v)];
    if (lo > hi) continue;
    for (std::size_t i = row + static_cast<std::size_t>(lo); i <= row + static_cast<std::size_t>(hi); ++i) {
      const std::int32_t k = label_[i];
      if (k < 0) continue;
      ++assigned;
      const float* pl = plane_.get() + 4 * static_cast<std::size_t>(k);
      const float d = pl[0] * px_[i] + pl[1] * py_[i] + pl[2] * pz_[i] - pl[3];
      const float cosang = pl[0] * nx_[i] + pl[1] * ny_[i] + pl[2] * nz_[i];
      if (std::fabs(d) <= tol && cosang >= cos_tol) seg_label_[i] = static_cast<std::int16_t>(k);
    }
  }
  // Runs and their unions.
  std::size_t n_runs = 0;
  std::size_t prev_begin = 0, prev_end = 0;
  auto find = [this](std::int32_t a) {
    while (runs_[static_cast<std::size_t>(a)].parent != a) {
      Run& r = runs_[static_cast<std::size_t>(a)];
      r.parent = runs_[static_cast<std::size_t>(r.parent)].parent;  // path halving
      a = r.parent;
    }
    return a;
  };
  for (int v = 0; v < W; ++v) {
    const std::int16_t* row = seg_label_.get() + static_cast<std::size_t>(v) * static_cast<std::size_t>(W);
    const std::size_t begin = n_runs;
    std::size_t q = prev_begin;  // sweep over the previous row's runs
    int u = 0;
    while (u < W) {
      const std::int16_t l = row[u];
      int e = u + 1;
      while (e < W && row[e] == l) ++e;
      if (l >= 0) {
        Run& r = runs_[n_runs];
        r.v = static_cast<std::int16_t>(v);
        r.u0 = static_cast<std::int16_t>(u);
        r.u1 = static_cast<std::int16_t>(e);
        r.label = l;
        r.parent = static_cast<std::int32_t>(n_runs);
        while (q < prev_end && runs_[q].u1 <= u) ++q;
        for (std::size_t t = q; t < prev_end && runs_[t].u0 < e; ++t) {
          if (runs_[t].label != l) continue;
          const std::int32_t a = find(static_cast<std::int32_t>(n_runs)), b = find(static_cast<std::int32_t>(t));
          if (a != b) runs_[static_cast<std::size_t>(std::max(a, b))].parent = std::min(a, b);  // the older root
        }
        ++n_runs;
      }
      u = e;
    }
    prev_begin = begin;
    prev_end = n_runs;
  }
  // Component sizes at the roots (a root is its component's first run in raster order).
  for (std::size_t r = 0; r < n_runs; ++r) {
    runs_[r].parent = find(static_cast<std::int32_t>(r));
    runs_[r].size = 0;
    runs_[r].segment = -1;
  }
  for (std::size_t r = 0; r < n_runs; ++r) runs_[static_cast<std::size_t>(runs_[r].parent)].size += runs_[r].u1 - runs_[r].u0;
  n_segments_ = 0;
  for (std::size_t r = 0; r < n_runs; ++r) {
    Run& root = runs_[r];
    if (root.parent != static_cast<std::int32_t>(r) || root.size < cfg_.min_support || n_segments_ >= kMaxSegments) continue;
    root.segment = static_cast<std::int32_t>(n_segments_);
    SuperpixelCluster& g = segments_[n_segments_];
    g = SuperpixelCluster{};
    g.cluster = root.label;
    g.u_min = g.v_min = std::numeric_limits<std::int16_t>::max();
    g.u_max = g.v_max = -1;
    seg_acc_[n_segments_] = SegAcc{};
    ++n_segments_;
  }
  // Pixels: segment labels and sums.
  std::size_t kept = 0;
  for (std::size_t r = 0; r < n_runs; ++r) {
    const Run& run = runs_[r];
    const std::int32_t sid = runs_[static_cast<std::size_t>(run.parent)].segment;
    const std::size_t i0 = static_cast<std::size_t>(run.v) * static_cast<std::size_t>(W) + static_cast<std::size_t>(run.u0);
    const auto len = static_cast<std::size_t>(run.u1 - run.u0);
    std::fill(seg_label_.get() + i0, seg_label_.get() + i0 + len, static_cast<std::int16_t>(sid));
    if (sid < 0) continue;
    kept += len;
    SuperpixelCluster& g = segments_[static_cast<std::size_t>(sid)];
    SegAcc& a = seg_acc_[static_cast<std::size_t>(sid)];
    g.u_min = std::min(g.u_min, run.u0);
    g.u_max = std::max(g.u_max, static_cast<std::int16_t>(run.u1 - 1));
    g.v_min = std::min(g.v_min, run.v);
    g.v_max = std::max(g.v_max, run.v);
    a.su += 0.5 * static_cast<double>(run.u0 + run.u1 - 1) * static_cast<double>(len);
    a.sv += static_cast<double>(run.v) * static_cast<double>(len);
    if (a.n == 0) {
      a.ox = px_[i0];
      a.oy = py_[i0];
      a.oz = pz_[i0];
    }
    // The run's plane sums in four interleaved lanes (as in the RANSAC refit), then added.
    FloatPlaneSums& ps = a.sums;
    v4f s1{}, s2{}, s3{}, s4{}, s5{}, s6{}, s7{}, s8{};
    std::size_t i = i0;
    for (; i + 4 <= i0 + len; i += 4) {
      v4f x, y, z;
      std::memcpy(&x, px_.get() + i, sizeof x);
      std::memcpy(&y, py_.get() + i, sizeof y);
      std::memcpy(&z, pz_.get() + i, sizeof z);
      x -= a.ox;
      y -= a.oy;
      z -= a.oz;
      s1 += x; s2 += y; s3 += z;
      s4 += x * x; s5 += x * z; s6 += z * z;
      s7 += x * y; s8 += z * y;
    }
    for (int l = 0; l < 4; ++l) {
      ps.sx += s1[l]; ps.sy += s2[l]; ps.sz += s3[l];
      ps.sxx += s4[l]; ps.sxz += s5[l]; ps.szz += s6[l];
      ps.sxy += s7[l]; ps.szy += s8[l];
    }
    ps.n += static_cast<float>(i - i0);
    for (; i < i0 + len; ++i) ps.add(px_[i] - a.ox, py_[i] - a.oy, pz_[i] - a.oz);
    for (std::size_t t = i0; t < i0 + len; ++t) g.measured += state_[t] == FloorPixel::kMeasured ? 1u : 0u;
    a.n += len;
  }
  // Least-squares plane of every segment.
  for (std::size_t k = 0; k < n_segments_; ++k) {
    SuperpixelCluster& g = segments_[k];
    const SegAcc& a = seg_acc_[k];
    PlaneFit fit;
    if (a.sums.solve(fit)) {
      const auto dx = static_cast<double>(a.ox), dy = static_cast<double>(a.oy), dz = static_cast<double>(a.oz);
      fit.b += dy - fit.a * dx - fit.c * dz;
      fit.mx += dx;
      fit.my += dy;
      fit.mz += dz;
      plane_to_cluster(fit, g);
    } else {
      g.n = clusters_[static_cast<std::size_t>(g.cluster)].n;
      g.p = clusters_[static_cast<std::size_t>(g.cluster)].p;
    }
    const double m = static_cast<double>(a.n);
    g.u = static_cast<float>(a.su / m) + 0.5f;
    g.v = static_cast<float>(a.sv / m) + 0.5f;
    g.support = static_cast<std::uint32_t>(a.n);
  }
  stats_.segments = n_segments_;
  stats_.dropped_pixels = assigned - kept;
}

// Per pixel, the carried cluster that held its point in the previous update: the point moved
// back by T_move^-1 (previous E <- this E) and projected into the previous image.
void Superpixels::sticky_labels(const math::Pose& T_move) {
  const int W = size_, Wp = prev_size_;
  const std::size_t n = static_cast<std::size_t>(W) * static_cast<std::size_t>(W);
  const Eigen::Matrix3f Rt = T_move.rotation.toRotationMatrix().cast<float>().transpose();
  const Eigen::Vector3f t = T_move.translation.cast<float>();
  const float fp = static_cast<float>(prev_f_low_), half = 0.5f * static_cast<float>(Wp), wp = static_cast<float>(Wp);
  for (std::size_t i = 0; i < n; ++i) {
    std::int32_t s = kNoSticky;
    if (state_[i] != FloorPixel::kNoPoint) {
      const Eigen::Vector3f q = Rt * (Eigen::Vector3f(px_[i], py_[i], pz_[i]) - t);
      if (q.y() > 1e-6f) {
        const float fu = fp * q.x() / q.y() + half, fv = fp * q.z() / q.y() + half;
        if (fu >= 0.0f && fu < wp && fv >= 0.0f && fv < wp) {
          const std::size_t j = static_cast<std::size_t>(static_cast<int>(fv)) * static_cast<std::size_t>(Wp) +
                                static_cast<std::size_t>(static_cast<int>(fu));
          const std::int32_t l = prev_label_[j];
          s = l >= 0 ? remap_[static_cast<std::size_t>(l)] : -1;
          if (s < 0) s = kNoSticky;
        }
      }
    }
    sticky_[i] = s;
  }
}

void Superpixels::update(const msg::EgocanFloorImage& floor) {
  stats_ = Stats{};
  size_ = std::clamp(floor.size, 0, msg::kFloorMaxSize);
  f_low_ = floor.f_low > 0.0 ? floor.f_low : 1.0;
  t_sample_ = floor.t_sample;
  world_T_egocan_ = msg::to_pose(floor.world_T_egocan);
  n_clusters_ = 0;
  n_segments_ = 0;
  if (size_ == 0) {
    have_prev_ = false;
    return;
  }
  const double n_low = static_cast<double>(size_) * static_cast<double>(size_);
  step_ = static_cast<float>(std::sqrt(n_low / static_cast<double>(cfg_.k_des)));

  health_check(floor);

  const bool warm = cfg_.warm_start && have_prev_;
  const bool sticky = warm && cfg_.warm_hysteresis > 0.0f;
  if (warm) {
    const math::Pose T_move = world_T_egocan_.inverse() * prev_world_T_egocan_;
    seed_warm(T_move);
    if (sticky) sticky_labels(T_move);
  } else {
    const int n_grid = std::max(1, static_cast<int>(std::lround(static_cast<float>(size_) / step_)));
    for (int gy = 0; gy < n_grid; ++gy) {
      for (int gx = 0; gx < n_grid; ++gx) seed_grid_cell(gx, gy, n_grid);
    }
  }
  stats_.seeds = n_clusters_;

  const int rounds = warm ? cfg_.warm_n_iter : cfg_.n_iter;
  for (int r = 0; r < rounds; ++r) {
    assign(sticky);
    update_clusters(static_cast<std::uint32_t>(r));
  }
  extract_segments();

  // Keep the active clusters for the next update's warm start.
  n_prev_ = 0;
  for (std::size_t k = 0; k < n_clusters_; ++k) {
    if (active_[k] != 0) {
      prev_src_[n_prev_] = static_cast<std::int32_t>(k);
      prev_[n_prev_++] = clusters_[k];
    }
  }
  if (cfg_.warm_start && cfg_.warm_hysteresis > 0.0f) {
    std::copy(label_.get(), label_.get() + static_cast<std::size_t>(size_) * static_cast<std::size_t>(size_), prev_label_.get());
  }
  prev_size_ = size_;
  prev_f_low_ = f_low_;
  prev_world_T_egocan_ = world_T_egocan_;
  have_prev_ = true;
}

}  // namespace quadpips::perception
