// Synthetic primitive-shape scenes for steppability training (see scene_generator.hpp).
#include "perception/steppability/scene_generator.hpp"

#include <mujoco/mujoco.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/xphoto.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "perception/steppability/steppability.hpp"
#include "sim_stub/mjcf.hpp"
#include "sim_stub/terrain.hpp"

namespace quadpips::perception::stepp {

using sim::LabelPolicy;
using sim::Rng;
using sim::Shape;
using sim::WorldGeom;

namespace {
constexpr std::uint64_t kStreamScene = 101;
constexpr std::uint64_t kStreamPath = 102;
constexpr std::uint64_t kStreamCorrupt = 103;
constexpr double kHalfPi = M_PI / 2;

std::size_t px(int w, int u, int v) {
  return static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u);
}
int rand_int(Rng& rng, int lo, int hi) {  // [lo, hi]
  return lo + static_cast<int>(rng.bits() % static_cast<std::uint64_t>(hi - lo + 1));
}

WorldGeom box(double sx, double sy, double sz, double x, double y, double z, double yaw = 0.0) {
  WorldGeom g;
  g.shape = Shape::kBox;
  g.size = Eigen::Vector3d(sx, sy, sz);
  g.pos = Eigen::Vector3d(x, y, z);
  g.rpy = Eigen::Vector3d(0, 0, yaw);
  return g;
}
}  // namespace

const char* primitive_name(PrimitiveClass c) {
  static const char* const names[kPrimitiveClasses] = {"cuboid", "ramp", "cylinder", "sphere", "semisphere",
                                                       "pole",   "pipe", "tube",     "floor"};
  return names[static_cast<int>(c)];
}

const char* layout_name(Layout l) {
  static const char* const names[5] = {"clustered", "scattered", "stairs", "stepping_stones", "beam"};
  return names[static_cast<int>(l)];
}

WorldGeom make_primitive(PrimitiveClass c, Rng& rng, double x, double y, double support_z) {
  WorldGeom g;
  const double yaw = rng.uniform(-M_PI, M_PI);
  g.rpy = Eigen::Vector3d(0, 0, yaw);
  switch (c) {
    case PrimitiveClass::kCuboid: {
      g.shape = Shape::kBox;
      const double h = rng.uniform() < 0.5 ? rng.uniform(0.02, 0.15) : rng.uniform(0.15, 0.6);
      g.size = Eigen::Vector3d(rng.uniform(0.1, 0.9), rng.uniform(0.1, 0.9), h);
      if (rng.uniform() < 0.2) g.rpy = Eigen::Vector3d(rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), yaw);
      g.pos = Eigen::Vector3d(x, y, support_z + h / 2);
      break;
    }
    case PrimitiveClass::kRamp: {
      g.shape = Shape::kWedge;
      const double rise = rng.uniform(0.05, 0.45);
      g.size = Eigen::Vector3d(rng.uniform(0.4, 1.6), rng.uniform(0.3, 1.2), rise);
      g.pos = Eigen::Vector3d(x, y, support_z + rise / 2);
      break;
    }
    case PrimitiveClass::kCylinder: {
      g.shape = Shape::kCylinder;
      g.radius = rng.uniform(0.05, 0.35);
      g.length = rng.uniform() < 0.5 ? rng.uniform(0.02, 0.15) : rng.uniform(0.15, 0.6);
      g.size = Eigen::Vector3d(2 * g.radius, 2 * g.radius, g.length);
      g.rpy = Eigen::Vector3d::Zero();
      g.pos = Eigen::Vector3d(x, y, support_z + g.length / 2);
      break;
    }
    case PrimitiveClass::kSphere: {
      g.shape = Shape::kSphere;
      g.radius = rng.uniform(0.03, 0.3);
      g.size = Eigen::Vector3d::Constant(2 * g.radius);
      g.pos = Eigen::Vector3d(x, y, support_z + g.radius * rng.uniform(0.5, 1.0));
      break;
    }
    case PrimitiveClass::kSemisphere: {
      g.shape = Shape::kSphere;
      g.radius = rng.uniform(0.05, 0.4);
      g.size = Eigen::Vector3d::Constant(2 * g.radius);
      g.pos = Eigen::Vector3d(x, y, support_z);
      break;
    }
    case PrimitiveClass::kPole:
    case PrimitiveClass::kPipe: {
      g.shape = Shape::kCylinder;
      g.radius = c == PrimitiveClass::kPole ? rng.uniform(0.015, 0.05) : rng.uniform(0.06, 0.25);
      g.length = rng.uniform(0.4, 2.0);
      g.size = Eigen::Vector3d(2 * g.radius, 2 * g.radius, g.length);
      g.rpy = Eigen::Vector3d(0, kHalfPi, yaw);
      // Mostly lying on the support; a pole sometimes raised (a barrier on posts, hidden here).
      const double lift = c == PrimitiveClass::kPole && rng.uniform() < 0.3 ? rng.uniform(0.05, 0.3) : 0.0;
      g.pos = Eigen::Vector3d(x, y, support_z + g.radius + lift);
      break;
    }
    case PrimitiveClass::kTube: {
      g.shape = Shape::kCapsule;
      g.radius = rng.uniform(0.02, 0.14);
      g.length = std::max(2.2 * g.radius, rng.uniform(0.3, 1.6));
      g.size = Eigen::Vector3d(2 * g.radius, 2 * g.radius, g.length);
      g.rpy = Eigen::Vector3d(0, kHalfPi + rng.uniform(-0.1, 0.1), yaw);
      g.pos = Eigen::Vector3d(x, y, support_z + g.radius);
      break;
    }
    case PrimitiveClass::kFloor: {
      // A tilted plane patch, z = a x + b y + c in its frame: a thick slab whose top leaves the
      // support by a few centimetres; labelled steppable as the floor is.
      g.shape = Shape::kBox;
      const double sx = rng.uniform(1.0, 3.0), sy = rng.uniform(1.0, 3.0), t = 0.4;
      const double roll = rng.uniform(-0.12, 0.12), pitch = rng.uniform(-0.12, 0.12);
      g.size = Eigen::Vector3d(sx, sy, t);
      g.rpy = Eigen::Vector3d(roll, pitch, yaw);
      g.pos = Eigen::Vector3d(x, y, support_z - t / 2 + rng.uniform(0.0, 0.04));
      g.label = LabelPolicy::kSteppable;
      break;
    }
  }
  return g;
}

