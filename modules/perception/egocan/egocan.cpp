// Legged egocan: insert, propagate, publish (see egocan.hpp for the geometry and the choices).
#include "perception/egocan/egocan.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace quadpips::perception {

namespace {

constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();
constexpr float kPif = static_cast<float>(M_PI);
constexpr float kHalfPif = static_cast<float>(M_PI / 2.0);

// atan2 by a degree-11 odd polynomial on [0, 1] (max error about 1e-7 rad, against a cylinder
// pixel of 2 pi / w_cyl = 0.025 rad): std::atan2 would cost more than the rest of the insert.
inline float fast_atan2(float y, float x) {
  const float ax = std::fabs(x), ay = std::fabs(y);
  const float mx = std::max(ax, ay), mn = std::min(ax, ay);
  const float a = mx > 0.0f ? mn / mx : 0.0f;
  const float s = a * a;
  float r = ((((-0.01172120f * s + 0.05265332f) * s - 0.11643287f) * s + 0.19354346f) * s -
             0.33262347f) * s + 0.99997726f;
  r *= a;
  r = ay > ax ? kHalfPif - r : r;  // selects, not branches: the insert loop vectorises
  r = x < 0.0f ? kPif - r : r;
  return y < 0.0f ? -r : r;
}

struct Mat3f {
  float m[9];
  static Mat3f from(const math::Quat& q) {
    const math::Mat3 R = q.toRotationMatrix();
    Mat3f o{};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) o.m[3 * r + c] = static_cast<float>(R(r, c));
    return o;
  }
  std::array<float, 3> operator*(const std::array<float, 3>& v) const {
    return {m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
            m[6] * v[0] + m[7] * v[1] + m[8] * v[2]};
  }
};

struct Vec3fA {
  std::array<float, 3> v;
  static Vec3fA from(const math::Vec3& t) {
    return {{static_cast<float>(t.x()), static_cast<float>(t.y()), static_cast<float>(t.z())}};
  }
};

inline std::array<float, 3> add(const std::array<float, 3>& a, const std::array<float, 3>& b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}

}  // namespace

// ------------------------------------------------------------------------------------------ Impl

struct LeggedEgocan::Impl {
  struct Bin {
    Surface surface = Surface::kCylinder;
    int u = 0, v = 0;
    float fu = 0, fv = 0, key = 0;
    std::size_t idx = 0;  // into the joint arrays
  };

  EgocanConfig cfg;
  int wc = 0, hc = 0, s = 0;
  std::size_t n_cyl = 0, n_cap = 0, n_all = 0, base_low = 0, base_up = 0;
  float f_cyl = 0, u0c = 0, f_v = 0, v0c = 0, tan_half = 0, tan2_half = 0, f_low = 0, c_low = 0;
  bool legacy = false, splat = false;

  std::vector<float> key[2];
  std::vector<EgocanPixel> px[2];
  // kSplat: a cap pixel's second point of the same surface (index = pixel index - n_cyl).
  std::vector<float> spill_key[2];
  std::vector<EgocanPixel> spill_px[2];
  std::vector<std::uint32_t> spill_list[2];  // entries ever set since the buffer was cleared
  std::size_t spill_n[2] = {0, 0};
  std::vector<std::uint8_t> observed[2];
  std::vector<std::uint32_t> stamp;
  std::vector<std::uint32_t> source;  // insert: the depth pixel (v << 16 | u) that won a pixel
  std::vector<float> prior_key;       // insert: a won pixel's key before this frame (kEmpty: none)
  std::vector<EgocanPixel> losers;
  std::vector<float> cyl_cos, cyl_sin, cyl_t, cap_a;  // pixel-centre tables
  std::vector<float> cam_x, cam_y;                     // (u - cx) / fx, (v - cy) / fy
  std::vector<std::size_t> lab_u, lab_v;
  std::vector<std::int32_t> row_idx;  // insert: a row's target pixels (-1: none)
  std::vector<float> row_key;
  int cur = 0;
  int spill_dst = 0;                // the spill buffer place() writes
  int obs_cur = 0;                  // observed[] double buffer, warped lazily
  math::Pose obs_pending{};         // E_now_T_E_obs: motion since the mask was last warped
  bool obs_stale = false;

  math::Pose world_T_E{};
  bool init = false;
  TimeNs t = 0;
  std::uint32_t insert_id = 0;
  float ref_depth = 0.34f;
  Stats stats{};

  explicit Impl(const EgocanConfig& c) : cfg(c) {
    wc = std::max(cfg.cylinder_width, 1);
    hc = std::max(cfg.cylinder_height, 1);
    s = std::clamp(cfg.cap_size, 1, msg::kFloorMaxSize);
    n_cyl = static_cast<std::size_t>(wc) * static_cast<std::size_t>(hc);
    n_cap = static_cast<std::size_t>(s) * static_cast<std::size_t>(s);
    base_low = n_cyl;
    base_up = n_cyl + n_cap;
    n_all = n_cyl + 2 * n_cap;
    f_cyl = static_cast<float>(wc / (2.0 * M_PI));
    u0c = 0.5f * static_cast<float>(wc);
    tan_half = static_cast<float>(std::tan(0.5 * cfg.v_fov));
    tan2_half = tan_half * tan_half;
    f_v = 0.5f * static_cast<float>(hc) / tan_half;
    v0c = 0.5f * static_cast<float>(hc);
    f_low = static_cast<float>(cfg.resolved_f_low());
    c_low = 0.5f * static_cast<float>(s);
    legacy = cfg.attrition_fix == AttritionFix::kOff;
    splat = cfg.attrition_fix == AttritionFix::kSplat;
    ref_depth = cfg.reference_floor_depth;
    for (int k = 0; k < 2; ++k) {
      key[k].assign(n_all, kEmpty);
      px[k].assign(n_all, EgocanPixel{{0, 0, 0}, {kNaNf, kNaNf, kNaNf}, 0});
      observed[k].assign(n_cap, 0);
      spill_key[k].assign(2 * n_cap, kEmpty);
      spill_px[k].assign(2 * n_cap, EgocanPixel{{0, 0, 0}, {kNaNf, kNaNf, kNaNf}, 0});
      spill_list[k].assign(2 * n_cap, 0u);
    }
    stamp.assign(n_all, 0);
    source.assign(n_all, 0);
    prior_key.assign(n_all, kEmpty);
    losers.assign(n_all / 2, EgocanPixel{});
    cyl_cos.resize(static_cast<std::size_t>(wc));
    cyl_sin.resize(static_cast<std::size_t>(wc));
    for (int u = 0; u < wc; ++u) {
      const double th = (u + 0.5 - static_cast<double>(u0c)) / static_cast<double>(f_cyl);
      cyl_cos[static_cast<std::size_t>(u)] = static_cast<float>(std::cos(th));
      cyl_sin[static_cast<std::size_t>(u)] = static_cast<float>(std::sin(th));
    }
    cyl_t.resize(static_cast<std::size_t>(hc));
    for (int v = 0; v < hc; ++v) cyl_t[static_cast<std::size_t>(v)] = (static_cast<float>(v) + 0.5f - v0c) / f_v;
    cap_a.resize(static_cast<std::size_t>(s));
    for (int u = 0; u < s; ++u) cap_a[static_cast<std::size_t>(u)] = (static_cast<float>(u) + 0.5f - c_low) / f_low;
    cam_x.resize(static_cast<std::size_t>(msg::kDepthMaxWidth));
    cam_y.resize(static_cast<std::size_t>(msg::kDepthMaxHeight));
    lab_u.resize(static_cast<std::size_t>(msg::kDepthMaxWidth));
    lab_v.resize(static_cast<std::size_t>(msg::kDepthMaxHeight));
    row_idx.resize(static_cast<std::size_t>(std::max(msg::kDepthMaxWidth, s)));
    row_key.resize(static_cast<std::size_t>(msg::kDepthMaxWidth));
  }

