#pragma once
// The legged egocan (paper Sec. III "Egocan Representation", Sec. IV-C): an egocylinder I_cyl plus
// a lower cap I_low (the egocan floor image) and an upper cap I_up around the robot, each pixel
// holding one point with its depth, normal (3) and steppability label: the 5-channel image.
//
// Frame E (docs/architecture.md s.4): origin at the camera centre, y along gravity (down), z the
// camera's forward direction projected on the horizontal, x right. It follows the camera's
// position and heading; T_move = E_new_T_E_old is its motion between two updates.
//
// Projections (with the errata of docs/architecture.md s.5), for a point p = (x, y, z) in E:
//   cylinder:  rho = sqrt(x^2 + z^2), theta = atan2(z, x),
//              u = f_cyl theta + w_cyl / 2          f_cyl = w_cyl / (2 pi)  (the paper's
//              v = f_v y / rho + h_cyl / 2          cot(2 pi / w_cyl), made exact)
//              f_v = (h_cyl / 2) / tan(v_fov / 2): rows span elevations -v_fov/2 .. +v_fov/2.
//   caps:      a point outside the band goes to I_low when y > 0, else to I_up:
//              u = f_low x / |y| + w_cap / 2, v = f_low z / |y| + w_cap / 2,
//              f_low = v_fov w_cap / 4 (v_fov in rad) unless configured; the cap must cover the
//              whole region below the band (checked at start-up).
// The key that decides which point keeps a pixel is the range rho on the cylinder and |y| on the
// caps (nearest wins). Within one inserted frame nearest wins; a new frame's point replaces older
// content of its pixel (newest_wins, default) since it is a fresher look at the same ray.
//
// Attrition (the paper: the back of the floor image thins out as points are forward-warped).
// The paper's image keeps one depth per pixel and re-derives the point from the pixel centre at
// every propagation: every step re-quantises (up to half a pixel per step: a 0.64 px step at
// 150 Hz becomes 1 px, a 0.4 px one none), so content drifts. Here (kSubpixel, kSplat) each pixel
// keeps its exact point, moved exactly; inserted cap points start on their pixel's centre ray
// (a regular grid, which translation maps one to one). Exact points collide and leave gaps as
// the frame yaws and bobs; kSplat keeps them: a point that loses its pixel to one of the same
// surface (keys within same_surface, relative) moves to the free 8-neighbour nearest its true
// position or, on a cap with none free, stays as its pixel's second point; and publication splats
// points into one-pixel gaps (the gap's centre ray meets the nearest neighbouring point's tangent
// plane, within 1.5 px; the stored points are untouched). kOff reproduces the paper's image.
//
// Steppability labels arrive asynchronously (issue 8: inference at 5 Hz, frames at 30 Hz). A
// fresher point without a label (kUnknown) that replaces a pixel's point of the same surface
// (keys within same_surface) keeps the pixel's label, as it keeps its normal; a point of another
// surface (an object moved in) starts unknown. apply_labels() later places the labels of an
// already inserted, older frame with that frame's own pose: each stored point is projected into
// the labelled frame and takes the label of the pixel there whose depth agrees with it (within
// label_tolerance); points are never moved, added or removed (see apply_labels).
//
// Floor pixels carry "observed": the camera's frustum has covered the pixel's ray (at the
// pixel's depth, or at the reference floor depth when empty) since the pixel entered the cap, or
// the pixel holds a point. A never-observed pixel may be filled with default ground downstream;
// an observed empty one may not (docs/architecture.md s.5).
//
// Everything is preallocated in the constructor; insert, propagate and publish are single-
// threaded, bounded and allocation-free.
#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>

#include "common/clock.hpp"
#include "common/math/se3.hpp"
#include "common/msg/messages.hpp"
#include "common/msg/pose.hpp"
#include "perception/normals/normals.hpp"

namespace quadpips::config {
class Node;
}

