#pragma once
// The terrain under a swing, read from the egocan floor image (ours): the highest floor point
// within a corridor around the straight line between a foot's lift-off and touchdown, so the
// swing's apex clears what lies between its ends (a barrier across a beam, a taller peg) and not
// only the ends themselves (the MPC's SwingTrajectory takes it as terrain_max_z).
//
// A floor pixel (u, v) with depth |y| holds the point (a_u |y|, |y|, a_v |y|) of frame E, where
// a_u = (u + 1/2 - w/2) / f_low (egocan.hpp's cap projection); E is gravity-aligned, so the point's
// world height is the camera's minus |y|. Only pixels whose rays can meet the corridor at a depth
// between `max_rise` above the higher end and a little below the lower end are read (a bounded
// box of the image); the min_points-th highest point counts, so one stray pixel does not lift the
// foot. Allocation-free.
#include <Eigen/Core>

#include "common/msg/messages.hpp"

namespace quadpips::config {
class Node;
}

namespace quadpips::perception {

struct FloorProfileSettings {
  double corridor = 0.06;  // m, half-width (xy) around the foot centres' line that the foot sweeps
  double max_rise = 0.30;  // m above the higher end: higher points are ignored (a wall, not a barrier)
  int min_points = 3;      // the height of the min_points-th highest point in the corridor (1..8)
};

// Reads a `swing_terrain:` map (config/README-perception.md); missing keys keep the defaults.
// Throws config::ConfigError naming file, line, key and expectation.
FloorProfileSettings floor_profile_settings_from_yaml(const config::Node& map);

// World z of the highest floor point (the min_points-th highest) within `corridor` of the segment
// a-b in xy and between its ends (beyond them lies what the foot does not pass over), a and b
// world points (foot centres); -infinity when fewer points are there, the
// image is empty or the corridor lies outside it.
double highest_floor_between(const msg::EgocanFloorImage& floor, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             const FloorProfileSettings& s) noexcept;

}  // namespace quadpips::perception