namespace {

PrimitiveClass random_object(Rng& rng) {
  // The floor patches are added per scene; objects draw from the other eight.
  return static_cast<PrimitiveClass>(rand_int(rng, 0, kPrimitiveClasses - 2));
}

// A round object (sphere, pole, pipe, tube) lying on a box's top: stacked clutter.
void stack_on(std::vector<WorldGeom>& geoms, const WorldGeom& base, Rng& rng) {
  static const PrimitiveClass kRound[] = {PrimitiveClass::kSphere, PrimitiveClass::kPole, PrimitiveClass::kTube,
                                          PrimitiveClass::kCuboid};
  const PrimitiveClass c = kRound[rng.bits() % 4];
  const double top = base.pos.z() + base.size.z() / 2;
  WorldGeom g = make_primitive(c, rng, base.pos.x(), base.pos.y(), top);
  if (c == PrimitiveClass::kCuboid) g.size.x() = std::min(g.size.x(), base.size.x()), g.size.y() = std::min(g.size.y(), base.size.y());
  if (g.shape == Shape::kCylinder || g.shape == Shape::kCapsule) g.length = std::min(g.length, 1.2 * std::max(base.size.x(), base.size.y()));
  if (g.shape == Shape::kCylinder || g.shape == Shape::kCapsule) g.size.z() = g.length;
  if (g.shape == Shape::kCapsule) g.length = std::max(g.length, 2.2 * g.radius), g.size.z() = g.length;
  geoms.push_back(g);
}

void add_floor_patches(std::vector<WorldGeom>& geoms, Rng& rng) {
  const int n = rand_int(rng, 0, 2);
  for (int i = 0; i < n; ++i) {
    geoms.push_back(make_primitive(PrimitiveClass::kFloor, rng, rng.uniform(0.3, 2.5), rng.uniform(-1.2, 1.2), 0.0));
  }
}

void add_indoor(std::vector<WorldGeom>& geoms, Rng& rng) {
  const double yl = rng.uniform(1.0, 2.5), yr = -rng.uniform(1.0, 2.5), xf = rng.uniform(2.0, 4.5);
  const double h = rng.uniform(2.2, 3.0), t = 0.1;
  geoms.push_back(box(8.0, t, h, 1.0, yl + t / 2, h / 2));
  geoms.push_back(box(8.0, t, h, 1.0, yr - t / 2, h / 2));
  geoms.push_back(box(t, yl - yr + 2 * t, h, xf + t / 2, (yl + yr) / 2, h / 2));
  geoms.push_back(box(8.0, yl - yr + 2 * t, t, 1.0, (yl + yr) / 2, h + t / 2));  // ceiling
}

void clustered(std::vector<WorldGeom>& geoms, Rng& rng) {
  const int clusters = rand_int(rng, 1, 3);
  for (int c = 0; c < clusters; ++c) {
    const double cx = rng.uniform(0.4, 2.0), cy = rng.uniform(-0.7, 0.7), r = rng.uniform(0.2, 0.6);
    const int n = rand_int(rng, 3, 7);
    for (int i = 0; i < n; ++i) {
      const PrimitiveClass k = random_object(rng);
      geoms.push_back(make_primitive(k, rng, cx + rng.uniform(-r, r), cy + rng.uniform(-r, r), 0.0));
      const WorldGeom base = geoms.back();
      if (k == PrimitiveClass::kCuboid && base.rpy.x() == 0.0 && base.rpy.y() == 0.0 && rng.uniform() < 0.3) {
        stack_on(geoms, base, rng);
      }
    }
  }
}

void scattered(std::vector<WorldGeom>& geoms, Rng& rng) {
  const int n = rand_int(rng, 6, 16);
  for (int i = 0; i < n; ++i) {
    const PrimitiveClass k = random_object(rng);
    geoms.push_back(make_primitive(k, rng, rng.uniform(0.2, 2.4), rng.uniform(-1.0, 1.0), 0.0));
    const WorldGeom base = geoms.back();
    if (k == PrimitiveClass::kCuboid && base.rpy.x() == 0.0 && base.rpy.y() == 0.0 && rng.uniform() < 0.2) {
      stack_on(geoms, base, rng);
    }
  }
}

void stairs(std::vector<WorldGeom>& geoms, Rng& rng) {
  const int n = rand_int(rng, 3, 10);
  const double depth = rng.uniform(0.15, 0.4), width = rng.uniform(0.6, 2.5);
  const double rise = rng.uniform() < 0.7 ? rng.uniform(0.03, 0.15) : rng.uniform(0.15, 0.25);
  const double x0 = rng.uniform(0.2, 0.8), yaw = rng.uniform(-0.4, 0.4), y0 = rng.uniform(-0.3, 0.3);
  const bool down = rng.uniform() < 0.3;  // descending: the robot starts on a landing
  const double c = std::cos(yaw), s = std::sin(yaw);
  if (down) {
    const double top = n * rise;
    geoms.push_back(box(x0 + 1.5, width + 1.0, top, (x0 - 1.5) / 2, y0, top / 2));
    for (int i = 0; i < n; ++i) {
      const double h = top - (i + 1) * rise;
      if (h <= 0.0) continue;
      const double d = x0 + (i + 0.5) * depth;
      geoms.push_back(box(depth, width, h, d * c, y0 + d * s, h / 2, yaw));
    }
  } else {
    for (int i = 0; i < n; ++i) {
      const double h = (i + 1) * rise;
      const double d = x0 + (i + 0.5) * depth;
      geoms.push_back(box(depth, width, h, d * c, y0 + d * s, h / 2, yaw));
    }
    const double h = n * rise, d = x0 + n * depth + 0.75;
    geoms.push_back(box(1.5, width, h, d * c, y0 + d * s, h / 2, yaw));
  }
}

// Stepping stones and beams stand in a pit: the ground is `pit` below the walking level 0.
void pit_start(sim::World& w, std::vector<WorldGeom>& geoms, Rng& rng, double x_edge) {
  const double pit = rng.uniform(0.2, 0.9);
  w.ground.z = -pit;
  w.ground.role = sim::Role::kHazard;
  geoms.push_back(box(x_edge + 1.5, 2.0, pit, (x_edge - 1.5) / 2, 0.0, -pit / 2));
}

void stepping_stones(sim::World& w, std::vector<WorldGeom>& geoms, Rng& rng) {
  const double x_edge = rng.uniform(0.2, 0.6);
  pit_start(w, geoms, rng, x_edge);
  const double pit = -w.ground.z;
  const bool round = rng.uniform() < 0.5;
  const int rows = rand_int(rng, 3, 7), cols = rand_int(rng, 1, 4);
  const double dx = rng.uniform(0.25, 0.5), dy = rng.uniform(0.15, 0.45), r = rng.uniform(0.06, 0.16);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) {
      const double x = x_edge + 0.2 + i * dx + rng.uniform(-0.04, 0.04);
      const double y = (j - (cols - 1) / 2.0) * dy + rng.uniform(-0.04, 0.04);
      const double top = rng.uniform(-0.08, 0.08);
      const double h = pit + top;
      if (round) {
        WorldGeom g;
        g.shape = Shape::kCylinder;
        g.radius = r;
        g.length = h;
        g.size = Eigen::Vector3d(2 * r, 2 * r, h);
        g.pos = Eigen::Vector3d(x, y, top - h / 2);
        geoms.push_back(g);
      } else {
        geoms.push_back(box(2 * r, 2 * r, h, x, y, top - h / 2, rng.uniform(-0.3, 0.3)));
      }
    }
  }
}