  // Which pixel a point of E falls on, and its key. False when it falls on no image.
  [[gnu::always_inline]] bool bin(const std::array<float, 3>& p, Bin& b) const {
    const float x = p[0], y = p[1], z = p[2];
    const float h2 = x * x + z * z;
    if (y * y <= tan2_half * h2) {  // |y| <= tan(v_fov/2) rho, without a square root for the caps
      const float rho = std::sqrt(h2);
      if (!(rho > 1e-4f)) return false;
      float fu = f_cyl * fast_atan2(z, x) + u0c;  // [0, wc]
      if (fu < 0.0f) fu += static_cast<float>(wc);
      const float fv = f_v * (y / rho) + v0c;     // [0, hc]
      int iu = static_cast<int>(fu);
      if (iu >= wc) iu -= wc;
      const int iv = std::clamp(static_cast<int>(fv), 0, hc - 1);
      b.surface = Surface::kCylinder;
      b.u = iu;
      b.v = iv;
      b.fu = fu;
      b.fv = fv;
      b.key = rho;
      b.idx = static_cast<std::size_t>(iv) * static_cast<std::size_t>(wc) + static_cast<std::size_t>(iu);
      return true;
    }
    const bool low = y > 0.0f;  // NaN: false, and the upper-cap bounds test below fails
    if (!low && !cfg.upper_cap) return false;
    const float ay = low ? y : -y;
    const float inv = f_low / ay;
    const float fu = x * inv + c_low, fv = z * inv + c_low;
    const float sf = static_cast<float>(s);
    if (!(fu >= 0.0f && fu < sf && fv >= 0.0f && fv < sf)) return false;
    b.surface = low ? Surface::kLowerCap : Surface::kUpperCap;
    b.u = static_cast<int>(fu);
    b.v = static_cast<int>(fv);
    b.fu = fu;
    b.fv = fv;
    b.key = ay;
    b.idx = (low ? base_low : base_up) + static_cast<std::size_t>(b.v) * static_cast<std::size_t>(s) +
            static_cast<std::size_t>(b.u);
    return true;
  }

  // The paper's image keeps only the depth of a pixel: its point is re-derived at the pixel centre.
  [[gnu::always_inline]] std::array<float, 3> snap(const Bin& b) const {
    const float k = b.key;
    switch (b.surface) {
      case Surface::kCylinder:
        return {k * cyl_cos[static_cast<std::size_t>(b.u)], k * cyl_t[static_cast<std::size_t>(b.v)],
                k * cyl_sin[static_cast<std::size_t>(b.u)]};
      case Surface::kLowerCap:
        return {k * cap_a[static_cast<std::size_t>(b.u)], k, k * cap_a[static_cast<std::size_t>(b.v)]};
      case Surface::kUpperCap:
      default:
        return {k * cap_a[static_cast<std::size_t>(b.u)], -k, k * cap_a[static_cast<std::size_t>(b.v)]};
    }
  }

  [[gnu::always_inline]] void write(float* K, EgocanPixel* P, const Bin& b, const std::array<float, 3>& p,
             const std::array<float, 3>& n, std::uint8_t label, bool at_centre) const {
    K[b.idx] = b.key;
    EgocanPixel& q = P[b.idx];
    q.p = at_centre ? snap(b) : p;
    q.n = n;
    q.label = label;
  }

  void clear() {
    for (int k = 0; k < 2; ++k) {
      std::fill(key[k].begin(), key[k].end(), kEmpty);
      std::fill(spill_key[k].begin(), spill_key[k].end(), kEmpty);
      spill_n[k] = 0;
      std::fill(observed[k].begin(), observed[k].end(), std::uint8_t{0});
    }
    std::fill(stamp.begin(), stamp.end(), 0u);
    insert_id = 0;
    cur = 0;
    obs_cur = 0;
    obs_pending = math::Pose::identity();
    obs_stale = false;
    ref_depth = cfg.reference_floor_depth;
  }

  // Moves the n points of (K, P) (empty where K is kEmpty) into the destination images.
  void move_points(const float* K, const EgocanPixel* P, std::size_t n, const Mat3f& R,
                   const std::array<float, 3>& tv, float* Kd, EgocanPixel* Pd, float* Ksd, std::size_t& n_losers) {
    for (std::size_t i = 0; i < n; ++i) {
      if (!(K[i] < kEmpty)) continue;
      const EgocanPixel& a = P[i];
      const std::array<float, 3> p = add(R * a.p, tv);
      Bin b;
      if (!bin(p, b)) {
        ++stats.left_images;
        continue;
      }
      place(Kd, Pd, Ksd, n_losers, b, p, R * a.n, a.label);
    }
  }

  // Keeps q as the second point of cap pixel sj when it is nearer than the one there.
  [[gnu::always_inline]] void spill(float* Ksp, EgocanPixel* Psp, std::size_t sj, float k,
                                    const EgocanPixel& q) {
    if (k < Ksp[sj]) {
      stats.collided += Ksp[sj] < kEmpty ? 1u : 0u;
      if (Ksp[sj] == kEmpty) spill_list[spill_dst][spill_n[spill_dst]++] = static_cast<std::uint32_t>(sj);
      Ksp[sj] = k;
      Psp[sj] = q;
      ++stats.splatted;
    } else {
      ++stats.collided;
    }
  }

