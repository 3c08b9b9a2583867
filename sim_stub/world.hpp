#pragma once
// A benchmark world (config/worlds/<robot>/<name>.yaml; schema in config/worlds/README.md): the
// terrain primitives, the start and goal of a trial, and the role and steppability label of each
// primitive. Positions are geom centres, sizes full extents; orientations are roll-pitch-yaw,
// R = Rz(yaw) Ry(pitch) Rx(roll) (common/math/se3.hpp). Read once at start-up.
#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace quadpips::config {
class Node;
}

namespace quadpips::sim {

enum class Shape : std::uint8_t { kBox, kCylinder, kSphere, kCapsule, kWedge };
// terrain: may be stood on; obstacle: solid, touching it is allowed but it is not terrain;
// hazard: any contact of the robot fails the trial (a pit floor).
enum class Role : std::uint8_t { kTerrain, kObstacle, kHazard };
// auto: the primitive-shape policy of the paper (Sec. IV-B), resolved against the scene.
enum class LabelPolicy : std::uint8_t { kAuto, kSteppable, kPassable, kNonPassable };

const char* shape_name(Shape s);
const char* role_name(Role r);

struct WorldGeom {
  Shape shape = Shape::kBox;
  // Full extents of the primitive in its own frame: box and wedge as given (x, y, z); cylinder
  // and capsule (2r, 2r, length), the length tip to tip along local z; sphere (2r, 2r, 2r).
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  double radius = 0.0;  // cylinder, sphere, capsule
  double length = 0.0;  // cylinder, capsule: full length along local z (capsule: including caps)
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();  // centre (wedge: centre of its bounding box)
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero();  // wedge: yaw only (a ramp rising along its +x)
  Role role = Role::kTerrain;
  LabelPolicy label = LabelPolicy::kAuto;
  std::string name;  // `name` key, else "geoms[i]"
  int line = 0;      // line in the world file, for messages
};

struct World {
  std::string name;
  std::string file;
  struct {
    double x = 0, y = 0, yaw = 0;
  } start;
  struct {
    double x = 0, y = 0, radius = 0.25;
  } goal;
  double time_limit = 60.0;  // s
  struct {
    double z = 0.0;
    Role role = Role::kTerrain;  // terrain or hazard
    LabelPolicy label = LabelPolicy::kAuto;
  } ground;
  struct {
    double start_xy = 0.0, start_yaw = 0.0;  // uniform +- jitter per trial, drawn from the seed
  } trial;
  std::vector<WorldGeom> geoms;
  // Where the world's features begin, as a fraction of the start-goal distance (the benchmark
  // report marks them on the progress plots, as the paper's figure).
  struct Feature {
    std::string name;
    double progress = 0.0;  // [0, 1]
  };
  std::vector<Feature> features;
};

// Reads and validates a world file. Any problem throws quadpips::config::ConfigError with the
// one-line "<file>:<line>: key '<path>': expected ..." message. Start-up only.
World load_world(const std::string& path);
// The same from text (tests); `name` stands in for the file name in messages.
World load_world_string(const std::string& text, const std::string& name);
World parse_world(const config::Node& root);

}  // namespace quadpips::sim