void beam(sim::World& w, std::vector<WorldGeom>& geoms, Rng& rng) {
  const double x_edge = rng.uniform(0.2, 0.6);
  pit_start(w, geoms, rng, x_edge);
  const double pit = -w.ground.z;
  const double len = rng.uniform(1.0, 2.5), width = rng.uniform(0.15, 0.5), yaw = rng.uniform(-0.15, 0.15);
  const double cx = x_edge + len / 2;
  geoms.push_back(box(len + 0.05, width, pit, cx, 0.0, -pit / 2, yaw));
  geoms.push_back(box(1.2, 2.0, pit, x_edge + len + 0.6, 0.0, -pit / 2));
  const int barriers = rand_int(rng, 0, 4);
  for (int i = 0; i < barriers; ++i) {
    const double x = x_edge + rng.uniform(0.15, len - 0.1);
    WorldGeom g;
    g.shape = rng.uniform() < 0.6 ? Shape::kCapsule : Shape::kCylinder;
    g.radius = rng.uniform() < 0.7 ? rng.uniform(0.015, 0.06) : rng.uniform(0.08, 0.14);
    g.length = std::max(2.2 * g.radius, width + rng.uniform(0.0, 0.3));
    g.size = Eigen::Vector3d(2 * g.radius, 2 * g.radius, g.length);
    g.rpy = Eigen::Vector3d(0, kHalfPi, kHalfPi + rng.uniform(-0.6, 0.6));
    // On the centre line y = 0 (the factor 0.0 is kept: the shipped data set was written with it).
    g.pos = Eigen::Vector3d(x, x * std::sin(yaw) * 0.0, g.radius);
    if (rng.uniform() < 0.5) g.role = sim::Role::kObstacle;
    geoms.push_back(g);
  }
}

}  // namespace

