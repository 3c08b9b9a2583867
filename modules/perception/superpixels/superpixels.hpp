#pragma once
// Superpixel oversegmentation of the egocan floor image I_low (paper Sec. IV-D).
//
//   1. Health check (IV-D1): a pixel is kept when it holds a point (floor_flags::kValid) with
//      |y| in (0, max_abs_y], a finite normal whose upward component n . (-e_y) >= min_normal_up
//      (the paper's text says 0.5, the authors' code 0.9 on |n . e_y|) and a steppable label.
//   2. Preprocessing (IV-D2): a pixel never observed (no floor_flags::kObserved) takes the default
//      ground, the floor the robot starts on (a world plane, so it stays put as E moves); a pixel
//      observed but rejected by the health check stays empty (docs/architecture.md s.5). The paper
//      assumes the start floor everywhere not yet seen; once the robot has left it, that invents
//      floor beside it (over a pit, say), so the fill is limited to default_ground_radius around
//      the start (0: unlimited, the paper).
//   3. Sparse multi-channel SLIC (IV-D3): seeds on a grid of step s = sqrt(n_low / k_des), each
//      moved to the centroid of the valid pixels of its s/4 x s/4 neighbourhood; then n_iter rounds
//      of (assign every valid pixel of the 2s x 2s window around each centre to the centre of least
//          d_total = w_n d_n / d_n^max + w_p d_p / d_p^max + w_w d_w / d_w^max + w_c d_c / d_c^max,
//          d_n = 1 - n_k . n_i, d_p = |(p_k - p_i) . n_k|, d_w = ||p_k - p_i||,
//          d_c = ||r_k - r_i|| in pixels of r_low (erratum: the paper prints u_lower),
//       then move each centre to the centroid of its pixels and refit its plane by RANSAC).
//      RANSAC fits y = a x + b + c z (the authors' model; y is down in E) by least squares on
//      `ransac_samples` random pixels per hypothesis, scores hypotheses on up to `ransac_eval`
//      pixels of the cluster (a fixed stride subset), stops early once the best inlier ratio w
//      makes more draws pointless (N = log(1 - confidence) / log(1 - w^samples), at most
//      ransac_iterations) and refits the best on all its inliers. The random stream is seeded
//      per (cluster, round): the output depends on the input only.
//   4. Segments (SLIC's connectivity enforcement, adapted to sparse images): a cluster keeps only
//      the pixels within region_inlier of its plane and region_normal_deg of its normal; each
//      4-connected piece of at least min_support pixels becomes one segment with its own
//      least-squares plane. So no segment bridges a gap, a step or a crease the clustering
//      straddled; the convex regions (perception/regions) are built from these segments.
//   Warm start (the paper's future work, Sec. IX, for jitter and speed): the previous update's
//   clusters, moved by T_move = E_now^-1 E_prev (from the two images' world_T_egocan), seed the
//   next update (two closer than s/2 are one); a grid cell whose centre has no carried centre
//   within 0.75 s gets a grid seed (new ground entering the image); warm_n_iter rounds follow.
//   In those rounds a pixel's previous cluster is sticky: each pixel's point is moved back by
//   T_move^-1 into the previous image, and the cluster that held that pixel there (if it was
//   carried over) has the spatial terms of d_total (d_w, d_c) scaled by (1 - warm_hysteresis):
//   between coplanar neighbours the previous cluster wins near-ties, while the plane and normal
//   terms still decide between surfaces. Without it, the sensor's noise redraws every boundary at
//   each update and the regions jitter nearly as much as cold-started.
//
// Pixel geometry (egocan convention): pixel (u, v) covers [u, u+1) x [v, v+1); its centre ray in E
// is r = ((u + 0.5 - w/2) / f_low, 1, (v + 0.5 - w/2) / f_low) and its point is p = |y| r.
//
// Every buffer is sized in the constructor for msg::kFloorMaxSize^2 pixels; update() allocates
// nothing, throws nothing and runs a bounded number of steps.
#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "common/clock.hpp"
#include "common/math/se3.hpp"
#include "common/msg/messages.hpp"

