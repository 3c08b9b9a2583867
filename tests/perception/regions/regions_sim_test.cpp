// The planar-region figures of issue "Planar regions from the egocan floor" on the simulator's
// worlds, through the real pipeline: depth frames rendered by sim_stub's DepthCamera (with its
// sensor noise model) and its ground-truth steppability labels, while the Go2 walks each world
// at 0.5 m/s (30 Hz frames, 150 Hz propagation) -> depth conditioning -> normals -> egocan insert /
// propagate -> published floor -> superpixels (20 Hz-like: every frame) -> convex regions; the
// elevation-map baseline takes the same depth frames. At three points of each walk both outputs
// are scored against the world's exact geometry:
//   purity    share of a region's area (5 mm samples) within 2 cm of its dominant support surface;
//   spanning  a region with >= 2 % of its samples near another support surface only;
//   coverage  share of the true steppable area within 1 m of the base (1 cm samples) that the
//             floor image can represent (below the egocylinder's band, i.e. steeper than
//             v_fov / 2 below E's horizon, in the cap, |y| <= max_abs_y, visible from E's
//             origin), that some frame of the walk saw, and that lies inside a region (2 cm
//             tolerance); asserted >= 80 %. The share of the whole observed 1 m disc is printed
//             beside it (the band's part of the disc lives in the cylinder, not in I_low).
// Labels are the simulator's per-face steppability (what the steppability network is trained
// to give), a hazard ground's pixels relabelled non-passable (sim_frames.hpp).
// A support surface is a top face of a terrain entry; coplanar top faces that touch (adjacent
// stones of one level, the start platform and the ramp's base) are one surface, since no
// planner or region could tell them apart.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <numeric>
#include <string>
#include <vector>

#include "perception/egocan/egocan.hpp"
#include "perception/elevation_map/elevation_map.hpp"
#include "perception/regions/regions.hpp"
#include "perception/superpixels/superpixels.hpp"
#include "tests/perception/egocan/sim_frames.hpp"
#include "tests/perception/regions/scenes.hpp"
#include "tests/perception/regions/viz.hpp"

namespace quadpips::perception {
namespace {

namespace sf = quadpips::testing::simframes;
namespace tt = quadpips::testing::terrain;

constexpr double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------- ground truth of a world

class Truth {
 public:
  explicit Truth(const sf::SimWorld& w) : w_(w) {
    const auto& geoms = w.terrain().geoms();
    const std::size_t n = geoms.size();
    surface_.assign(n, -1);
    box_.resize(n);
    normal_.resize(n);
    offset_.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      const int ki = static_cast<int>(k);
      if (geoms[k].role != sim::Role::kTerrain) continue;
      Eigen::Vector3d q;
      if (!w.top_point(ki, k == 0 ? 0.0 : geoms[k].centre.x(), k == 0 ? 0.0 : geoms[k].centre.y(), q)) continue;
      surface_[k] = ki;
      // Top-face plane and its xy bounding box (from the entry's bounding sphere, tightened for
      // boxes and cylinders by their extents).
      const Eigen::Vector3d e = geoms[k].R.cwiseAbs() * geoms[k].half;
      box_[k] = k == 0 ? std::array<double, 4>{-kInf, kInf, -kInf, kInf}
                       : std::array<double, 4>{geoms[k].centre.x() - e.x(), geoms[k].centre.x() + e.x(),
                                               geoms[k].centre.y() - e.y(), geoms[k].centre.y() + e.y()};
      Eigen::Vector3d q1, q2;
      const double dx = 0.01;
      if (k == 0 || !w.top_point(ki, q.x() + dx, q.y(), q1) || !w.top_point(ki, q.x(), q.y() + dx, q2)) {
        normal_[k] = Eigen::Vector3d::UnitZ();
      } else {
        normal_[k] = (q1 - q).cross(q2 - q).normalized();
      }
      offset_[k] = normal_[k].dot(q);
    }
    // Merge coplanar touching top faces (union-find).
    std::vector<int> parent(n);
    std::iota(parent.begin(), parent.end(), 0);
    auto find = [&](int a) {
      while (parent[static_cast<std::size_t>(a)] != a) a = parent[static_cast<std::size_t>(a)];
      return a;
    };
    for (std::size_t a = 0; a < n; ++a) {
      if (surface_[a] < 0) continue;
      for (std::size_t b = a + 1; b < n; ++b) {
        if (surface_[b] < 0) continue;
        if (normal_[a].dot(normal_[b]) < std::cos(0.5 * M_PI / 180) || std::abs(offset_[a] - offset_[b]) > 2e-3) continue;
        const double m = 2e-3;
        if (box_[a][0] > box_[b][1] + m || box_[b][0] > box_[a][1] + m || box_[a][2] > box_[b][3] + m ||
            box_[b][2] > box_[a][3] + m) {
          continue;
        }
        parent[static_cast<std::size_t>(find(static_cast<int>(b)))] = find(static_cast<int>(a));
      }
    }
    for (std::size_t k = 0; k < n; ++k) {
      if (surface_[k] >= 0) surface_[k] = find(static_cast<int>(k));
    }
  }