sim::World make_scene(std::uint64_t seed, int index, SceneInfo* info) {
  Rng rng(seed ^ sim::splitmix64(static_cast<std::uint64_t>(index)), kStreamScene);
  sim::World w;
  w.name = "stepp_scene_" + std::to_string(index);
  w.file = w.name;
  w.goal.x = 3.0;
  SceneInfo si;
  const double r = rng.uniform();
  si.layout = r < 0.35   ? Layout::kClustered
              : r < 0.65 ? Layout::kScattered
              : r < 0.8  ? Layout::kStairs
              : r < 0.9  ? Layout::kSteppingStones
                         : Layout::kBeam;
  const bool pit = si.layout == Layout::kSteppingStones || si.layout == Layout::kBeam;
  si.indoor = !pit && rng.uniform() < 0.3;
  std::vector<WorldGeom> geoms;
  switch (si.layout) {
    case Layout::kClustered: clustered(geoms, rng); break;
    case Layout::kScattered: scattered(geoms, rng); break;
    case Layout::kStairs: stairs(geoms, rng); break;
    case Layout::kSteppingStones: stepping_stones(w, geoms, rng); break;
    case Layout::kBeam: beam(w, geoms, rng); break;
  }
  if (!pit) add_floor_patches(geoms, rng);
  if (si.indoor) add_indoor(geoms, rng);
  for (std::size_t i = 0; i < geoms.size(); ++i) geoms[i].name = "geoms[" + std::to_string(i) + "]";
  w.geoms = std::move(geoms);
  if (info) *info = si;
  return w;
}

