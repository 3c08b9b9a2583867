#pragma once
// MJCF text for one robot on one world, written here from the urdfdom model of the robot's URDF
// (the one source of truth for its kinematics, inertia and collision shapes) plus the robot YAML
// (joint damping, armature, friction, foot friction) and the world's primitives. Internal to
// sim_stub; the Simulator compiles it with MuJoCo.
//
// Names and groups the rest of sim_stub relies on:
//   bodies    : every URDF link under its own name; the base has the free joint "root".
//   actuators : one <motor> per joint in RobotDescription order (LF, RF, LH, RH x HAA, HFE, KFE),
//               ctrlrange = +- the URDF effort limit.
//   geoms     : terrain "terrain_<i>" (world.geoms[i]) and "ground" in geom group 0, contype 1,
//               conaffinity 0; robot collision geoms in group 2, contype 0, conaffinity 1. So the
//               robot collides with the world only (never with itself), and terrain never with
//               terrain; a ray with a group-0 mask sees the terrain alone.
//   wedges    : a convex mesh "wedge_<i>" of six vertices (MuJoCo 2.2.2 has no wedge primitive);
//               the mesh keeps the ramp's top surface exact.
#include <string>

#include "common/robot/robot_description.hpp"
#include "sim_stub/world.hpp"

namespace quadpips::sim {

inline constexpr int kTerrainGroup = 0;
inline constexpr int kRobotGroup = 2;

struct MjcfOptions {
  double timestep = 0.001;     // s, physics step
  double foot_friction = 0.8;  // Coulomb coefficient of the foot spheres (they win every pair)
  double terrain_friction = 1.0;
  // MuJoCo's ratio of frictional to normal constraint impedance. At MuJoCo's default 1 the soft
  // pyramidal contacts let loaded feet creep under tangential load (ANYmal C: 3-4 mm per trot
  // stance, 2.7 cm after a 0.3 m/s lateral push while standing); 5 makes them hold (under 1 cm).
  double impratio = 1.0;
};

// Throws std::runtime_error when the URDF holds something the simulation cannot express.
std::string build_mjcf(const robot::RobotDescription& robot, const World& world, const MjcfOptions& opt);

std::string terrain_geom_name(std::size_t index);

}  // namespace quadpips::sim