namespace quadpips::config {
class Node;
}

namespace quadpips::perception {

struct SuperpixelsConfig {
  // --- health check (Sec. IV-D1)
  float max_abs_y = 1.0f;         // m; kept: |y| in (0, max_abs_y]
  float min_normal_up = 0.9f;     // kept: n . (0, -1, 0) >= this (paper 0.5, authors 0.9)
  bool accept_unknown_label = false;  // the paper removes every non-steppable label
  // --- preprocessing (Sec. IV-D2)
  bool default_ground = true;     // fill never-observed pixels with the start floor
  float default_ground_depth = 0.337f;  // m below the camera at the first update (Go2 standing)
  float default_ground_radius = 1.0f;   // m around the start (world xy) it is assumed; 0: anywhere
  // With the start stance known (StartFloor): the floor is assumed within the farthest foot's
  // distance from the base plus this (m); the robot's own size sets the fill, not a constant.
  float default_ground_margin = 0.25f;
  // --- SLIC (Sec. IV-D3), defaults of PARAMETERS.md "Superpixels"
  int k_des = 175;
  int n_iter = 5;
  float w_n = 25.0f, w_p = 100.0f, w_w = 25.0f, w_c = 0.0f;
  float d_n_max = 2.0f;
  float d_p_max = 1.0471976f;     // the authors use v_fov in radians (60 deg) for d_p and d_w
  float d_w_max = 1.0471976f;
  float d_c_max = 0.0f;           // 0: sqrt(2) s
  // --- RANSAC plane refit
  int ransac_iterations = 25;
  int ransac_samples = 10;
  int ransac_eval = 64;           // pixels each hypothesis is scored on (0: all)
  float ransac_inlier = 0.01f;    // m, |y - (a x + b + c z)|
  float ransac_confidence = 0.99f;  // adaptive stop (0: always ransac_iterations)
  std::uint32_t seed = 1;
  // --- segments
  float region_inlier = 0.02f;    // m, distance to the cluster plane
  float region_normal_deg = 8.0f; // deg, angle to the cluster normal
  int min_support = 12;           // pixels per segment
  // --- warm start
  bool warm_start = true;         // false: every update from the grid (the paper)
  int warm_n_iter = 2;
  float warm_hysteresis = 0.2f;   // previous cluster's d_w, d_c terms scaled by 1 - this (0: off)
};

// Reads a `superpixels:` map (keys in config/README-regions.md); missing keys keep the defaults.
// Throws config::ConfigError naming file, line, key and expectation.
SuperpixelsConfig superpixels_config_from_yaml(const config::Node& map);

// What the health check and preprocessing made of a pixel.
enum class FloorPixel : std::uint8_t {
  kNoPoint = 0,        // no point, or a point the health check rejected
  kMeasured = 1,       // a point that passed the health check
  kDefaultGround = 2,  // never observed: the start floor (preprocessing)
};

// One SLIC cluster or one segment, in the egocan frame E of the update.
struct SuperpixelCluster {
  float u = 0, v = 0;                        // pixel centroid (continuous image coordinates)
  Eigen::Vector3f p = Eigen::Vector3f::Zero();  // point of the plane at the centroid, E
  Eigen::Vector3f n = Eigen::Vector3f::Zero();  // unit plane normal, E, toward the camera (up)
  std::uint32_t support = 0;                 // pixels
  // Segments only:
  std::uint32_t measured = 0;                // pixels measured (the rest default ground)
  std::int32_t cluster = -1;                 // the SLIC cluster it came from
  std::int16_t u_min = 0, u_max = 0, v_min = 0, v_max = 0;  // pixel bounding box (inclusive)
};

// The start floor from the start stance (Sec. IV-D2's "floor the robot stands on"): the plane
// z = height under the feet (mean foot centre height less the foot radius), assumed within
// `radius` of the base (the farthest foot plus the margin). Sized by the robot, so a camera that
// cannot see its own front feet (ANYmal C) still gets the floor under the whole stance.
struct StartFloor {
  double height = 0.0;     // world z
  double x = 0.0, y = 0.0; // world xy of the centre (the base)
  double radius = 0.0;     // m
};
StartFloor start_floor(const msg::BaseState& state, double foot_radius, double margin);

class Superpixels {
 public:
  // Upper bounds of the preallocated arrays.
  static constexpr std::size_t kMaxClusters = 512;
  static constexpr std::size_t kMaxSegments = msg::kMaxRegions;