  std::size_t entries() const { return surface_.size(); }
  int surface(int k) const { return surface_[static_cast<std::size_t>(k)]; }

  // Support surfaces within tol of p (sorted, unique).
  void near_surfaces(const Eigen::Vector3d& p, double tol, std::vector<int>& out) const {
    out.clear();
    for (std::size_t k = 0; k < surface_.size(); ++k) {
      if (surface_[k] < 0) continue;
      const auto& b = box_[k];
      if (p.x() < b[0] - tol || p.x() > b[1] + tol || p.y() < b[2] - tol || p.y() > b[3] + tol) continue;
      if (w_.top_distance(static_cast<int>(k), p) <= tol) out.push_back(surface_[k]);
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
  }

 private:
  const sf::SimWorld& w_;
  std::vector<int> surface_;
  std::vector<std::array<double, 4>> box_;
  std::vector<Eigen::Vector3d> normal_;
  std::vector<double> offset_;
};

bool in_frustum(const sim::CameraIntrinsics& k, const math::Pose& world_T_camera, const Eigen::Vector3d& q) {
  const Eigen::Vector3d c = world_T_camera.inverse() * q;
  if (c.z() < k.min_range || c.z() > k.max_range) return false;
  const double u = k.fx * c.x() / c.z() + k.cx, v = k.fy * c.y() / c.z() + k.cy;
  return u >= 0 && v >= 0 && u <= k.width - 1 && v <= k.height - 1;
}

// The first surface from o toward q is at q (within 2 mm).
bool visible(const sf::SimWorld& w, const Eigen::Vector3d& o, const Eigen::Vector3d& q) {
  const Eigen::Vector3d d = q - o;
  const sim::RayHit h = w.terrain().ray(o, d);
  return h.distance >= 0 && std::abs(h.distance - 1.0) * d.norm() < 2e-3;
}

std::vector<tt::TruthSample> truth_samples(const sf::SimWorld& w, const Truth& truth, const math::Pose& world_T_base,
                                           const msg::EgocanFloorImage& floor, const std::vector<math::Pose>& seen_from,
                                           double max_abs_y, double v_fov, bool floor_only, const tt::EvalOptions& opt) {
  std::vector<tt::TruthSample> out;
  const math::Pose E = msg::to_pose(floor.world_T_egocan);
  const math::Pose Einv = E.inverse();
  const int n = static_cast<int>(std::ceil(opt.radius / opt.truth_sample));
  const Eigen::Vector3d b = world_T_base.translation;
  const double tan2 = std::pow(std::tan(0.5 * v_fov), 2);
  for (int j = -n; j <= n; ++j) {
    for (int i = -n; i <= n; ++i) {
      const double x = b.x() + (i + 0.5) * opt.truth_sample, y = b.y() + (j + 0.5) * opt.truth_sample;
      if (std::hypot(x - b.x(), y - b.y()) > opt.radius) continue;
      int k = -1;
      const double h = w.height_at(x, y, &k);
      if (k < 0 || truth.surface(k) < 0 || w.top_label(k) != msg::Steppability::kSteppable) continue;
      Eigen::Vector3d q;
      if (!w.top_point(k, x, y, q) || std::abs(q.z() - h) > 1e-3) continue;  // a side seen from above
      const Eigen::Vector3d pE = Einv * q;
      if (floor_only) {
        // What I_low represents: below the cylinder's band (steeper than v_fov / 2 below the
        // horizon: the band's points live in the egocylinder), inside the cap, |y| in range, and
        // visible from E's origin.
        if (!(pE.y() > 0) || pE.y() > max_abs_y) continue;
        if (pE.y() * pE.y() <= tan2 * (pE.x() * pE.x() + pE.z() * pE.z())) continue;
        const double u = floor.f_low * pE.x() / pE.y() + 0.5 * floor.size, v = floor.f_low * pE.z() / pE.y() + 0.5 * floor.size;
        if (u < 0 || v < 0 || u >= floor.size || v >= floor.size) continue;
        if (!visible(w, E.translation, q)) continue;
      }
      bool observed = false;
      for (auto it = seen_from.rbegin(); it != seen_from.rend() && !observed; ++it) {
        observed = in_frustum(w.intrinsics(), *it, q) && visible(w, it->translation, q);
      }
      if (observed) out.push_back({q, truth.surface(k)});
    }
  }
  return out;
}

tt::Quality evaluate(const Truth& truth, const msg::PlanarRegions& regions, const math::Pose& world_T_base,
                     const std::vector<tt::TruthSample>& samples, const tt::EvalOptions& opt) {
  tt::Quality q;
  q.regions = regions.count;
  const Eigen::Vector3d b = world_T_base.translation;
  std::vector<int> count(truth.entries(), 0), excl(truth.entries(), 0), near;
  double area_sum = 0, pure_area = 0;
  std::size_t pure_regions = 0;
  for (std::size_t r = 0; r < regions.count; ++r) {
    const msg::PlanarRegion& reg = regions.regions[r];
    const math::Pose T = tt::region_pose(reg);
    if (std::hypot(T.translation.x() - b.x(), T.translation.y() - b.y()) > opt.radius) continue;
    double x0 = kInf, x1 = -kInf, y0 = kInf, y1 = -kInf;
    for (std::size_t k = 0; k < reg.n_vertices; ++k) {
      x0 = std::min(x0, reg.boundary[k][0]);
      x1 = std::max(x1, reg.boundary[k][0]);
      y0 = std::min(y0, reg.boundary[k][1]);
      y1 = std::max(y1, reg.boundary[k][1]);
    }
    std::fill(count.begin(), count.end(), 0);
    std::vector<std::vector<int>> within;
    for (double y = y0 + 0.5 * opt.sample; y < y1; y += opt.sample) {
      for (double x = x0 + 0.5 * opt.sample; x < x1; x += opt.sample) {
        const Eigen::Vector3d p = T * Eigen::Vector3d(x, y, 0.0);
        if (!tt::region_contains(reg, p, 1e-9)) continue;
        truth.near_surfaces(p, opt.tolerance, near);
        for (int s : near) ++count[static_cast<std::size_t>(s)];
        within.push_back(near);
      }
    }
    if (within.empty()) continue;
    int dom = -1;
    for (std::size_t k = 0; k < count.size(); ++k) {
      if (count[k] > 0 && (dom < 0 || count[k] > count[static_cast<std::size_t>(dom)])) dom = static_cast<int>(k);
    }
    std::fill(excl.begin(), excl.end(), 0);
    for (const auto& s : within) {
      if (std::find(s.begin(), s.end(), dom) != s.end()) continue;
      for (int k : s) ++excl[static_cast<std::size_t>(k)];
    }
    int second = -1;
    for (std::size_t k = 0; k < excl.size(); ++k) {
      if (excl[k] > 0 && (second < 0 || excl[k] > excl[static_cast<std::size_t>(second)])) second = static_cast<int>(k);
    }
    const double ns = static_cast<double>(within.size());
    tt::RegionScore sc;
    sc.id = reg.id;
    sc.area = reg.area;
    sc.surface = dom;
    sc.purity = dom >= 0 ? count[static_cast<std::size_t>(dom)] / ns : 0.0;
    sc.second_surface = second;
    sc.second = second >= 0 ? excl[static_cast<std::size_t>(second)] / ns : 0.0;
    q.scores.push_back(sc);
    area_sum += reg.area;
    pure_area += reg.area * sc.purity;
    q.min_purity = std::min(q.min_purity, sc.purity);
    if (sc.purity >= 0.98) ++pure_regions;
    if (sc.second >= opt.span_share) ++q.spanning;
  }
  q.scored = q.scores.size();
  q.purity = area_sum > 0 ? pure_area / area_sum : 0.0;
  q.pure_share = q.scored > 0 ? static_cast<double>(pure_regions) / static_cast<double>(q.scored) : 0.0;
  std::size_t covered = 0;
  for (const tt::TruthSample& t : samples) {
    for (std::size_t r = 0; r < regions.count; ++r) {
      if (tt::region_contains(regions.regions[r], t.p, opt.tolerance)) {
        ++covered;
        break;
      }
    }
  }
  q.truth_samples = samples.size();
  q.coverage = samples.empty() ? 0.0 : static_cast<double>(covered) / static_cast<double>(samples.size());
  return q;
}

void pool(tt::Quality& acc, const tt::Quality& q, double& area_acc) {
  double area = 0;
  for (const auto& s : q.scores) area += s.area;
  acc.purity = (acc.purity * area_acc + q.purity * area) / std::max(1e-12, area_acc + area);
  area_acc += area;
  acc.regions += q.regions;
  acc.scored += q.scored;
  acc.min_purity = std::min(acc.min_purity, q.min_purity);
  acc.spanning += q.spanning;
  const double covered = acc.coverage * static_cast<double>(acc.truth_samples) + q.coverage * static_cast<double>(q.truth_samples);
  acc.truth_samples += q.truth_samples;
  acc.coverage = acc.truth_samples > 0 ? covered / static_cast<double>(acc.truth_samples) : 0.0;
  acc.scores.insert(acc.scores.end(), q.scores.begin(), q.scores.end());
}

// ---------------------------------------------------------------- the walk

constexpr double kSpeed = 0.5, kFrameHz = 30.0, kPropagateHz = 150.0;

struct Figures {
  std::string world;
  tt::Quality sp, em;
  double sp_area = 0, em_area = 0;
  // Coverage of every observed steppable sample within 1 m (I_low's band excluded or not).
  double sp_disc_cov = 0, em_disc_cov = 0;
  std::size_t disc_samples = 0;
};

// Walks from the world's start along +x through the checkpoints (base x), scoring at each.
Figures walk(const std::string& world, const std::vector<double>& checkpoints) {
  sf::SimWorld w("go2", world);
  const Truth truth(w);
  Figures f;
  f.world = world;
  RegionSettings settings{};
  EgocanSettings es{};
  // Two settings differ from config/regions.yaml, for the simulator's sensor (see the report of
  // this test's session): the segment normal gate 8 -> 20 deg (the sensor's normals scatter 4.4
  // deg median, 11.7 deg p90 at radius 2: 8 deg dropped a third of every segment), and the default
  // ground only under the start stance (0.3 m, not 1 m: beside the start platforms of the stepping
  // stone worlds is the pit, and default ground there made regions over it).
  settings.superpixels.region_normal_deg = 20.0f;
  settings.superpixels.default_ground_radius = 0.3f;
  EgocanPipeline pipe(es, w.base_T_camera());
  Superpixels sp(settings.superpixels);
  ConvexRegions cr(settings.regions);
  ElevationMap em(ElevationMapConfig{});
  EMPlaneSegmenter seg(EMPlanesConfig{});
  auto raw = std::make_unique<msg::DepthImage>();
  auto labels = std::make_unique<msg::LabelImage>();
  auto floor = std::make_unique<msg::EgocanFloorImage>();
  auto regions = std::make_unique<msg::PlanarRegions>();
  auto em_regions = std::make_unique<msg::PlanarRegions>();
  const double x0 = w.world().start.x, y0 = w.world().start.y;
  const double t_end = (checkpoints.back() - x0) / kSpeed;
  const int ticks = static_cast<int>(std::lround(t_end * kPropagateHz));
  const int per_frame = static_cast<int>(std::lround(kPropagateHz / kFrameHz));
  std::vector<math::Pose> cams;
  std::size_t next = 0;
  const tt::EvalOptions eo;
  for (int j = 0; j <= ticks && next < checkpoints.size(); ++j) {
    const double t = j / kPropagateHz;
    const math::Pose base = w.base_at(x0 + kSpeed * t, y0, 0.0);
    msg::BaseState bs;
    bs.valid = true;
    bs.t_sample = from_seconds(t);
    bs.world_T_base = msg::to_data(base);
    pipe.on_base_state(bs);
    if (j % per_frame != 0) continue;
    const math::Pose cam = base * w.base_T_camera();
    w.render(cam, true, static_cast<std::uint64_t>(1000 + j), *raw, labels.get(), bs.t_sample);
    cams.push_back(cam);
    pipe.on_depth_frame(*raw, labels.get());
    pipe.publish_floor(*floor);
    if (j == 0) sp.set_default_ground(w.height_at(base.translation.x(), base.translation.y()), cam.translation.x(), cam.translation.y());
    sp.update(*floor);
    em.update(*raw);
    if (base.translation.x() + 1e-9 < checkpoints[next] && j + per_frame <= ticks) continue;
    cr.convexify(sp, *regions);
    seg.segment(em, *em_regions);
    const auto samples = truth_samples(w, truth, base, *floor, cams, settings.superpixels.max_abs_y, es.egocan.v_fov, true, eo);
    const auto disc = truth_samples(w, truth, base, *floor, cams, settings.superpixels.max_abs_y, es.egocan.v_fov, false, eo);
    const tt::Quality qs = evaluate(truth, *regions, base, samples, eo);
    const tt::Quality qe = evaluate(truth, *em_regions, base, samples, eo);
    const tt::Quality qs_disc = evaluate(truth, *regions, base, disc, eo);
    const tt::Quality qe_disc = evaluate(truth, *em_regions, base, disc, eo);
    f.sp_disc_cov += qs_disc.coverage * static_cast<double>(disc.size());
    f.em_disc_cov += qe_disc.coverage * static_cast<double>(disc.size());
    f.disc_samples += disc.size();
    std::printf("[regions-sim]   %s at x %.2f: superpixels %zu regions scored, purity %.2f%% (min %.2f%%), spanning %zu, "
                "coverage %.1f%% of %zu samples (whole 1 m disc: %.1f%% of %zu) | EM %zu scored, purity %.2f%% (min %.2f%%), "
                "spanning %zu, coverage %.1f%% (disc %.1f%%)\n",
                world.c_str(), base.translation.x(), qs.scored, 100 * qs.purity, 100 * qs.min_purity, qs.spanning,
                100 * qs.coverage, qs.truth_samples, 100 * qs_disc.coverage, disc.size(), qe.scored, 100 * qe.purity,
                100 * qe.min_purity, qe.spanning, 100 * qe.coverage, 100 * qe_disc.coverage);
    for (const auto& s : qs.scores) {
      if (s.purity < 0.98 || s.second >= eo.span_share) {
        Eigen::Vector3d c = Eigen::Vector3d::Zero(), nrm = Eigen::Vector3d::Zero();
        for (std::size_t r = 0; r < regions->count; ++r) {
          if (regions->regions[r].id != s.id) continue;
          const math::Pose T = tt::region_pose(regions->regions[r]);
          c = T.translation;
          nrm = T.rotation * Eigen::Vector3d::UnitZ();
        }
        std::printf("[regions-sim]     superpixel region %u: area %.4f m^2, purity %.3f (surface %d), second %.3f "
                    "(surface %d), centre (%.3f %.3f %.3f) normal (%.3f %.3f %.3f)\n", s.id, s.area, s.purity, s.surface,
                    s.second, s.second_surface, c.x(), c.y(), c.z(), nrm.x(), nrm.y(), nrm.z());
      }
    }
    {
      // Where the uncovered truth goes: floor flags, superpixel pixel state, segments, regions.
      const math::Pose E = msg::to_pose(floor->world_T_egocan);
      std::size_t valid = 0, measured = 0, segmented = 0, xy_in = 0;
      for (const auto& ts : samples) {
        const Eigen::Vector3d pE = E.inverse() * ts.p;
        const int u = static_cast<int>(floor->f_low * pE.x() / pE.y() + 0.5 * floor->size);
        const int v = static_cast<int>(floor->f_low * pE.z() / pE.y() + 0.5 * floor->size);
        const std::size_t i = static_cast<std::size_t>(v * floor->size + u);
        valid += (floor->flags[i] & msg::floor_flags::kValid) ? 1u : 0u;
        measured += sp.state()[i] == FloorPixel::kMeasured ? 1u : 0u;
        segmented += sp.segment_labels()[i] >= 0 ? 1u : 0u;
        for (std::size_t r = 0; r < regions->count; ++r) {
          if (tt::region_contains(regions->regions[r], ts.p, 1.0)) {
            ++xy_in;
            break;
          }
        }
      }
      std::size_t nan_n = 0, tilted = 0, fv = 0;
      for (std::size_t i = 0; i < static_cast<std::size_t>(floor->size * floor->size); ++i) {
        if (!(floor->flags[i] & msg::floor_flags::kValid)) continue;
        ++fv;
        const auto& nn = floor->normal[i];
        if (!(nn[0] == nn[0])) ++nan_n;
        else if (-nn[1] < 0.9f) ++tilted;
      }
      std::printf("[regions-sim]     floor: %zu valid, %zu NaN normals, %zu tilted > 25.8 deg\n", fv, nan_n, tilted);
      const double n = static_cast<double>(std::max<std::size_t>(1, samples.size())) / 100.0;
      auto pc = [n](std::size_t c) { return static_cast<double>(c) / n; };
      const auto& st = sp.stats();
      std::printf("[regions-sim]     truth samples: floor valid %.1f%%, measured %.1f%%, segmented %.1f%%, inside a region "
                  "(any height) %.1f%%; superpixels measured %zu default %zu rejected invalid %zu normal %zu label %zu, "
                  "seeds %zu segments %zu dropped %zu; regions %zu (%zu crease cuts)\n",
                  pc(valid), pc(measured), pc(segmented), pc(xy_in), st.measured, st.default_ground,
                  st.rejected_invalid, st.rejected_normal, st.rejected_label, st.seeds, st.segments, st.dropped_pixels,
                  static_cast<std::size_t>(regions->count), cr.stats().crease_clips);
    }
    pool(f.sp, qs, f.sp_area);
    pool(f.em, qe, f.em_area);
    const std::string stem = tt::artifact_dir() + "/sim_" + world + "_x" + std::to_string(static_cast<int>(std::lround(100 * base.translation.x())));
    tt::write_superpixels_png(stem + "_superpixels.png", sp, *regions);
    tt::write_elevation_png(stem + "_elevation_map.png", em, seg, *em_regions);
    ++next;
  }
  EXPECT_EQ(next, checkpoints.size()) << world;
  return f;
}

void report(const Figures& f) {
  char buf[512];
  for (int k = 0; k < 2; ++k) {
    const tt::Quality& q = k == 0 ? f.sp : f.em;
    const double disc = (k == 0 ? f.sp_disc_cov : f.em_disc_cov) / static_cast<double>(std::max<std::size_t>(1, f.disc_samples));
    std::snprintf(buf, sizeof buf, "| sim %s | %s | %zu | %.2f %% | %.2f %% | %zu | %.1f %% | %.1f %% |\n", f.world.c_str(),
                  k == 0 ? "superpixels" : "elevation map", q.scored, 100.0 * q.purity, 100.0 * q.min_purity, q.spanning,
                  100.0 * q.coverage, 100.0 * disc);
    std::printf("[regions-sim] %s", buf);
    std::ofstream(tt::artifact_dir() + "/quality_sim.md", std::ios::app) << buf;
  }
}

// The figures.
void expect_figures(const Figures& f) {
  EXPECT_GT(f.sp.scored, 0u) << f.world;
  EXPECT_GE(f.sp.purity, 0.98) << f.world;
  EXPECT_GE(f.sp.min_purity, 0.98) << f.world;  // every region
  EXPECT_EQ(f.sp.spanning, 0u) << f.world;      // no region spans two steps / stones
  EXPECT_GE(f.sp.coverage, 0.80) << f.world;
  EXPECT_GT(f.em.scored, 0u) << f.world;              // the baseline ran on the same frames (reported)
}

// The paper's finding (Sec. VIII-B, the stepping stones): the elevation map's regions merge
// neighbouring stones into one surface, where the superpixels keep each stone apart. Measured on
// the same frames with the same purity code (ramped stones: EM purity 27 %, 11 regions spanning
// two surfaces; sparse stones: 77 %, 4; superpixels 100 %, none).
void expect_elevation_map_merges_stones(const Figures& f) {
  EXPECT_GT(f.em.spanning, 0u) << f.world << ": some elevation-map region spans two stones";
  EXPECT_LT(f.em.purity, 0.9) << f.world;
  EXPECT_GT(f.sp.purity, f.em.purity + 0.1) << f.world;
}

TEST(RegionQualitySim, Stairs) {
  const Figures f = walk("stairs", {0.3, 1.1, 1.9});
  report(f);
  expect_figures(f);
}

TEST(RegionQualitySim, RampedSteppingStones) {
  const Figures f = walk("ramped_stepping_stones", {1.0, 1.7, 2.4});
  report(f);
  // The 9 deg crease where the ramp meets its landing (x 1.53 m): without the regions' crease cut
  // (RegionsConfig::crease_deg) two regions at the landing's corners straddled it (95.4 % and
  // 95.7 % within 2 cm of the landing, the rest of the ramp only).
  expect_figures(f);
  expect_elevation_map_merges_stones(f);
}

TEST(RegionQualitySim, SparseSteppingStones) {
  const Figures f = walk("sparse_stepping_stones", {0.4, 1.2, 1.9});
  report(f);
  expect_figures(f);
  expect_elevation_map_merges_stones(f);
}

TEST(RegionQualitySim, Flat) {
  const Figures f = walk("flat", {0.6, 1.4, 2.2});
  report(f);
  expect_figures(f);
}

TEST(RegionQualitySim, Ramp) {
  const Figures f = walk("ramp", {0.6, 1.4, 2.2});
  report(f);
  expect_figures(f);
}

// ---------------------------------------------------------------- warm start

// Standing still on a static world through the real egocan: the base sways a little (2 mm, 0.2
// deg, slow sinusoids, known to the pipeline like any base motion) while the camera's noisy
// frames (30 Hz) keep updating the egocan; every published floor feeds a cold-started and a
// warm-started superpixel pipeline. Region jitter: the mean centroid motion between consecutive
// updates of regions matched by nearest centroid (< 5 cm), after a 0.5 s warm-up.
struct SimJitter {
  double mean_mm = 0;
  std::size_t matched = 0;
  double sum = 0;
  void add(const msg::PlanarRegions& prev, const msg::PlanarRegions& cur) {
    for (std::size_t i = 0; i < cur.count; ++i) {
      const auto& a = cur.regions[i].world_T_region.translation;
      double best = kInf;
      for (std::size_t k = 0; k < prev.count; ++k) {
        const auto& c = prev.regions[k].world_T_region.translation;
        best = std::min(best, std::hypot(a[0] - c[0], a[1] - c[1], a[2] - c[2]));
      }
      if (best < 0.05) {
        sum += best;
        ++matched;
      }
    }
    mean_mm = 1000.0 * sum / static_cast<double>(std::max<std::size_t>(1, matched));
  }
};

TEST(WarmStartSim, HalvesRegionJitterStandingStill) {
  for (const std::string world : {"stairs", "sparse_stepping_stones"}) {
    sf::SimWorld w("go2", world);
    const Truth truth(w);
    RegionSettings settings{};
    settings.superpixels.region_normal_deg = 20.0f;  // as walk()
    settings.superpixels.default_ground_radius = 0.3f;
    EgocanSettings es{};
    EgocanPipeline pipe(es, w.base_T_camera());
    SuperpixelsConfig cold_cfg = settings.superpixels, warm_cfg = settings.superpixels;
    cold_cfg.warm_start = false;
    warm_cfg.warm_start = true;
    Superpixels sp_cold(cold_cfg), sp_warm(warm_cfg);
    ConvexRegions cr(settings.regions);
    auto raw = std::make_unique<msg::DepthImage>();
    auto labels = std::make_unique<msg::LabelImage>();
    auto floor = std::make_unique<msg::EgocanFloorImage>();
    std::array<std::unique_ptr<msg::PlanarRegions>, 2> prev, cur;
    for (auto& p : prev) p = std::make_unique<msg::PlanarRegions>();
    for (auto& p : cur) p = std::make_unique<msg::PlanarRegions>();
    SimJitter jit[2];
    const double x0 = w.world().start.x, y0 = w.world().start.y;
    const int per_frame = static_cast<int>(std::lround(kPropagateHz / kFrameHz));
    const int frames = 48, warmup = 15;
    math::Pose base;
    for (int j = 0; j <= frames * per_frame; ++j) {
      const double t = j / kPropagateHz;
      base = w.base_at(x0, y0, 0.0);
      base.translation += 0.002 * Eigen::Vector3d(std::sin(4.4 * t), std::sin(5.7 * t + 1.0), std::sin(3.1 * t + 2.0));
      base.rotation = base.rotation * math::quat_from_rpy(0.0035 * std::sin(3.7 * t), 0.0035 * std::sin(4.9 * t + 0.5), 0.0);
      msg::BaseState bs;
      bs.valid = true;
      bs.t_sample = from_seconds(t);
      bs.world_T_base = msg::to_data(base);
      pipe.on_base_state(bs);
      if (j % per_frame != 0) continue;
      const int f = j / per_frame;
      const math::Pose cam = base * w.base_T_camera();
      w.render(cam, true, static_cast<std::uint64_t>(5000 + j), *raw, labels.get(), bs.t_sample);
      pipe.on_depth_frame(*raw, labels.get());
      pipe.publish_floor(*floor);
      for (int k = 0; k < 2; ++k) {
        Superpixels& sp = k == 0 ? sp_cold : sp_warm;
        if (f == 0) sp.set_default_ground(w.height_at(base.translation.x(), base.translation.y()), cam.translation.x(), cam.translation.y());
        sp.update(*floor);
        cr.convexify(sp, *cur[static_cast<std::size_t>(k)]);
        if (f > warmup) jit[k].add(*prev[static_cast<std::size_t>(k)], *cur[static_cast<std::size_t>(k)]);
        std::swap(prev[static_cast<std::size_t>(k)], cur[static_cast<std::size_t>(k)]);
      }
    }
    const tt::EvalOptions eo;
    const tt::Quality q_cold = evaluate(truth, *prev[0], base, {}, eo);
    const tt::Quality q_warm = evaluate(truth, *prev[1], base, {}, eo);
    std::printf("[regions-sim] warm start, %s standing still: region jitter cold %.2f mm (%zu matched), warm %.2f mm "
                "(%zu matched); purity %.2f %% (min %.2f %%) / %.2f %% (min %.2f %%)\n",
                world.c_str(), jit[0].mean_mm, jit[0].matched, jit[1].mean_mm, jit[1].matched, 100 * q_cold.purity,
                100 * q_cold.min_purity, 100 * q_warm.purity, 100 * q_warm.min_purity);
    std::ofstream(tt::artifact_dir() + "/jitter_sim.md", std::ios::app)
        << "| sim " << world << " | " << jit[0].mean_mm << " | " << jit[1].mean_mm << " |\n";
    EXPECT_LE(jit[1].mean_mm, 0.5 * jit[0].mean_mm) << world;
    EXPECT_GT(jit[1].matched, 20u * static_cast<std::size_t>(frames - warmup)) << world;
    EXPECT_GE(q_warm.min_purity, 0.98) << world;
    EXPECT_EQ(q_warm.spanning, 0u) << world;
  }
}

}  // namespace
}  // namespace quadpips::perception