std::vector<math::Pose> camera_path(const robot::RobotDescription& robot, const sim::World& world, Rng& rng,
                                    int frames, double jitter_scale) {
  // Heights come from a scene of this world; the robot is irrelevant to rays.
  SceneRenderer probe(robot, world, sim::DepthNoise{}, 0);
  const sim::TerrainScene& ts = probe.terrain();
  const Eigen::Isometry3d b_T_c = robot.camera.base_T_camera();
  math::Pose base_T_camera{math::Quat(b_T_c.rotation()), b_T_c.translation()};
  std::vector<math::Pose> out;
  double x = world.start.x + rng.uniform(-0.4, 0.0), y = world.start.y + rng.uniform(-0.2, 0.2);
  double yaw = world.start.yaw + rng.uniform(-0.2, 0.2);
  const double yaw_rate = rng.uniform(-0.08, 0.08);
  for (int f = 0; f < frames; ++f) {
    // The torso's height over the highest terrain under its feet (a stance of +-0.2 x +-0.15 m).
    double support = -std::numeric_limits<double>::infinity();
    for (int k = 0; k < 5; ++k) {
      const double ox = k == 0 ? 0.0 : (k % 2 ? 0.2 : -0.2), oy = k == 0 ? 0.0 : (k < 3 ? 0.15 : -0.15);
      const double hx = x + std::cos(yaw) * ox - std::sin(yaw) * oy, hy = y + std::sin(yaw) * ox + std::cos(yaw) * oy;
      support = std::max(support, ts.height_at(hx, hy));
    }
    const double z = support + robot.nominal_base_height + jitter_scale * 0.02 * rng.normal();
    const double roll = jitter_scale * 0.03 * rng.normal(), pitch = jitter_scale * 0.05 * rng.normal();
    const double yaw_j = yaw + jitter_scale * 0.03 * rng.normal();
    const math::Pose world_T_base{math::quat_from_rpy(roll, pitch, yaw_j), math::Vec3(x, y, z)};
    out.push_back(world_T_base * base_T_camera);
    const double step = rng.uniform(0.15, 0.35);
    x += step * std::cos(yaw);
    y += step * std::sin(yaw);
    yaw += yaw_rate + 0.03 * rng.normal();
  }
  return out;
}

struct SceneRenderer::Impl {
  mjModel* m = nullptr;
  std::unique_ptr<sim::TerrainScene> terrain;
  std::unique_ptr<sim::DepthCamera> camera;
  sim::CameraIntrinsics k;
  ~Impl() {
    camera.reset();
    terrain.reset();
    if (m) mj_deleteModel(m);
  }
};

SceneRenderer::SceneRenderer(const robot::RobotDescription& robot, const sim::World& world,
                             const sim::DepthNoise& noise, std::uint64_t seed)
    : impl_(std::make_unique<Impl>()) {
  const std::string xml = sim::build_mjcf(robot, world, sim::MjcfOptions{});
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* fname = "quadpips_stepp.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), fname, static_cast<int>(xml.size())) != 0) {
    throw std::runtime_error("steppability: cannot create the MuJoCo virtual file");
  }
  const int idx = mj_findFileVFS(vfs.get(), fname);
  std::memcpy(vfs->filedata[idx], xml.data(), xml.size());
  char err[1024] = "";
  impl_->m = mj_loadXML(fname, vfs.get(), err, sizeof err);
  mj_deleteVFS(vfs.get());
  if (!impl_->m) throw std::runtime_error("steppability: MuJoCo rejected scene " + world.name + ": " + err);
  impl_->terrain = std::make_unique<sim::TerrainScene>(impl_->m, world);
  const robot::CameraMount& c = robot.camera;
  impl_->k.width = c.width;
  impl_->k.height = c.height;
  impl_->k.fx = c.fx;
  impl_->k.fy = c.fy;
  impl_->k.cx = c.cx;
  impl_->k.cy = c.cy;
  impl_->k.min_range = c.min_range;
  impl_->k.max_range = c.max_range;
  impl_->camera = std::make_unique<sim::DepthCamera>(*impl_->terrain, impl_->k, noise, seed);
}

SceneRenderer::~SceneRenderer() = default;

const sim::TerrainScene& SceneRenderer::terrain() const { return *impl_->terrain; }