  explicit Superpixels(const SuperpixelsConfig& cfg);
  Superpixels(const Superpixels&) = delete;
  Superpixels& operator=(const Superpixels&) = delete;
  ~Superpixels();

  // The start floor as a world plane z = height (normal up) around world (x, y). Without a call,
  // the first update takes it default_ground_depth below the camera, around the camera.
  void set_default_ground(double world_z, double x, double y);
  // The same from the start stance, with its own radius (StartFloor).
  void set_default_ground(const StartFloor& floor);
  bool has_default_ground() const { return have_ground_; }
  // Forgets the warm-start state and the default ground.
  void reset();

  // One update on a floor image (size <= msg::kFloorMaxSize; size 0 yields no segment).
  void update(const msg::EgocanFloorImage& floor);

  // --- the last update's results (valid until the next update) ---
  int size() const { return size_; }
  double f_low() const { return f_low_; }
  TimeNs t_sample() const { return t_sample_; }
  const math::Pose& world_T_egocan() const { return world_T_egocan_; }
  float grid_step() const { return step_; }                 // s_low, pixels
  std::size_t cluster_count() const { return n_clusters_; }  // SLIC clusters (incl. inactive)
  const SuperpixelCluster& cluster(std::size_t k) const { return clusters_[k]; }
  bool cluster_active(std::size_t k) const { return active_[k] != 0; }
  std::size_t segment_count() const { return n_segments_; }
  const SuperpixelCluster& segment(std::size_t k) const { return segments_[k]; }

  // Per pixel (row-major size x size): state, point and normal in E (meaningful where state is
  // not kNoPoint), the SLIC cluster (-1 none) and the segment (-1 none).
  const FloorPixel* state() const { return state_.get(); }
  Eigen::Vector3f point(std::size_t i) const { return {px_[i], py_[i], pz_[i]}; }
  Eigen::Vector3f normal(std::size_t i) const { return {nx_[i], ny_[i], nz_[i]}; }
  // The point of a pixel the health check rejected for its normal or its label (a riser, a
  // peg's side, an unsteppable surface): false where the pixel is kept or holds no valid point.
  // Edges beside such terrain are walls to the regions.
  bool rejected_point(std::size_t i, Eigen::Vector3f& p) const;
  const std::int32_t* cluster_labels() const { return label_.get(); }
  const std::int16_t* segment_labels() const { return seg_label_.get(); }
  // The centre ray of pixel (u, v) (continuous coordinates: pass u + 0.5 for the centre).
  Eigen::Vector3f ray(float fu, float fv) const;
  // Pixel of a point in E (false when it is not below the camera or off the image).
  bool project(const Eigen::Vector3f& p, float& fu, float& fv) const;

  struct Stats {
    std::size_t measured = 0;          // pixels kept by the health check
    std::size_t default_ground = 0;    // pixels filled by preprocessing
    std::size_t rejected_invalid = 0;  // observed, no point or |y| out of range
    std::size_t rejected_normal = 0;   // unstable normal
    std::size_t rejected_label = 0;    // not steppable
    std::size_t seeds = 0;             // active clusters after seeding
    std::size_t warm_seeds = 0;        // of which carried over from the previous update
    std::size_t segments = 0;
    std::size_t dropped_pixels = 0;    // assigned pixels left out of every segment
  };
  const Stats& stats() const { return stats_; }
  const SuperpixelsConfig& config() const { return cfg_; }