namespace quadpips::perception {

enum class AttritionFix : std::uint8_t {
  kOff = 0,   // the paper's image: depth per pixel, re-quantised at every propagation
  kSubpixel,  // exact point per pixel
  kSplat,     // exact point per pixel, colliding points of one surface move to a free neighbour
};

struct EgocanConfig {
  int cylinder_width = 256;
  int cylinder_height = 120;
  int cap_size = 256;                   // w_cap = h_cap, at most msg::kFloorMaxSize
  double v_fov = 60.0 * M_PI / 180.0;   // rad, vertical extent of the cylinder band (45..90 deg)
  double f_low = 0.0;                   // px per unit x/|y|; 0: the paper's v_fov * cap_size / 4
  bool upper_cap = true;
  AttritionFix attrition_fix = AttritionFix::kSplat;
  float same_surface = 0.03f;           // relative key difference: one surface (kSplat)
  bool newest_wins = true;
  float reference_floor_depth = 0.34f;  // m below the camera, for empty floor pixels, until measured
  float label_tolerance = 0.03f;        // apply_labels: relative depth agreement with the labelled frame

  double resolved_f_low() const { return f_low > 0.0 ? f_low : v_fov * cap_size / 4.0; }
};

// Every setting of the egocan task: the `egocan:` map of config/perception.yaml.
struct EgocanSettings {
  DepthConditioningConfig depth;
  NormalsConfig normals;
  EgocanConfig egocan;
  double propagate_rate_hz = 200.0;  // >= 150 (paper)
  double label_max_age_s = 0.5;      // older labelled frames are not applied (EgocanPipeline)
};

// Reads an `egocan:` map (keys in config/README-perception.md); missing keys keep the defaults
// (PARAMETERS.md "Egocan"). Throws config::ConfigError naming file, line, key and expectation.
EgocanSettings egocan_settings_from_yaml(const config::Node& egocan_map);
// Reads the `egocan` key of a file (config/perception.yaml).
EgocanSettings load_egocan_settings(const std::string& path);

enum class Surface : std::uint8_t { kCylinder = 0, kLowerCap = 1, kUpperCap = 2 };

// One stored point.
struct EgocanPixel {
  std::array<float, 3> p;  // position in E, m
  std::array<float, 3> n;  // unit normal in E (NaN when unknown)
  std::uint8_t label;      // msg::Steppability
};

inline constexpr float kEmpty = std::numeric_limits<float>::infinity();

// Read-only view of one surface, row-major width x height. key: range (cylinder) or |y| (caps),
// kEmpty where the pixel holds no point; pixel[i] is meaningful only where key[i] is finite.
struct SurfaceView {
  int width = 0;
  int height = 0;
  const float* key = nullptr;
  const EgocanPixel* pixel = nullptr;
  bool valid(std::size_t i) const { return key[i] < kEmpty; }
};

class LeggedEgocan {
 public:
  explicit LeggedEgocan(const EgocanConfig& cfg);
  LeggedEgocan(const LeggedEgocan&) = delete;
  LeggedEgocan& operator=(const LeggedEgocan&) = delete;
  ~LeggedEgocan();

  // The gravity-aligned egocan frame at a camera pose: same origin, heading of the optical axis.
  static math::Pose egocan_frame(const math::Pose& world_T_camera);

  // Empties every image and sets E.
  void reset(const math::Pose& world_T_egocan, TimeNs t);
  bool initialized() const;

  // Moves every stored point (and rotates its normal) into the new frame E' (paper eq. 3,
  // T_move = E'_T_E = world_T_egocan_new^-1 world_T_egocan). The first call only sets E.
  void propagate(const math::Pose& world_T_egocan_new, TimeNs t);
  void propagate_by(const math::Pose& T_move, TimeNs t);

  // Inserts a conditioned depth frame (NaN = invalid) with its normals (camera frame; nullptr:
  // unknown) and labels (any resolution, nearest sample; nullptr: kUnknown), taken at
  // world_T_camera, into the current frame E. The first call also sets E from the camera. A new
  // point without a normal or label keeps its pixel's when it replaces a point of the same surface.
  void insert(const msg::DepthImage& depth, const NormalImage* normals,
              const msg::LabelImage* labels, const math::Pose& world_T_camera);

