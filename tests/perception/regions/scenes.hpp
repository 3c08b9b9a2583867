#pragma once
// Test support for the region rooms (superpixels, regions, elevation map): analytic terrain made
// of boxes and upright cylinders, exact ray casting against it, and from it
//   - an ideal egocan floor image I_low (what the egocan would hold after the robot walked the
//     given approach: each pixel's ray from the camera centre, nearest surface, true |y| and
//     normal, observed where one of the approach's depth frames saw the point),
//   - depth frames (the D435 model, for the elevation map),
//   - the evaluation: purity and spanning of regions and coverage of the true steppable area.
// Until the MuJoCo simulation (sim_stub) exposes its exact world, this analytic scene is "the
// simulator's exact scene" of the regions tests. Not a real-time path: allocates freely.
#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "common/math/se3.hpp"
#include "common/msg/messages.hpp"

namespace quadpips::testing::terrain {

enum class Kind : std::uint8_t { kBox, kCylinder };

struct Solid {
  Kind kind = Kind::kBox;
  math::Pose world_T_solid;  // box: centre and axes; cylinder: axis centre, upright
  Eigen::Vector3d half = Eigen::Vector3d::Zero();  // box half extents; cylinder (r, r, half height)
  msg::Steppability top_label = msg::Steppability::kSteppable;
  bool terrain = true;  // false: not a terrain element (a pit floor)
  std::string name;
};

struct Hit {
  double t = 0;                                  // along o + t dir
  Eigen::Vector3d n = Eigen::Vector3d::Zero();   // unit world normal of the face hit
  int solid = -1;
  bool top = false;                              // the solid's top face (else a side or bottom)
};

class Scene {
 public:
  std::string name;

  int add_box(const Eigen::Vector3d& centre, const Eigen::Vector3d& half, double yaw = 0.0,
              double pitch = 0.0, msg::Steppability label = msg::Steppability::kSteppable,
              const std::string& solid_name = "");
  int add_cylinder(double x, double y, double z_bottom, double z_top, double radius,
                   msg::Steppability label = msg::Steppability::kSteppable,
                   const std::string& solid_name = "");
  Solid& solid(int k) { return solids_[static_cast<std::size_t>(k)]; }
  const std::vector<Solid>& solids() const { return solids_; }
  void build();  // the ray-casting grid; call after the last add

  // Nearest hit of o + t dir with t in (t_min, t_max).
  bool raycast(const Eigen::Vector3d& o, const Eigen::Vector3d& dir, Hit& hit,
               double t_max = 50.0, double t_min = 1e-6) const;
  // Euclidean distance from p to the top face of solid k.
  double top_distance(int k, const Eigen::Vector3d& p) const;
  // The highest top face above or at (x, y) (-inf when none), and which.
  double top_height(double x, double y, int* solid = nullptr) const;
  // Solids whose footprint may contain (x, y) (grid cell plus the large ones).
  void near(double x, double y, std::vector<int>& out) const;