  // Places a moved point. A collision keeps the nearer point; under kSplat, when both lie on one
  // surface, the other is queued for a free neighbour (splat_losers; on a cap, failing that, the
  // pixel's second point). A nearer point of another surface occludes both of a cap pixel's.
  [[gnu::always_inline]] void place(float* K, EgocanPixel* P, float* Ksp,
                                    std::size_t& n_losers, const Bin& b, const std::array<float, 3>& p,
                                    const std::array<float, 3>& n, std::uint8_t label) {
    const float kd = K[b.idx];
    if (kd == kEmpty) {
      write(K, P, b, p, n, label, legacy);
      ++stats.moved;
      return;
    }
    const bool cap = b.surface != Surface::kCylinder;
    const bool same = splat && std::fabs(b.key - kd) <= cfg.same_surface * kd;
    const std::size_t sj = b.idx - n_cyl;  // meaningful for caps only
    if (b.key < kd) {
      if (same && n_losers < losers.size()) {
        losers[n_losers++] = P[b.idx];
      } else {
        ++stats.collided;
        if (cap && splat) Ksp[sj] = kEmpty;
      }
      write(K, P, b, p, n, label, legacy);
      ++stats.moved;
    } else if (same && n_losers < losers.size()) {
      losers[n_losers++] = EgocanPixel{p, n, label};
    } else {
      ++stats.collided;
    }
  }

  // "Observed" of the floor, warped backward (hole-free) by the motion since its last warp: each
  // empty pixel looks up the source pixel its ray meets at the reference floor depth; a pixel
  // holding a point is observed.
  void warp_observed() {
    if (!obs_stale) return;
    obs_stale = false;
    Impl& m = *this;
    const float* Kd = m.key[m.cur].data();
    const int src = m.obs_cur, dst = 1 - m.obs_cur;
    const math::Pose inv = m.obs_pending.inverse();
    m.obs_pending = math::Pose::identity();
    m.obs_cur = dst;
    const Mat3f Ri = Mat3f::from(inv.rotation);
    const Vec3fA ti = Vec3fA::from(inv.translation);
    const std::uint8_t* Os = m.observed[src].data();
    std::uint8_t* Od = m.observed[dst].data();
    const float sf = static_cast<float>(m.s), s_hi = sf - 1.0f, d = m.ref_depth, fl = m.f_low, cl = m.c_low;
    const std::int32_t S_i = m.s;
    std::int32_t* J = m.row_idx.data();
    const float* ca = m.cap_a.data();
    const float* Kl = Kd + m.base_low;
    for (int v = 0; v < S_i; ++v) {
      const float av = ca[v] * d;
      const float r0 = Ri.m[1] * d + Ri.m[2] * av + ti.v[0];
      const float r1 = Ri.m[4] * d + Ri.m[5] * av + ti.v[1];
      const float r2 = Ri.m[7] * d + Ri.m[8] * av + ti.v[2];
      for (int u = 0; u < S_i; ++u) {  // branch-free (vectorised)
        const float au = ca[u] * d;
        const float qx = Ri.m[0] * au + r0, qy = Ri.m[3] * au + r1, qz = Ri.m[6] * au + r2;
        const float sc = fl / qy;
        const float su = qx * sc + cl, sv = qz * sc + cl;
        const bool ok = (qy > 1e-3f) & (su >= 0.0f) & (su < sf) & (sv >= 0.0f) & (sv < sf);
        const std::int32_t iu = static_cast<std::int32_t>(std::min(s_hi, std::max(0.0f, su)));
        const std::int32_t iv = static_cast<std::int32_t>(std::min(s_hi, std::max(0.0f, sv)));
        J[u] = ok ? iv * S_i + iu : -1;
      }
      const std::size_t row = static_cast<std::size_t>(v) * static_cast<std::size_t>(m.s);
      for (int u = 0; u < S_i; ++u) {
        const std::size_t i = row + static_cast<std::size_t>(u);
        const std::uint8_t from = J[u] >= 0 ? Os[static_cast<std::size_t>(J[u])] : std::uint8_t{0};
        Od[i] = Kl[i] < kEmpty ? std::uint8_t{1} : from;
      }
    }
  }

  void splat_losers(float* K, EgocanPixel* P, float* Ksp, EgocanPixel* Psp, std::size_t n_losers) {
    for (std::size_t k = 0; k < n_losers; ++k) {
      const EgocanPixel& l = losers[k];
      Bin b;
      if (!bin(l.p, b)) {
        ++stats.collided;
        continue;
      }
      const bool cyl = b.surface == Surface::kCylinder;
      const int W = cyl ? wc : s, H = cyl ? hc : s;
      const std::size_t base = cyl ? 0 : (b.surface == Surface::kLowerCap ? base_low : base_up);
      std::size_t best = n_all;
      float best_d = kEmpty;
      int best_u = 0, best_v = 0;
      for (int dv = -1; dv <= 1; ++dv) {
        const int nv = b.v + dv;
        if (nv < 0 || nv >= H) continue;
        for (int du = -1; du <= 1; ++du) {
          if (du == 0 && dv == 0) continue;
          int nu = b.u + du;
          if (cyl) {
            nu = nu < 0 ? nu + W : (nu >= W ? nu - W : nu);
          } else if (nu < 0 || nu >= W) {
            continue;
          }
          const std::size_t j = base + static_cast<std::size_t>(nv) * static_cast<std::size_t>(W) +
                                static_cast<std::size_t>(nu);
          if (K[j] != kEmpty) continue;
          const float eu = b.fu - (static_cast<float>(b.u + du) + 0.5f);
          const float ev = b.fv - (static_cast<float>(nv) + 0.5f);
          const float d = eu * eu + ev * ev;
          if (d < best_d) {
            best_d = d;
            best = j;
            best_u = nu;
            best_v = nv;
          }
        }
      }
      if (best == n_all) {
        if (cyl) {
          ++stats.collided;
        } else {
          spill(Ksp, Psp, b.idx - n_cyl, b.key, l);  // no room around: its pixel's second point
        }
        continue;
      }
      Bin nb = b;
      nb.u = best_u;
      nb.v = best_v;
      nb.idx = best;
      write(K, P, nb, l.p, l.n, l.label, legacy);
      ++stats.splatted;
    }
  }

