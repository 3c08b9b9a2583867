#pragma once
// Synthetic steppability data (paper Sec. IV-B "Synthetic Data Generation"): scenes of the nine
// primitive shapes built as sim_stub worlds, rendered by the simulator's ray caster (depth and
// the ground-truth labels of its primitive-shape policy, h_swing_max = 0.15 m, see
// sim_stub/terrain.hpp), corrupted as a real sensor would be, and conditioned exactly as real
// frames are before inference (StepDepthConditioner). Seeded: the same seed writes the same bytes.
//
// Classes and their labels (the policy lives in sim_stub/terrain.cpp; this file picks shapes):
//   cuboid      box, yawed, sometimes tilted: top steppable, sides passable / non-passable by
//               their height discontinuity vs h_swing_max
//   ramp        wedge: top steppable, sides by discontinuity
//   cylinder    upright: cap steppable, side by discontinuity
//   sphere      resting or partly sunk: passable when its top is <= h_swing_max over the lowest
//               terrain around its footprint
//   semisphere  a sphere centred on its support: the same rule
//   pole        thin lying cylinder (r 1.5-5 cm): by its top height
//   pipe        thick lying cylinder (r 6-25 cm): by its top height
//   tube        lying capsule: by its top height
//   floor       tilted plane patches (non-flat floor, z = a x + b y + c): steppable
// Layouts: clustered (objects around a few centres), scattered (uniform), and hand-written
// stairs, stepping stones (over a pit) and beams with barriers (over a pit); indoor scenes add
// walls and a ceiling. The camera sits at the robot's nominal base height and mount pitch (robot
// YAML) on a torso-like path (forward steps, slow yaw) with Gaussian pose jitter.
#include <cstdint>
#include <string>
#include <vector>

#include "common/math/se3.hpp"
#include "common/msg/messages.hpp"
#include "common/robot/robot_description.hpp"
#include "sim_stub/depth_camera.hpp"
#include "sim_stub/rng.hpp"
#include "sim_stub/world.hpp"

namespace quadpips::perception::stepp {

enum class PrimitiveClass : std::uint8_t {
  kCuboid, kRamp, kCylinder, kSphere, kSemisphere, kPole, kPipe, kTube, kFloor
};
inline constexpr int kPrimitiveClasses = 9;
const char* primitive_name(PrimitiveClass c);

enum class Layout : std::uint8_t { kClustered, kScattered, kStairs, kSteppingStones, kBeam };
const char* layout_name(Layout l);

// One primitive of class c standing on the support surface at height `support_z` around (x, y).
sim::WorldGeom make_primitive(PrimitiveClass c, sim::Rng& rng, double x, double y, double support_z);

struct SceneInfo {
  Layout layout = Layout::kScattered;
  bool indoor = false;
};
// Scene `index` of the data set `seed`.
sim::World make_scene(std::uint64_t seed, int index, SceneInfo* info = nullptr);

// A torso-like camera path through a scene: `frames` poses world_T_camera.
std::vector<math::Pose> camera_path(const robot::RobotDescription& robot, const sim::World& world,
                                    sim::Rng& rng, int frames, double jitter_scale = 1.0);

// Ray-casts one world (ground-truth labels included) with the robot's camera intrinsics.
class SceneRenderer {
 public:
  SceneRenderer(const robot::RobotDescription& robot, const sim::World& world, const sim::DepthNoise& noise,
                std::uint64_t seed);
  ~SceneRenderer();
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  // Full-resolution frame at world_T_camera (depth NaN where invalid; labels kUnknown there).
  void render(const math::Pose& world_T_camera, msg::DepthImage& depth, msg::LabelImage& labels);
  const sim::TerrainScene& terrain() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct CorruptionOptions {
  int boundary_dilation = 5;        // px, at full resolution
  double boundary_sigma = 0.012;    // m, Gaussian noise inside the dilated boundaries
  double oil_probability = 0.5;     // per frame: oil-painting filter inside the boundaries
  int oil_size = 3;
  int voids_max = 6;                // connected groups of voided pixels per frame, 0..voids_max
  int void_pixels_min = 40, void_pixels_max = 1200;
};
// Corrupts depth within dilated depth / label boundaries and voids connected pixel groups; the
// voided pixels' labels become kUnknown.
void corrupt(msg::DepthImage& depth, msg::LabelImage& labels, sim::Rng& rng, const CorruptionOptions& opt);

// Writes a 16-bit PNG of depth in millimetres (0 invalid) and an 8-bit label PNG.
void write_frame(const std::string& depth_png, const std::string& label_png, const msg::DepthImage& depth,
                 const msg::LabelImage& labels);
// Reads them back (intrinsics and pose are not in the PNGs; the caller sets them).
bool read_frame(const std::string& depth_png, const std::string& label_png, msg::DepthImage& depth,
                msg::LabelImage& labels);

struct GeneratorOptions {
  std::uint64_t seed = 1;
  int scenes = 400;
  int frames_per_scene = 5;
  int input_width = 160, input_height = 120;  // the model's input (written frames)
  bool corruption = true;
  CorruptionOptions corrupt{};
};

// Writes <out>/frames/NNNNNN_depth.png, _label.png and <out>/manifest.csv (one line per frame:
// index, depth and label file, scene, layout, indoor, fx, fy, cx, cy, camera rotation w x y z).
// Returns the number of frames written.
int generate_dataset(const robot::RobotDescription& robot, const GeneratorOptions& opt, const std::string& out);

// The same for the benchmark worlds (`world_files`), frames along each world's start-goal line,
// without the synthetic corruption: the real-side distribution the model must generalise to.
int render_benchmark_frames(const robot::RobotDescription& robot, const std::vector<std::string>& world_files,
                            int frames_per_world, std::uint64_t seed, int input_width, int input_height,
                            const std::string& out);

}  // namespace quadpips::perception::stepp