void SceneRenderer::render(const math::Pose& world_T_camera, msg::DepthImage& depth, msg::LabelImage& labels) {
  const sim::CameraIntrinsics& k = impl_->k;
  depth.width = labels.width = k.width;
  depth.height = labels.height = k.height;
  depth.fx = static_cast<float>(k.fx);
  depth.fy = static_cast<float>(k.fy);
  depth.cx = static_cast<float>(k.cx);
  depth.cy = static_cast<float>(k.cy);
  const math::Quat q = world_T_camera.rotation.normalized();
  depth.world_T_camera.rotation = {q.w(), q.x(), q.y(), q.z()};
  depth.world_T_camera.translation = {world_T_camera.translation.x(), world_T_camera.translation.y(),
                                      world_T_camera.translation.z()};
  impl_->camera->render(world_T_camera, depth.depth.data(), labels.label.data());
  const std::size_t n = static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height);
  for (std::size_t i = 0; i < n; ++i) {
    if (!(depth.depth[i] == depth.depth[i])) labels.label[i] = 0;
  }
}

void corrupt(msg::DepthImage& depth, msg::LabelImage& labels, Rng& rng, const CorruptionOptions& opt) {
  const int w = depth.width, h = depth.height;
  cv::Mat d(h, w, CV_32F, depth.depth.data());
  cv::Mat l(h, w, CV_8U, labels.label.data());
  // Boundaries: a depth jump (or an invalid neighbour) or a label change between 4-neighbours.
  cv::Mat edge = cv::Mat::zeros(h, w, CV_8U);
  for (int v = 0; v + 1 < h; ++v) {
    for (int u = 0; u + 1 < w; ++u) {
      const float z = d.at<float>(v, u), zr = d.at<float>(v, u + 1), zd = d.at<float>(v + 1, u);
      const std::uint8_t a = l.at<std::uint8_t>(v, u);
      auto jump = [&](float o) { return !(o == o) || !(z == z) || std::abs(o - z) > 0.03f + 0.02f * z; };
      if (jump(zr) || jump(zd) || a != l.at<std::uint8_t>(v, u + 1) || a != l.at<std::uint8_t>(v + 1, u)) {
        edge.at<std::uint8_t>(v, u) = 255;
      }
    }
  }
  const int r = std::max(1, opt.boundary_dilation + rand_int(rng, -2, 2));
  cv::dilate(edge, edge, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1)));
  // Oil painting inside the boundaries: a quantised copy smeared by the local histogram mode
  // (depth in the frame's range mapped to 8 bits), the smudged edges of stereo matching.
  if (rng.uniform() < opt.oil_probability) {
    double lo = 0, hi = 0;
    cv::Mat valid = d == d;
    cv::minMaxLoc(d, &lo, &hi, nullptr, nullptr, valid);
    if (hi > lo) {
      cv::Mat q8;
      cv::Mat dz = d.clone();
      dz.setTo(lo, ~valid);
      dz.convertTo(q8, CV_8U, 255.0 / (hi - lo), -lo * 255.0 / (hi - lo));
      cv::Mat q3, oil3;
      cv::cvtColor(q8, q3, cv::COLOR_GRAY2BGR);
      cv::xphoto::oilPainting(q3, oil3, opt.oil_size, 1, cv::COLOR_BGR2GRAY);
      for (int v = 0; v < h; ++v) {
        for (int u = 0; u < w; ++u) {
          if (!edge.at<std::uint8_t>(v, u) || !valid.at<std::uint8_t>(v, u)) continue;
          const double o = lo + (hi - lo) * oil3.at<cv::Vec3b>(v, u)[0] / 255.0;
          d.at<float>(v, u) = static_cast<float>(o);
        }
      }
    }
  }
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      float& z = d.at<float>(v, u);
      if (edge.at<std::uint8_t>(v, u) && z == z) z += static_cast<float>(opt.boundary_sigma * rng.normal());
    }
  }
  // Voided connected groups: a random walk that claims its 4-neighbourhood as it goes.
  const int voids = rand_int(rng, 0, opt.voids_max);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int k = 0; k < voids; ++k) {
    int u = rand_int(rng, 0, w - 1), v = rand_int(rng, 0, h - 1);
    const int target = rand_int(rng, opt.void_pixels_min, opt.void_pixels_max);
    for (int s = 0; s < target; ++s) {
      for (int dv = -1; dv <= 1; ++dv) {
        for (int du = -1; du <= 1; ++du) {
          const int uu = std::clamp(u + du, 0, w - 1), vv = std::clamp(v + dv, 0, h - 1);
          d.at<float>(vv, uu) = nan;
          l.at<std::uint8_t>(vv, uu) = 0;
        }
      }
      switch (rng.bits() % 4) {
        case 0: u = std::min(u + 1, w - 1); break;
        case 1: u = std::max(u - 1, 0); break;
        case 2: v = std::min(v + 1, h - 1); break;
        default: v = std::max(v - 1, 0); break;
      }
    }
  }
}