  // Places the labels of an older, already inserted frame (depth: the frame as labelled, any
  // resolution; labels: any resolution, nearest sample; world_T_camera: that frame's own pose).
  // Every stored point (all three images, and the caps' second points) is projected into the
  // labelled frame; among the (up to) four pixels around its projection, the valid one whose
  // depth is nearest to the point's depth gives its label when the two agree within
  // label_tolerance (relative) and the label is known. Points the frame did not see, or saw
  // occluded by something else, keep their labels. Never moves, adds or removes a point.
  // Returns the number of points labelled (also last_stats().labelled).
  std::size_t apply_labels(const msg::DepthImage& depth, const msg::LabelImage& labels,
                           const math::Pose& world_T_camera);
  // The same from the steppability task's message payload (depth, labels and pose in one).
  std::size_t apply_labels(const msg::StepLabelFrame& frame);

  // I_low with observed / valid flags and E's pose; |y| and normal are NaN where not valid.
  // (Non-const: brings the lazily warped observed mask up to date.)
  void publish_floor(msg::EgocanFloorImage& out);

  // Geometry, for tests and viewers.
  struct Projection {
    Surface surface = Surface::kCylinder;
    int u = 0, v = 0;        // pixel
    float fu = 0, fv = 0;    // continuous image coordinates (pixel u covers [u, u+1))
    float key = 0;
  };
  bool project(const Eigen::Vector3f& p_E, Projection& out) const;
  // The point on the ray through image coordinates (fu, fv) of a surface at the given key.
  Eigen::Vector3f unproject(Surface s, float fu, float fv, float key) const;

  SurfaceView surface(Surface s) const;
  const std::uint8_t* floor_observed();  // cap_size^2, 1 = observed (brought up to date)
  std::size_t valid_count(Surface s) const;
  const math::Pose& world_T_egocan() const;
  TimeNs t_sample() const;
  const EgocanConfig& config() const;
  float reference_floor_depth() const;

  struct Stats {
    std::size_t inserted = 0;       // depth pixels written by the last insert
    std::size_t moved = 0;          // points the last propagation kept
    std::size_t left_images = 0;    // points it lost off every image
    std::size_t collided = 0;       // points it lost to a nearer point on their pixel
    std::size_t splatted = 0;       // points it kept as second points or in a free neighbour (kSplat)
    std::size_t labelled = 0;       // points the last apply_labels labelled (propagate resets)
    std::size_t label_tested = 0;   // points it projected into the labelled frame's view
  };
  const Stats& last_stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};


// The egocan task's whole chain, ready for the executive: per depth frame condition -> normals ->
// insert; per base state (>= 150 Hz) propagate to the camera's current egocan frame; publish
// I_low. Camera extrinsics (base_T_camera) come from the robot YAML (robot::CameraMount).
class EgocanPipeline {
 public:
  EgocanPipeline(const EgocanSettings& settings, const math::Pose& base_T_camera);
  EgocanPipeline(const EgocanPipeline&) = delete;
  EgocanPipeline& operator=(const EgocanPipeline&) = delete;
  ~EgocanPipeline();

  // A raw frame (its world_T_camera set from the estimate at t_sample) and the latest labels.
  void on_depth_frame(const msg::DepthImage& raw, const msg::LabelImage* labels = nullptr);
  void on_base_state(const msg::BaseState& state);
  // Labels of an older frame from the steppability task: applied with the frame's own pose unless
  // the frame is older than label_max_age_s at the egocan's current time (returns false: nothing
  // applied, its points keep what they have).
  bool on_step_labels(const msg::StepLabelFrame& frame);
  void publish_floor(msg::EgocanFloorImage& out) { egocan_.publish_floor(out); }

  LeggedEgocan& egocan() { return egocan_; }
  const LeggedEgocan& egocan() const { return egocan_; }
  const msg::DepthImage& conditioned() const { return *depth_; }
  const NormalImage& normals() const { return *normals_; }
  const EgocanSettings& settings() const { return settings_; }

 private:
  EgocanSettings settings_;
  math::Pose base_T_camera_;
  DepthConditioner conditioner_;
  NormalEstimator estimator_;
  LeggedEgocan egocan_;
  std::unique_ptr<msg::DepthImage> depth_;
  std::unique_ptr<NormalImage> normals_;
};

}  // namespace quadpips::perception
