#pragma once
// The stack configuration (config/stack.yaml): which robot, which world (simulation), which HAL
// backend, which executive mode. Validated strictly at start-up (common/config).
#include <cstdint>
#include <string>
#include <vector>

#include "common/config/config.hpp"
#include "hal/fault/fault_hal.hpp"
#include <optional>

namespace quadpips::cli {

// The pipelines of the paper's benchmark (Sec. VIII-B); `method:` selects one and sets the expert
// keys it implies (config/README.md).
enum class Method : std::uint8_t {
  kNone = 0,  // no `method:` key: the expert keys alone
  kQuadPiPS,  // egocan -> superpixels -> regions -> torso A* -> foothold A* -> swing TO -> MPC reference
  kSmpc,      // superpixel regions; the MPC on a twist toward the goal, footholds onto the regions
  kEmMpc,     // elevation-map regions (perception/elevation_map); the MPC of kSmpc on them
};
const char* method_name(Method m);

struct StackConfig {
  std::string file;          // the YAML it came from
  Method method = Method::kNone;
  std::string robot_yaml;    // resolved path
  std::string world_yaml;    // resolved path ("" on hardware)
  std::string hal;           // sim | go2 | can | replay
  std::string mode;          // deterministic | real_time
  std::string estimator = "ground_truth";  // ground_truth (simulation trials) | kalman
  double duration_s = 0.0;   // run length (s of logical time); 0: until the sim trial is decided
  std::uint64_t seed = 1;    // trial seed (sensor noise, start jitter)
  double camera_rate_hz = 0; // sim: 0 the robot's camera rate, < 0 no camera
  std::string perception_yaml;  // egocan settings ("" = the perception chain is not run)
  std::string regions_yaml;     // superpixels + convex regions settings
  std::string planning_yaml;    // torso and foothold search settings
  std::string control_yaml;     // the controllers' per-robot tunables ("" = the code's defaults)
  // Where the planners' regions come from: perception (egocan -> superpixels -> regions),
  // elevation_map (the EM-MPC baseline's map and plane segmentation, from the same depth frames)
  // or world (sim only: the world's exact geometry, sim_stub/terrain_regions.hpp).
  std::string region_source = "perception";
  // walking: (absent: the robot stands) the MPC walks it to the goal with this gait.
  bool walking = false;
  std::string gaits_yaml;       // resolved path of the gaits file
  std::string gait = "trot";    // its gait
  double walk_speed = 0.5;      // m/s toward the goal
  bool walk_on_regions = true;  // footholds snapped to the perceived planar regions
  // twist: the MPC walks on an operator twist toward the goal, choosing its own footholds;
  // swing_to: the foothold planner's stances, through the swing TO, are the MPC's reference.
  std::string walk_reference = "twist";
  int swing_to_transitions = 4;  // stance transitions per swing-TO reference (swing_to)
  bool walk_continuous = false;  // swing_to: the plan's next stances continue the reference (no stop)
  std::string report_dir;    // where run writes its report ("" = none)
  std::string record_path;   // record: the HAL traffic into this .qlog ("" = no recording)
  bool trace = false;        // trace: trace.csv with the report (not in the hash: it changes no output)
  std::string replay_log;    // hal: replay, the log it serves (set by `quadpips replay`)
  std::vector<hal::Fault> faults;
  std::optional<config::Node> go2;  // the `go2:` section (hal: go2), read by hal/go2
  std::optional<config::Node> can;  // the `can:` section (hal: can), read by hal/can  // injected at the HAL boundary (drills in sim or replay)
};

// A hash (FNV-1a 64, 16 hex digits) of the resolved configuration: every file it names (stack,
// robot, URDF, world, perception, regions, planning, gaits, control) and the resolved keys but the seed, so
// two trials with the same hash ran the same configuration (seeds apart).
std::string config_hash(const StackConfig& c);

// What `quadpips run` may override on the command line; empty / negative: keep the file's.
struct StackOverrides {
  std::string robot;   // a robot name (config/robots/<name>.yaml next to the stack file) or a path
  std::string world;   // a world name (worlds/<robot>/<name>.yaml next to the stack file) or a path
  std::string method;  // quadpips | smpc | emmpc
  std::int64_t seed = -1;
};

// Throws quadpips::config::ConfigError with the one-line message (an override that names no
// file says so, with the paths it tried).
StackConfig load_stack_config(const std::string& path, const StackOverrides& overrides = {});

}  // namespace quadpips::cli