void write_frame(const std::string& depth_png, const std::string& label_png, const msg::DepthImage& depth,
                 const msg::LabelImage& labels) {
  cv::Mat d16(depth.height, depth.width, CV_16U);
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      const float z = depth.depth[px(depth.width, u, v)];
      const float mm = z == z ? std::round(z * 1000.0f) : 0.0f;
      d16.at<std::uint16_t>(v, u) = static_cast<std::uint16_t>(std::clamp(mm, 0.0f, 65535.0f));
    }
  }
  cv::Mat l8(labels.height, labels.width, CV_8U);
  std::memcpy(l8.data, labels.label.data(), static_cast<std::size_t>(labels.width * labels.height));
  if (!cv::imwrite(depth_png, d16) || !cv::imwrite(label_png, l8)) {
    throw std::runtime_error("steppability: cannot write " + depth_png + " / " + label_png);
  }
}

bool read_frame(const std::string& depth_png, const std::string& label_png, msg::DepthImage& depth,
                msg::LabelImage& labels) {
  const cv::Mat d16 = cv::imread(depth_png, cv::IMREAD_UNCHANGED);
  const cv::Mat l8 = cv::imread(label_png, cv::IMREAD_UNCHANGED);
  if (d16.empty() || l8.empty() || d16.type() != CV_16U || l8.type() != CV_8U || d16.size() != l8.size() ||
      d16.cols > msg::kDepthMaxWidth || d16.rows > msg::kDepthMaxHeight) {
    return false;
  }
  depth.width = labels.width = d16.cols;
  depth.height = labels.height = d16.rows;
  for (int v = 0; v < d16.rows; ++v) {
    for (int u = 0; u < d16.cols; ++u) {
      const std::uint16_t mm = d16.at<std::uint16_t>(v, u);
      depth.depth[px(d16.cols, u, v)] =
          mm == 0 ? std::numeric_limits<float>::quiet_NaN() : static_cast<float>(mm) * 0.001f;
      labels.label[px(d16.cols, u, v)] = l8.at<std::uint8_t>(v, u);
    }
  }
  return true;
}

namespace {
std::string frame_name(int i) {
  char b[32];
  std::snprintf(b, sizeof b, "%06d", i);
  return b;
}

void manifest_line(std::ofstream& m, int index, const std::string& base, const std::string& scene,
                   const std::string& layout, bool indoor, const msg::DepthImage& d) {
  char b[256];
  std::snprintf(b, sizeof b, "%.4f,%.4f,%.4f,%.4f,%.9f,%.9f,%.9f,%.9f", static_cast<double>(d.fx),
                static_cast<double>(d.fy), static_cast<double>(d.cx), static_cast<double>(d.cy),
                d.world_T_camera.rotation[0], d.world_T_camera.rotation[1], d.world_T_camera.rotation[2],
                d.world_T_camera.rotation[3]);
  m << index << ",frames/" << base << "_depth.png,frames/" << base << "_label.png," << scene << "," << layout << ","
    << (indoor ? 1 : 0) << "," << b << "\n";
}
constexpr const char* kManifestHeader = "index,depth,label,scene,layout,indoor,fx,fy,cx,cy,qw,qx,qy,qz\n";
}  // namespace