  // A labelled frame as apply_labels() reads it.
  struct LabelSource {
    int w = 0, h = 0;  // depth (already clamped to its buffer)
    float fx = 0, fy = 0, cx = 0, cy = 0;
    const float* depth = nullptr;
    const std::uint8_t* label = nullptr;
    int lw = 0, lh = 0;  // label image (already clamped)
    math::Pose world_T_camera{};
  };

  // The label a stored point p (in E) takes from the labelled frame, or kUnknown. Backward: the
  // point is projected into the frame, and of the up to four pixels around its projection the
  // valid one nearest in depth must agree with it within label_tolerance (a plain nearest pixel
  // would fail on slanted floor far away, where one pixel spans several per cent of depth, and
  // would take an occluder's label at its edges).
  [[gnu::always_inline]] std::uint8_t label_for(const LabelSource& f, const Mat3f& Rc, const Vec3fA& tc,
                                                const std::array<float, 3>& p, bool& in_view) const {
    const std::uint8_t unknown = static_cast<std::uint8_t>(msg::Steppability::kUnknown);
    const std::array<float, 3> q = add(Rc * p, tc.v);
    if (!(q[2] > 0.05f)) return unknown;
    const float fu = f.fx * q[0] / q[2] + f.cx, fv = f.fy * q[1] / q[2] + f.cy;
    if (!(fu > -1.0f && fu < static_cast<float>(f.w) && fv > -1.0f && fv < static_cast<float>(f.h))) return unknown;
    in_view = true;
    const int u0 = static_cast<int>(std::floor(fu)), v0 = static_cast<int>(std::floor(fv));
    float best = kEmpty;
    std::size_t bu = 0, bv = 0;
    for (int dv = 0; dv < 2; ++dv) {
      const int v = v0 + dv;
      if (v < 0 || v >= f.h) continue;
      for (int du = 0; du < 2; ++du) {
        const int u = u0 + du;
        if (u < 0 || u >= f.w) continue;
        const float d = f.depth[static_cast<std::size_t>(v) * static_cast<std::size_t>(f.w) + static_cast<std::size_t>(u)];
        if (!(d > 0.0f && d < 1e30f)) continue;
        const float e = std::fabs(d - q[2]);
        if (e < best) {
          best = e;
          bu = static_cast<std::size_t>(u);
          bv = static_cast<std::size_t>(v);
        }
      }
    }
    if (!(best <= cfg.label_tolerance * q[2])) return unknown;
    return f.label[lab_v[bv] * static_cast<std::size_t>(f.lw) + lab_u[bu]];
  }

  std::size_t apply(const LabelSource& f) {
    stats.labelled = 0;
    stats.label_tested = 0;
    if (!init || f.w <= 0 || f.h <= 0 || f.lw <= 0 || f.lh <= 0) return 0;
    const std::size_t lw = static_cast<std::size_t>(f.lw), lh = static_cast<std::size_t>(f.lh);
    for (int u = 0; u < f.w; ++u)
      lab_u[static_cast<std::size_t>(u)] = std::min(static_cast<std::size_t>(u) * lw / static_cast<std::size_t>(f.w), lw - 1);
    for (int v = 0; v < f.h; ++v)
      lab_v[static_cast<std::size_t>(v)] = std::min(static_cast<std::size_t>(v) * lh / static_cast<std::size_t>(f.h), lh - 1);
    const math::Pose cam_T_E = f.world_T_camera.inverse() * world_T_E;
    const Mat3f Rc = Mat3f::from(cam_T_E.rotation);
    const Vec3fA tc = Vec3fA::from(cam_T_E.translation);
    const std::uint8_t unknown = static_cast<std::uint8_t>(msg::Steppability::kUnknown);
    std::size_t labelled = 0, tested = 0;
    auto visit = [&](EgocanPixel& q) {
      bool in_view = false;
      const std::uint8_t l = label_for(f, Rc, tc, q.p, in_view);
      tested += in_view ? 1u : 0u;
      if (l == unknown) return;
      q.label = l;
      ++labelled;
    };
    const float* K = key[cur].data();
    EgocanPixel* P = px[cur].data();
    for (std::size_t i = 0; i < n_all; ++i) {
      if (K[i] < kEmpty) visit(P[i]);
    }
    const float* Ksp = spill_key[cur].data();
    EgocanPixel* Psp = spill_px[cur].data();
    for (std::size_t k = 0; k < spill_n[cur]; ++k) {
      const std::size_t j = spill_list[cur][k];
      if (Ksp[j] < kEmpty) visit(Psp[j]);
    }
    stats.labelled = labelled;
    stats.label_tested = tested;
    return labelled;
  }
};

// ----------------------------------------------------------------------------------- LeggedEgocan

LeggedEgocan::LeggedEgocan(const EgocanConfig& cfg) : impl_(std::make_unique<Impl>(cfg)) {}
LeggedEgocan::~LeggedEgocan() = default;

math::Pose LeggedEgocan::egocan_frame(const math::Pose& world_T_camera) {
  // Heading: the horizontal direction perpendicular to the camera's x axis (right). For a camera
  // without roll it is the optical axis' heading; unlike the optical axis' projection it does not
  // swing when the body of a pitched-down camera rolls (second order only). A camera rolled
  // 90 deg falls back to the optical axis.
  const math::Mat3 R = world_T_camera.rotation.toRotationMatrix();
  const math::Vec3 right = R.col(0);
  double heading = 0.0;
  if (std::hypot(right.x(), right.y()) > 1e-3) {
    heading = std::atan2(right.y(), right.x()) + M_PI / 2;
  } else {
    const math::Vec3 fwd = R.col(2);
    heading = std::atan2(fwd.y(), fwd.x());
  }
  math::Mat3 level;  // E axes in a heading-0 world: x right (-y_w), y down (-z_w), z forward (x_w)
  level.col(0) = -math::Vec3::UnitY();
  level.col(1) = -math::Vec3::UnitZ();
  level.col(2) = math::Vec3::UnitX();
  const math::Mat3 world_R_E = Eigen::AngleAxisd(heading, math::Vec3::UnitZ()).toRotationMatrix() * level;
  return math::Pose{math::Quat(world_R_E).normalized(), world_T_camera.translation};
}

void LeggedEgocan::reset(const math::Pose& world_T_egocan, TimeNs t) {
  impl_->clear();
  impl_->world_T_E = world_T_egocan;
  impl_->t = t;
  impl_->init = true;
}