 private:
  bool intersect(int k, const Eigen::Vector3d& o, const Eigen::Vector3d& dir, Hit& hit) const;
  std::vector<Solid> solids_;
  // 2D grid over the small solids' footprints.
  double cell_ = 0.25, gx0_ = 0, gy0_ = 0;
  int gnx_ = 0, gny_ = 0;
  std::vector<std::vector<int>> grid_;
  std::vector<int> large_;
  double z_min_ = 0;
};

// The three scenes of the issue, sized as in PARAMETERS.md "Scenes"; the robot starts at the
// world origin facing +x on flat ground at z = 0. Where PARAMETERS.md leaves a size open:
//   stairs: the first step starts 0.5 m ahead and rises 0.075 m, the others 0.05 m (top 0.525 m);
//   ramped stepping stones: a 0.6 m ramp at 10 deg, then 7 rows of 3 cylinders on a 0.3 m pitch
//     (gaps 0.076 m) whose flat tops continue the ramp's slope (0.053 m per row), over a pit 1 m
//     deep (the pit floor is no terrain element: label non-passable);
//   sparse stepping stones: a seeded random 164 of the 20 x 20 cells of 0.15 m over a 3 m pit.
//     Stones touching each other (8-neighbours) stand at different levels of {-0.09, -0.03,
//     0.03, 0.09} m (the ones touching the ground at +-0.09 m), so that every stone is a support
//     surface of its own and "no region spans two stones" is well defined.
Scene stairs();
Scene ramped_stepping_stones();
Scene sparse_stepping_stones();

// ---------------------------------------------------------------- robot and camera

inline constexpr double kBaseHeight = 0.287;  // Go2 standing (config/robots/go2.yaml)
math::Pose go2_camera(const math::Pose& world_T_base);  // mount (0.28, 0, 0.05), pitch 0.785 down
// E: at the camera, y down (gravity), z the optical axis's heading, x right (docs/architecture.md s.4).
math::Pose egocan_frame(const math::Pose& world_T_camera);
// The base over (x, y): height = highest top within 0.2 m plus kBaseHeight.
math::Pose base_at(const Scene& scene, double x, double y, double yaw);
// Base poses walking straight to `goal` over `length` metres, every `step` metres (goal last).
std::vector<math::Pose> approach(const Scene& scene, const math::Pose& goal, double length, double step);

struct Camera {
  int width = 640, height = 480;
  double fx = 382.6, fy = 382.6, cx = 319.5, cy = 239.5;
  double min_range = 0.1, max_range = 3.0;
  Camera scaled(int factor) const;  // decimated stream
};

// ---------------------------------------------------------------- renderers

struct FloorOptions {
  int size = 256;
  double f_low = 0.0;  // 0: the paper's v_fov w / 4 with v_fov 60 deg
  Camera camera{};     // the depth camera that observed the floor
  bool side_faces_valid = false;  // vertical faces as points (else not valid)
  double reference_floor_depth = 0.337;  // m: the egocan's observed test for empty pixels
  // Noise (jitter tests): |y| Gaussian, normal tilt Gaussian, dropped points.
  double abs_y_sigma = 0.0;
  double normal_sigma_deg = 0.0;
  double dropout = 0.0;
  std::uint64_t seed = 1;
  double resolved_f_low() const;
};

// The floor image at world_T_camera. A pixel is observed (the egocan's flag) when the frustum of
// one of the cameras `seen_from` (world_T_camera of the approach's frames) covered its surface
// point, and holds that point (valid) when one of them saw it unoccluded. TimeNs t is stamped.
void render_floor(const Scene& scene, const math::Pose& world_T_camera,
                  const std::vector<math::Pose>& seen_from, const FloorOptions& opt,
                  msg::EgocanFloorImage& out, TimeNs t = 0);

struct DepthNoise {
  double a = 0.0, b = 0.0;  // sigma = a d^2 + b
  std::uint64_t seed = 1;
};
void render_depth(const Scene& scene, const math::Pose& world_T_camera, const Camera& cam,
                  msg::DepthImage& out, const DepthNoise& noise = {}, TimeNs t = 0);

// True when q lies in camera c's frustum (image bounds, depth range).
bool in_frustum(const math::Pose& world_T_camera, const Camera& cam, const Eigen::Vector3d& q);
// True when camera c sees world point q on solid k (in the frustum, within range, unoccluded).
bool sees(const Scene& scene, const math::Pose& world_T_camera, const Camera& cam,
          const Eigen::Vector3d& q, int solid);

// ---------------------------------------------------------------- evaluation

struct EvalOptions {
  double tolerance = 0.02;   // m, "within 2 cm of a true support surface"
  double radius = 1.0;       // m around the base
  double sample = 0.005;     // m, region sampling step
  double truth_sample = 0.01;  // m, coverage sampling step
  double span_share = 0.02;  // a second surface holding this share of a region: it spans two
};

struct RegionScore {
  std::uint32_t id = 0;
  double area = 0;
  double purity = 0;        // share of samples within tolerance of the dominant surface
  double second = 0;        // share near another surface and not near the dominant one
  int surface = -1;         // dominant solid
  int second_surface = -1;
};

struct Quality {
  std::size_t regions = 0;
  std::size_t scored = 0;       // regions within radius (their centroid)
  double purity = 0;            // area-weighted over the scored regions
  double min_purity = 1;
  double pure_share = 0;        // share of scored regions with purity >= 0.98
  std::size_t spanning = 0;     // regions spanning two surfaces
  double coverage = 0;          // share of the true steppable samples inside some region
  std::size_t truth_samples = 0;
  std::vector<RegionScore> scores;
};

// A point of the true steppable area to be covered.
struct TruthSample {
  Eigen::Vector3d p;
  int solid = -1;
};

// Steppable top-face samples within opt.radius of the base that the floor image represents
// (inside its footprint, |y| <= max_abs_y, visible from the camera centre) and that some camera
// of the approach observed.
std::vector<TruthSample> truth_samples(const Scene& scene, const math::Pose& world_T_base,
                                       const math::Pose& world_T_camera,
                                       const std::vector<math::Pose>& seen_from,
                                       const FloorOptions& floor, double max_abs_y,
                                       const EvalOptions& opt);

Quality evaluate(const Scene& scene, const msg::PlanarRegions& regions,
                 const math::Pose& world_T_base, const std::vector<TruthSample>& truth,
                 const EvalOptions& opt);

// Region geometry helpers.
math::Pose region_pose(const msg::PlanarRegion& r);
bool region_contains(const msg::PlanarRegion& r, const Eigen::Vector3d& p_world, double tol);

}  // namespace quadpips::testing::terrain