int generate_dataset(const robot::RobotDescription& robot, const GeneratorOptions& opt, const std::string& out) {
  std::filesystem::create_directories(out + "/frames");
  std::ofstream man(out + "/manifest.csv");
  if (!man) throw std::runtime_error("steppability: cannot write " + out + "/manifest.csv");
  man << kManifestHeader;
  auto raw = std::make_unique<msg::DepthImage>();
  auto cond = std::make_unique<msg::DepthImage>();
  auto labels = std::make_unique<msg::LabelImage>();
  auto small = std::make_unique<msg::LabelImage>();
  StepDepthConditioner conditioner(opt.input_width, opt.input_height);
  sim::DepthNoise noise;  // the simulator's own sensor model under the synthetic corruption
  int written = 0;
  for (int s = 0; s < opt.scenes; ++s) {
    SceneInfo info;
    const sim::World world = make_scene(opt.seed, s, &info);
    Rng path_rng(opt.seed ^ sim::splitmix64(static_cast<std::uint64_t>(s)), kStreamPath);
    Rng corrupt_rng(opt.seed ^ sim::splitmix64(static_cast<std::uint64_t>(s)), kStreamCorrupt);
    const std::vector<math::Pose> path = camera_path(robot, world, path_rng, opt.frames_per_scene);
    SceneRenderer renderer(robot, world, noise, opt.seed * 7919u + static_cast<std::uint64_t>(s));
    for (const math::Pose& pose : path) {
      renderer.render(pose, *raw, *labels);
      if (opt.corruption) corrupt(*raw, *labels, corrupt_rng, opt.corrupt);
      conditioner.condition(*raw, *cond);
      downsample_labels(*labels, cond->width, cond->height, *small);
      for (std::size_t i = 0; i < static_cast<std::size_t>(cond->width * cond->height); ++i) {
        if (!(cond->depth[i] == cond->depth[i])) small->label[i] = 0;
      }
      const std::string base = frame_name(written);
      write_frame(out + "/frames/" + base + "_depth.png", out + "/frames/" + base + "_label.png", *cond, *small);
      manifest_line(man, written, base, world.name, layout_name(info.layout), info.indoor, *cond);
      ++written;
    }
  }
  return written;
}

int render_benchmark_frames(const robot::RobotDescription& robot, const std::vector<std::string>& world_files,
                            int frames_per_world, std::uint64_t seed, int input_width, int input_height,
                            const std::string& out) {
  std::filesystem::create_directories(out + "/frames");
  std::ofstream man(out + "/manifest.csv");
  if (!man) throw std::runtime_error("steppability: cannot write " + out + "/manifest.csv");
  man << kManifestHeader;
  auto raw = std::make_unique<msg::DepthImage>();
  auto cond = std::make_unique<msg::DepthImage>();
  auto labels = std::make_unique<msg::LabelImage>();
  auto small = std::make_unique<msg::LabelImage>();
  StepDepthConditioner conditioner(input_width, input_height);
  int written = 0;
  for (std::size_t wi = 0; wi < world_files.size(); ++wi) {
    const sim::World world = sim::load_world(world_files[wi]);
    Rng rng(seed ^ sim::splitmix64(wi), kStreamPath);
    // Frames spread along the start-goal line: heading at the goal, the path advancing.
    sim::World w = world;
    w.start.yaw = std::atan2(world.goal.y - world.start.y, world.goal.x - world.start.x);
    std::vector<math::Pose> path;
    const double dist = std::hypot(world.goal.x - world.start.x, world.goal.y - world.start.y);
    for (int f = 0; f < frames_per_world; ++f) {
      const double s = frames_per_world > 1 ? static_cast<double>(f) / (frames_per_world - 1) : 0.0;
      sim::World wf = w;
      wf.start.x = world.start.x + s * std::max(0.0, dist - 0.6) * std::cos(w.start.yaw) + 0.2;
      wf.start.y = world.start.y + s * std::max(0.0, dist - 0.6) * std::sin(w.start.yaw);
      const std::vector<math::Pose> p = camera_path(robot, wf, rng, 1, 0.5);
      path.push_back(p[0]);
    }
    SceneRenderer renderer(robot, world, sim::DepthNoise{}, seed + wi);
    for (const math::Pose& pose : path) {
      renderer.render(pose, *raw, *labels);
      conditioner.condition(*raw, *cond);
      downsample_labels(*labels, cond->width, cond->height, *small);
      for (std::size_t i = 0; i < static_cast<std::size_t>(cond->width * cond->height); ++i) {
        if (!(cond->depth[i] == cond->depth[i])) small->label[i] = 0;
      }
      const std::string base = frame_name(written);
      write_frame(out + "/frames/" + base + "_depth.png", out + "/frames/" + base + "_label.png", *cond, *small);
      manifest_line(man, written, base, world.name, world.name, false, *cond);
      ++written;
    }
  }
  return written;
}

}  // namespace quadpips::perception::stepp