bool LeggedEgocan::initialized() const { return impl_->init; }

void LeggedEgocan::propagate(const math::Pose& world_T_egocan_new, TimeNs t) {
  Impl& m = *impl_;
  if (!m.init) {
    reset(world_T_egocan_new, t);
    return;
  }
  propagate_by(world_T_egocan_new.inverse() * m.world_T_E, t);
  m.world_T_E = world_T_egocan_new;  // exactly, not through the float composition
}

void LeggedEgocan::propagate_by(const math::Pose& T_move, TimeNs t) {
  Impl& m = *impl_;
  if (!m.init) return;
  m.stats = Stats{};
  const Mat3f R = Mat3f::from(T_move.rotation);
  const Vec3fA tr = Vec3fA::from(T_move.translation);
  const int src = m.cur, dst = 1 - m.cur;
  const float* Ks = m.key[src].data();
  const EgocanPixel* Ps = m.px[src].data();
  float* Kd = m.key[dst].data();
  EgocanPixel* Pd = m.px[dst].data();
  std::fill(m.key[dst].begin(), m.key[dst].end(), kEmpty);
  float* Ksd = m.spill_key[dst].data();
  EgocanPixel* Psd = m.spill_px[dst].data();
  for (std::size_t k = 0; k < m.spill_n[dst]; ++k) Ksd[m.spill_list[dst][k]] = kEmpty;  // few
  m.spill_n[dst] = 0;
  m.spill_dst = dst;

  // Forward warp of every point: p' = T_move p, n' = R n (normals are directions).
  std::size_t n_losers = 0;
  m.move_points(Ks, Ps, m.n_all, R, tr.v, Kd, Pd, Ksd, n_losers);
  {
    const float* Kss = m.spill_key[src].data();
    const EgocanPixel* Pss = m.spill_px[src].data();
    for (std::size_t k = 0; k < m.spill_n[src]; ++k) {
      const std::size_t j = m.spill_list[src][k];
      m.move_points(Kss + j, Pss + j, 1, R, tr.v, Kd, Pd, Ksd, n_losers);
    }
  }
  if (m.splat) m.splat_losers(Kd, Pd, Ksd, Psd, n_losers);

  // "Observed" is warped lazily, once per insert or publication, by the composed motion.
  m.obs_pending = T_move * m.obs_pending;
  m.obs_stale = true;

  m.cur = dst;
  m.world_T_E = m.world_T_E * T_move.inverse();
  m.t = t;
}