 private:
  void health_check(const msg::EgocanFloorImage& floor);
  void seed_grid_cell(int gx, int gy, int n_grid);
  bool refine_seed(float cu, float cv, SuperpixelCluster& c) const;
  void seed_warm(const math::Pose& T_move);
  void assign(bool sticky);
  void sticky_labels(const math::Pose& T_move);
  void update_clusters(std::uint32_t round);
  void fit_plane_ransac(std::size_t k, std::size_t m, std::uint32_t round);
  void extract_segments();

  SuperpixelsConfig cfg_;
  int size_ = 0;
  double f_low_ = 0;
  float step_ = 0;
  TimeNs t_sample_ = 0;
  math::Pose world_T_egocan_{};
  bool have_ground_ = false;
  double ground_z_ = 0, ground_x_ = 0, ground_y_ = 0;
  float ground_radius_ = -1.0f;  // < 0: cfg_.default_ground_radius
  std::uint64_t update_count_ = 0;

  // Per pixel.
  std::unique_ptr<FloorPixel[]> state_;
  std::unique_ptr<float[]> px_, py_, pz_, nx_, ny_, nz_;
  std::unique_ptr<float[]> rejected_y_;  // |y| of a rejected valid point, NaN elsewhere
  std::unique_ptr<std::int32_t[]> label_;
  std::unique_ptr<std::int32_t[]> prev_label_;  // the previous update's labels (warm start)
  std::unique_ptr<std::int32_t[]> sticky_;      // per pixel: the carried cluster that held it, -1
  std::unique_ptr<std::int16_t[]> seg_label_;
  std::unique_ptr<std::int32_t[]> stack_;    // flood fill
  std::unique_ptr<float[]> gx_, gy_, gz_;    // points grouped by cluster (offset_)
  static constexpr std::size_t kEvalMax = 256;
  std::array<float, kEvalMax> ex_{}, ey_{}, ez_{};  // RANSAC scoring subset
  struct Acc {
    double su = 0, sv = 0;
  };
  std::unique_ptr<Acc[]> acc_;               // per cluster
  std::unique_ptr<float[]> plane_;           // per cluster: n, n . p
  std::unique_ptr<std::int16_t[]> row_lo_, row_hi_;  // per row: span of non-empty pixels
  // Segment labelling: row runs of one cluster's inliers, union-find over them.
  struct Run {
    std::int16_t v = 0, u0 = 0, u1 = 0, label = -1;
    std::int32_t parent = 0, size = 0, segment = -1;
  };
  std::unique_ptr<Run[]> runs_;
  struct SegAcc;
  std::unique_ptr<SegAcc[]> seg_acc_;
  // Per cluster.
  std::unique_ptr<SuperpixelCluster[]> clusters_;
  std::unique_ptr<std::uint8_t[]> active_;
  std::unique_ptr<std::int32_t[]> offset_;   // kMaxClusters + 1
  std::size_t n_clusters_ = 0;
  // Previous update (warm start).
  std::unique_ptr<SuperpixelCluster[]> prev_;
  std::size_t n_prev_ = 0;
  std::unique_ptr<std::int32_t[]> prev_src_;  // prev_[j] was cluster prev_src_[j] of its update
  std::unique_ptr<std::int32_t[]> remap_;     // previous cluster -> this update's (-1 dropped)
  int prev_size_ = 0;
  double prev_f_low_ = 1;
  math::Pose prev_world_T_egocan_{};
  bool have_prev_ = false;
  // Segments.
  std::unique_ptr<SuperpixelCluster[]> segments_;
  std::size_t n_segments_ = 0;

  Stats stats_{};
};

}  // namespace quadpips::perception