void LeggedEgocan::insert(const msg::DepthImage& depth, const NormalImage* normals,
                          const msg::LabelImage* labels, const math::Pose& world_T_camera) {
  Impl& m = *impl_;
  if (!m.init) reset(egocan_frame(world_T_camera), depth.t_sample);
  m.stats.inserted = 0;
  const math::Pose E_T_cam = m.world_T_E.inverse() * world_T_camera;
  const Mat3f R = Mat3f::from(E_T_cam.rotation);
  const Vec3fA tr = Vec3fA::from(E_T_cam.translation);
  const int W = std::clamp(depth.width, 0, msg::kDepthMaxWidth);
  const int H = std::clamp(depth.height, 0, msg::kDepthMaxHeight);
  for (int u = 0; u < W; ++u) m.cam_x[static_cast<std::size_t>(u)] = (static_cast<float>(u) - depth.cx) / depth.fx;
  for (int v = 0; v < H; ++v) m.cam_y[static_cast<std::size_t>(v)] = (static_cast<float>(v) - depth.cy) / depth.fy;
  const bool use_labels = labels && labels->width > 0 && labels->height > 0 && W > 0 && H > 0;
  std::size_t lw = 0;
  if (use_labels) {
    lw = static_cast<std::size_t>(labels->width);
    const std::size_t lh = static_cast<std::size_t>(labels->height);
    for (int u = 0; u < W; ++u)
      m.lab_u[static_cast<std::size_t>(u)] = std::min(static_cast<std::size_t>(u) * lw / static_cast<std::size_t>(W), lw - 1);
    for (int v = 0; v < H; ++v)
      m.lab_v[static_cast<std::size_t>(v)] = std::min(static_cast<std::size_t>(v) * lh / static_cast<std::size_t>(H), lh - 1);
  }
  if (++m.insert_id == 0) {  // wrapped after 2^32 frames: old stamps could look fresh
    std::fill(m.stamp.begin(), m.stamp.end(), 0u);
    m.insert_id = 1;
  }
  const std::uint32_t id = m.insert_id;
  const bool newest = m.cfg.newest_wins;
  float* K = m.key[m.cur].data();
  EgocanPixel* P = m.px[m.cur].data();
  std::uint32_t* S = m.stamp.data();
  std::uint32_t* SRC = m.source.data();
  float* PK = m.prior_key.data();
  // p_E = R (x' z, y' z, z) + t = z (x' R_0 + y' R_1 + R_2) + t: a per-row ray base plus x' R_0.
  const float c00 = R.m[0], c01 = R.m[3], c02 = R.m[6];
  const float t0 = tr.v[0], t1 = tr.v[1], t2 = tr.v[2];
  const float sf = static_cast<float>(m.s), s_hi = sf - 1.0f;
  const float wcf = static_cast<float>(m.wc), hc_hi = static_cast<float>(m.hc) - 1.0f;
  const float tan2 = m.tan2_half, f_low = m.f_low, c_low = m.c_low;
  const float f_cyl = m.f_cyl, u0c = m.u0c, f_v = m.f_v, v0c = m.v0c;
  const bool up = m.cfg.upper_cap;
  const std::int32_t base_low = static_cast<std::int32_t>(m.base_low), base_up = static_cast<std::int32_t>(m.base_up);
  const std::int32_t S_i = m.s, wc_i = m.wc;
  const float* cam_x = m.cam_x.data();
  std::int32_t* I = m.row_idx.data();
  float* Kr = m.row_key.data();
  std::size_t inserted = 0;
  bool band_first = true, row_has_cap = false, row_has_band = false;
  for (int v = 0; v < H; ++v) {
    const float yv = m.cam_y[static_cast<std::size_t>(v)];
    const float b0 = yv * R.m[1] + R.m[2], b1 = yv * R.m[4] + R.m[5], b2 = yv * R.m[7] + R.m[8];
    const float* zr = depth.depth.data() + static_cast<std::size_t>(v) * static_cast<std::size_t>(W);
    // Pass 1, branch-free (vectorised): each pixel's target pixel and key, as bin() decides. Two
    // loops, caps and cylinder band; the one the previous row needed runs first and the other only
    // when this row has points for it (rows are all-cap at the bottom, all-band at the top).
    auto cap_loop = [&](bool keep_band) {
      int off_band = 0;
      for (int u = 0; u < W; ++u) {
        const float z = zr[u];
        const bool valid = (z > 0.0f) & (z < 1e30f);  // NaN, 0, inf: invalid, never a number
        const float xu = cam_x[u];
        const float x = z * (b0 + xu * c00) + t0, y = z * (b1 + xu * c01) + t1, zz = z * (b2 + xu * c02) + t2;
        const bool band = y * y <= tan2 * (x * x + zz * zz);
        const float ay = std::fabs(y);
        const float inv = f_low / ay;
        const float fu = x * inv + c_low, fv = zz * inv + c_low;
        const bool low = y > 0.0f;
        const bool cap_ok = (fu >= 0.0f) & (fu < sf) & (fv >= 0.0f) & (fv < sf) & (low | up);
        const std::int32_t iu = static_cast<std::int32_t>(std::min(s_hi, std::max(0.0f, fu)));
        const std::int32_t iv = static_cast<std::int32_t>(std::min(s_hi, std::max(0.0f, fv)));
        const bool take = valid & !band & cap_ok;
        off_band |= static_cast<int>(valid & band);
        const std::int32_t keep = keep_band ? I[u] : -1;
        I[u] = take ? (low ? base_low : base_up) + iv * S_i + iu : keep;
        Kr[u] = take ? ay : Kr[u];
      }
      return off_band != 0;  // some valid point lies in the band
    };
    auto cyl_loop = [&](bool keep_cap) {
      int off_band = 0;
      for (int u = 0; u < W; ++u) {
        const float z = zr[u];
        const bool valid = (z > 0.0f) & (z < 1e30f);
        const float xu = cam_x[u];
        const float x = z * (b0 + xu * c00) + t0, y = z * (b1 + xu * c01) + t1, zz = z * (b2 + xu * c02) + t2;
        const float h2 = x * x + zz * zz;
        const bool band = y * y <= tan2 * h2;
        const float rho = std::sqrt(h2);
        float cu = f_cyl * fast_atan2(zz, x) + u0c;
        cu = cu < 0.0f ? cu + wcf : cu;
        const float cv = f_v * (y / rho) + v0c;
        std::int32_t ciu = static_cast<std::int32_t>(std::min(wcf, std::max(0.0f, cu)));
        ciu = ciu >= wc_i ? ciu - wc_i : ciu;
        const std::int32_t civ = static_cast<std::int32_t>(std::min(hc_hi, std::max(0.0f, cv)));
        const bool take = valid & band & (rho > 1e-4f);
        off_band |= static_cast<int>(valid & !band);
        const std::int32_t keep = keep_cap ? I[u] : -1;
        I[u] = take ? civ * wc_i + ciu : keep;
        Kr[u] = take ? rho : Kr[u];
      }
      return off_band != 0;  // some valid point lies off the band
    };
    if (band_first) {
      row_has_cap = cyl_loop(false);
      row_has_band = true;
      if (row_has_cap) cap_loop(true);
    } else {
      row_has_band = cap_loop(false);
      row_has_cap = true;
      if (row_has_band) cyl_loop(true);
    }
    band_first = row_has_band && !row_has_cap;
    // Pass 2: nearest wins within the frame; the frame's first point replaces older content. Only
    // the key and the winning source pixel are written here; the pixel's data once, below.
    // Neighbouring depth pixels often share a target (several per cap or cylinder pixel): a run
    // is reduced to its nearest point before touching the images.
    const std::uint32_t vtag = static_cast<std::uint32_t>(v) << 16;
    auto commit = [&](std::int32_t t, float key, int u) {
      if (t < 0) return;
      const std::size_t j = static_cast<std::size_t>(t);
      if (S[j] == id || !newest) {
        if (!(key < K[j])) return;
      }
      if (S[j] != id) PK[j] = K[j];  // what the pixel held before this frame
      S[j] = id;
      K[j] = key;
      SRC[j] = vtag | static_cast<std::uint32_t>(u);
      ++inserted;
    };
    std::int32_t run = -1;
    float run_key = kEmpty;
    int run_u = 0;
    for (int u = 0; u < W; ++u) {
      const std::int32_t t = I[u];
      const float k = Kr[u];
      if (t != run) {
        commit(run, run_key, run_u);
        run = t;
        run_key = k;
        run_u = u;
      } else if (k < run_key) {
        run_key = k;
        run_u = u;
      }
    }
    commit(run, run_key, run_u);
  }
  // The winners' data: normal rotated into E, label, point. Cap points start on their pixel's
  // centre ray (same |y|: exact on level ground, half a pixel times the slope elsewhere), so the
  // floor is a regular grid that then moves rigidly; the cylinder keeps exact points, except under
  // kOff (the paper's image keeps only depths).
  const std::array<float, 3> unknown_n{kNaNf, kNaNf, kNaNf};
  const std::uint8_t unknown_l = static_cast<std::uint8_t>(msg::Steppability::kUnknown);
  const std::size_t Ws = static_cast<std::size_t>(W);
  for (int k = 0; k < 3; ++k) {
    const Surface su = static_cast<Surface>(k);
    const int w = su == Surface::kCylinder ? m.wc : m.s, h = su == Surface::kCylinder ? m.hc : m.s;
    const std::size_t base = su == Surface::kCylinder ? 0 : (su == Surface::kLowerCap ? m.base_low : m.base_up);
    const bool centre = m.legacy || su != Surface::kCylinder;
    for (int pv = 0; pv < h; ++pv) {
      for (int pu = 0; pu < w; ++pu) {
        const std::size_t j = base + static_cast<std::size_t>(pv) * static_cast<std::size_t>(w) + static_cast<std::size_t>(pu);
        if (S[j] != id) continue;
        if (su != Surface::kCylinder) m.spill_key[m.cur][j - m.n_cyl] = kEmpty;  // older content
        const std::size_t dv = SRC[j] >> 16, du = SRC[j] & 0xffffu;
        const std::size_t i = dv * Ws + du;
        EgocanPixel& q = P[j];
        // A fresher point without a normal (its window met an invalid pixel, a discontinuity or
        // the image border: the floor's last look is the image's bottom rows) keeps the normal
        // the pixel already had for the same surface, rather than erasing it.
        const std::array<float, 3> n_new = normals ? R * normals->n[i] : unknown_n;
        const float pk = PK[j];
        const bool same = pk < kEmpty && std::fabs(pk - K[j]) <= m.cfg.same_surface * K[j];
        const bool keep_n = !(n_new[0] == n_new[0]) && same && q.n[0] == q.n[0];
        if (!keep_n) q.n = n_new;
        // Likewise the label: frames arrive at 30 Hz, labels at 5 Hz (apply_labels); an unlabelled
        // fresher look at the same surface keeps the pixel's label, another surface starts unknown.
        const std::uint8_t l_new = use_labels ? labels->label[m.lab_v[dv] * lw + m.lab_u[du]] : unknown_l;
        if (!(l_new == unknown_l && same)) q.label = l_new;
        if (centre) {
          Impl::Bin b;
          b.surface = su;
          b.u = pu;
          b.v = pv;
          b.key = K[j];
          q.p = m.snap(b);
        } else {
          const float z = depth.depth[i], xu = cam_x[du], yv = m.cam_y[dv];
          const float b0 = yv * R.m[1] + R.m[2], b1 = yv * R.m[4] + R.m[5], b2 = yv * R.m[7] + R.m[8];
          q.p = {z * (b0 + xu * c00) + t0, z * (b1 + xu * c01) + t1, z * (b2 + xu * c02) + t2};
        }
      }
    }
  }
  m.stats.inserted = inserted;

  // Observed floor pixels: every pixel holding a point, and every pixel whose ray at the
  // reference floor depth lies in the camera's view.
  const math::Pose cam_T_E = E_T_cam.inverse();
  const Mat3f Rc = Mat3f::from(cam_T_E.rotation);
  const Vec3fA tc = Vec3fA::from(cam_T_E.translation);
  const float fx = depth.fx, fy = depth.fy, cx = depth.cx, cy = depth.cy;
  const float wmax = static_cast<float>(W) - 0.5f, hmax = static_cast<float>(H) - 0.5f;
  m.warp_observed();
  std::uint8_t* O = m.observed[m.obs_cur].data();
  double sum = 0.0;
  std::size_t n_valid = 0;
  for (int v = 0; v < m.s; ++v) {
    for (int u = 0; u < m.s; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(m.s) + static_cast<std::size_t>(u);
      const float k = K[m.base_low + i];
      if (k < kEmpty) {
        O[i] = 1;
        sum += static_cast<double>(k);
        ++n_valid;
        continue;
      }
      if (O[i]) continue;
      const float d = m.ref_depth;
      const std::array<float, 3> q{m.cap_a[static_cast<std::size_t>(u)] * d, d,
                                   m.cap_a[static_cast<std::size_t>(v)] * d};
      const std::array<float, 3> pc = add(Rc * q, tc.v);
      if (!(pc[2] > 0.05f)) continue;
      const float uc = fx * pc[0] / pc[2] + cx, vc = fy * pc[1] / pc[2] + cy;
      if (uc >= -0.5f && uc < wmax && vc >= -0.5f && vc < hmax) O[i] = 1;
    }
  }
  if (n_valid > 64) m.ref_depth = static_cast<float>(sum / static_cast<double>(n_valid));
}

std::size_t LeggedEgocan::apply_labels(const msg::DepthImage& depth, const msg::LabelImage& labels,
                                       const math::Pose& world_T_camera) {
  Impl::LabelSource f;
  f.w = std::clamp(depth.width, 0, msg::kDepthMaxWidth);
  f.h = std::clamp(depth.height, 0, msg::kDepthMaxHeight);
  f.fx = depth.fx;
  f.fy = depth.fy;
  f.cx = depth.cx;
  f.cy = depth.cy;
  f.depth = depth.depth.data();
  f.label = labels.label.data();
  f.lw = std::clamp(labels.width, 0, msg::kLabelMaxWidth);
  f.lh = std::clamp(labels.height, 0, msg::kLabelMaxHeight);
  f.world_T_camera = world_T_camera;
  return impl_->apply(f);
}

std::size_t LeggedEgocan::apply_labels(const msg::StepLabelFrame& frame) {
  Impl::LabelSource f;
  f.w = std::clamp(frame.width, 0, msg::kStepLabelMaxWidth);
  f.h = std::clamp(frame.height, 0, msg::kStepLabelMaxHeight);
  f.fx = frame.fx;
  f.fy = frame.fy;
  f.cx = frame.cx;
  f.cy = frame.cy;
  f.depth = frame.depth.data();
  f.label = frame.label.data();
  f.lw = f.w;
  f.lh = f.h;
  f.world_T_camera = msg::to_pose(frame.world_T_camera);
  return impl_->apply(f);
}

void LeggedEgocan::publish_floor(msg::EgocanFloorImage& out) {
  Impl& m = *impl_;
  m.warp_observed();
  out.t_sample = m.t;
  out.size = m.s;
  out.f_low = m.cfg.resolved_f_low();
  out.world_T_egocan = msg::to_data(m.world_T_E);
  const float* K = m.key[m.cur].data() + m.base_low;
  const EgocanPixel* P = m.px[m.cur].data() + m.base_low;
  const float* Ksp = m.spill_key[m.cur].data();  // the lower cap's second points
  const EgocanPixel* Psp = m.spill_px[m.cur].data();
  const std::uint8_t* O = m.observed[m.obs_cur].data();
  const int S = m.s;
  for (int v = 0; v < S; ++v) {
    for (int u = 0; u < S; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(S) + static_cast<std::size_t>(u);
      if (K[i] < kEmpty) {
        out.abs_y[i] = K[i];
        out.normal[i] = P[i].n;
        out.label[i] = P[i].label;
        out.flags[i] = msg::floor_flags::kValid | msg::floor_flags::kObserved;
        continue;
      }
      out.abs_y[i] = kNaNf;
      out.normal[i] = {kNaNf, kNaNf, kNaNf};
      out.label[i] = static_cast<std::uint8_t>(msg::Steppability::kUnknown);
      out.flags[i] = O[i] ? msg::floor_flags::kObserved : std::uint8_t{0};
      if (!m.splat) continue;
      // Splatting at publication (kSplat): a one-pixel gap takes the surface of the neighbouring
      // point nearest its centre, as a surfel: the centre ray meets that point's tangent plane.
      // Only points within 1.5 px of the centre count, so no gap wider than a pixel is bridged and
      // nothing is extrapolated past an edge by more than a pixel. The stored points are untouched.
      const float cu = static_cast<float>(u) + 0.5f, cv = static_cast<float>(v) + 0.5f;
      float best_d = 2.25f;  // (1.5 px)^2
      const EgocanPixel* best = nullptr;
      float best_k = 0.0f;
      auto consider = [&](const EgocanPixel& q, float k) {
        const float sc = m.f_low / q.p[1];
        const float eu = q.p[0] * sc + m.c_low - cu, ev = q.p[2] * sc + m.c_low - cv;
        const float dd = eu * eu + ev * ev;
        if (dd < best_d) {
          best_d = dd;
          best = &q;
          best_k = k;
        }
      };
      for (int dv = -1; dv <= 1; ++dv) {
        const int nv = v + dv;
        if (nv < 0 || nv >= S) continue;
        for (int du = -1; du <= 1; ++du) {
          const int nu = u + du;
          if ((du == 0 && dv == 0) || nu < 0 || nu >= S) continue;
          const std::size_t j = static_cast<std::size_t>(nv) * static_cast<std::size_t>(S) + static_cast<std::size_t>(nu);
          if (!(K[j] < kEmpty)) continue;
          consider(P[j], K[j]);
          if (Ksp[j] < kEmpty) consider(Psp[j], Ksp[j]);
        }
      }
      if (!best) continue;
      const EgocanPixel& q = *best;
      const std::array<float, 3> dir{m.cap_a[static_cast<std::size_t>(u)], 1.0f, m.cap_a[static_cast<std::size_t>(v)]};
      float y = best_k;
      const float nd = q.n[0] * dir[0] + q.n[1] * dir[1] + q.n[2] * dir[2];
      const float dn = std::sqrt(dir[0] * dir[0] + 1.0f + dir[2] * dir[2]);
      if (std::fabs(nd) > 0.3f * dn) {  // not grazing; NaN normals fail and keep |y|
        const float t = (q.n[0] * q.p[0] + q.n[1] * q.p[1] + q.n[2] * q.p[2]) / nd;
        if (std::fabs(t - y) < m.cfg.same_surface * y) y = t;
      }
      out.abs_y[i] = y;
      out.normal[i] = q.n;
      out.label[i] = q.label;
      out.flags[i] = msg::floor_flags::kValid | msg::floor_flags::kObserved;
    }
  }
}

bool LeggedEgocan::project(const Eigen::Vector3f& p_E, Projection& out) const {
  Impl::Bin b;
  if (!impl_->bin({p_E.x(), p_E.y(), p_E.z()}, b)) return false;
  out.surface = b.surface;
  out.u = b.u;
  out.v = b.v;
  out.fu = b.fu;
  out.fv = b.fv;
  out.key = b.key;
  return true;
}

Eigen::Vector3f LeggedEgocan::unproject(Surface s, float fu, float fv, float key) const {
  const Impl& m = *impl_;
  if (s == Surface::kCylinder) {
    const float th = (fu - m.u0c) / m.f_cyl, t = (fv - m.v0c) / m.f_v;
    return {key * std::cos(th), key * t, key * std::sin(th)};
  }
  const float a = (fu - m.c_low) / m.f_low, b = (fv - m.c_low) / m.f_low;
  return {a * key, s == Surface::kLowerCap ? key : -key, b * key};
}

SurfaceView LeggedEgocan::surface(Surface s) const {
  const Impl& m = *impl_;
  SurfaceView v;
  const std::size_t base = s == Surface::kCylinder ? 0 : (s == Surface::kLowerCap ? m.base_low : m.base_up);
  v.width = s == Surface::kCylinder ? m.wc : m.s;
  v.height = s == Surface::kCylinder ? m.hc : m.s;
  v.key = m.key[m.cur].data() + base;
  v.pixel = m.px[m.cur].data() + base;
  return v;
}

const std::uint8_t* LeggedEgocan::floor_observed() {
  impl_->warp_observed();
  return impl_->observed[impl_->obs_cur].data();
}

std::size_t LeggedEgocan::valid_count(Surface s) const {
  const SurfaceView v = surface(s);
  const std::size_t n = static_cast<std::size_t>(v.width) * static_cast<std::size_t>(v.height);
  std::size_t k = 0;
  for (std::size_t i = 0; i < n; ++i) k += v.valid(i) ? 1u : 0u;
  return k;
}

const math::Pose& LeggedEgocan::world_T_egocan() const { return impl_->world_T_E; }
TimeNs LeggedEgocan::t_sample() const { return impl_->t; }
const EgocanConfig& LeggedEgocan::config() const { return impl_->cfg; }
float LeggedEgocan::reference_floor_depth() const { return impl_->ref_depth; }
const LeggedEgocan::Stats& LeggedEgocan::last_stats() const { return impl_->stats; }

// ---------------------------------------------------------------------------------------- helpers

// --------------------------------------------------------------------------------------- pipeline

EgocanPipeline::EgocanPipeline(const EgocanSettings& settings, const math::Pose& base_T_camera)
    : settings_(settings),
      base_T_camera_(base_T_camera),
      conditioner_(settings.depth),
      estimator_(settings.normals),
      egocan_(settings.egocan),
      depth_(std::make_unique<msg::DepthImage>()),
      normals_(std::make_unique<NormalImage>()) {}

EgocanPipeline::~EgocanPipeline() = default;

void EgocanPipeline::on_depth_frame(const msg::DepthImage& raw, const msg::LabelImage* labels) {
  conditioner_.condition(raw, *depth_);
  estimator_.compute(*depth_, *normals_);
  egocan_.insert(*depth_, normals_.get(), labels, msg::to_pose(depth_->world_T_camera));
}

bool EgocanPipeline::on_step_labels(const msg::StepLabelFrame& frame) {
  if (!egocan_.initialized()) return false;
  const double age = static_cast<double>(egocan_.t_sample() - frame.t_sample) / static_cast<double>(kNsPerSec);
  if (age > settings_.label_max_age_s) return false;
  egocan_.apply_labels(frame);
  return true;
}

void EgocanPipeline::on_base_state(const msg::BaseState& state) {
  if (!state.valid) return;
  const math::Pose world_T_camera = msg::to_pose(state.world_T_base) * base_T_camera_;
  egocan_.propagate(LeggedEgocan::egocan_frame(world_T_camera), state.t_sample);
}

}  // namespace quadpips::perception
