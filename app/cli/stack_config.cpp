#include "cli/stack_config.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/config/config.hpp"

namespace quadpips::cli {

const char* method_name(Method m) {
  switch (m) {
    case Method::kNone: return "none";
    case Method::kQuadPiPS: return "quadpips";
    case Method::kSmpc: return "smpc";
    case Method::kEmMpc: return "emmpc";
  }
  return "?";
}

namespace {

namespace fs = std::filesystem;

Method parse_method(const std::string& m) {
  return m == "quadpips" ? Method::kQuadPiPS : m == "smpc" ? Method::kSmpc : m == "emmpc" ? Method::kEmMpc : Method::kNone;
}

// A robot given by name: robots/<name>.yaml next to the stack file; otherwise a path.
std::string robot_file(const std::string& stack_file, const std::string& robot) {
  if (robot.find('/') != std::string::npos || robot.ends_with(".yaml")) return robot;
  return (fs::path(stack_file).parent_path() / "robots" / (robot + ".yaml")).lexically_normal().string();
}

// A world given by name: worlds/<robot name>/<name>.yaml next to the stack file; otherwise a path.
std::string world_file(const std::string& stack_file, const std::string& robot_yaml, const std::string& world) {
  if (world.find('/') != std::string::npos || world.ends_with(".yaml")) return world;
  const std::string robot = fs::path(robot_yaml).stem().string();
  return (fs::path(stack_file).parent_path() / "worlds" / robot / (world + ".yaml")).lexically_normal().string();
}

std::string file_text(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace

std::string config_hash(const StackConfig& c) {
  std::string text;
  for (const std::string* f : {&c.file, &c.robot_yaml, &c.world_yaml, &c.perception_yaml, &c.regions_yaml, &c.planning_yaml,
                               &c.gaits_yaml, &c.control_yaml}) {
    text += *f + "\n" + (f->empty() ? std::string() : file_text(*f)) + "\n";
  }
  // The URDF the robot YAML names sits beside it (robots/<name>.urdf).
  const fs::path urdf = fs::path(c.robot_yaml).replace_extension(".urdf");
  if (fs::exists(urdf)) text += file_text(urdf.string());
  text += std::string(method_name(c.method)) + " " + c.region_source + " " + c.walk_reference + " " + c.estimator + " " +
          c.mode + " " + std::to_string(c.duration_s) + " " + std::to_string(c.walk_continuous) +
          " " + std::to_string(c.swing_to_transitions) + " " + std::to_string(c.walk_on_regions) + " " + c.gait + " " +
          std::to_string(c.walk_speed) + " " + std::to_string(c.camera_rate_hz);
  std::uint64_t h = 1469598103934665603ull;
  for (const char ch : text) {
    h ^= static_cast<unsigned char>(ch);
    h *= 1099511628211ull;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

StackConfig load_stack_config(const std::string& path, const StackOverrides& ov) {
  using config::Node;
  const Node root = Node::load_file(path);
  root.expect_only({"method", "robot", "world", "hal", "executive", "estimator", "seed", "report_dir", "faults", "go2", "can", "camera_rate_hz", "perception", "regions", "region_source", "planning", "control", "walking", "record", "trace"});
  StackConfig c;
  c.file = path;
  const std::string file_robot = config::resolve_path(root, root.get_string("robot"));
  if (ov.robot.empty()) {
    c.robot_yaml = file_robot;
    if (!fs::exists(c.robot_yaml)) root.at("robot").fail("robot file '" + c.robot_yaml + "' does not exist");
  } else {
    c.robot_yaml = robot_file(path, ov.robot);
    if (!fs::exists(c.robot_yaml)) {
      throw config::ConfigError("--robot '" + ov.robot + "': no robot file '" + c.robot_yaml +
                                "' (a robot name of config/robots/, or a robot YAML path)");
    }
  }
  c.hal = root.get_enum("hal", {"sim", "go2", "can", "replay"});
  if (!ov.world.empty()) {
    c.world_yaml = world_file(path, c.robot_yaml, ov.world);
    if (!fs::exists(c.world_yaml)) {
      throw config::ConfigError("--world '" + ov.world + "': no world file '" + c.world_yaml +
                                "' (a world name of config/worlds/<robot>/, or a world YAML path)");
    }
  } else if (auto w = root.find("world")) {
    c.world_yaml = config::resolve_path(root, w->as_string());
    // --robot with the file's world: the same world sized for the other robot (worlds/<robot>/).
    const fs::path wp(c.world_yaml);
    if (!ov.robot.empty() && wp.parent_path().filename() == fs::path(file_robot).stem()) {
      c.world_yaml = (wp.parent_path().parent_path() / fs::path(c.robot_yaml).stem() / wp.filename()).string();
      if (!fs::exists(c.world_yaml)) {
        throw config::ConfigError("--robot '" + ov.robot + "': the world '" + wp.stem().string() + "' has no version '" +
                                  c.world_yaml + "' for this robot (give --world)");
      }
    }
    if (!fs::exists(c.world_yaml)) w->fail("world file '" + c.world_yaml + "' does not exist");
  } else if (c.hal == "sim") {
    root.at("world").fail("missing required key (the sim backend needs a world)");
  }
  // The benchmark's pipeline (config/README.md): sets the expert keys below unless the file
  // gives them.
  if (!ov.method.empty()) {
    c.method = parse_method(ov.method);
    if (c.method == Method::kNone) {
      throw config::ConfigError("--method '" + ov.method + "': expected one of quadpips, smpc, emmpc");
    }
  } else if (root.has("method")) {
    c.method = parse_method(root.get_enum("method", {"quadpips", "smpc", "emmpc"}));
  }
  const Node ex = root.at("executive");
  ex.expect_only({"mode", "duration"});
  c.mode = ex.get_enum("mode", {"deterministic", "real_time"});
  // Without a duration a simulated run lasts until the trial is decided (at most the world's
  // time limit); hardware runs need one.
  c.duration_s = ex.get_double_or("duration", 0.0, 0.001, 86400.0);
  if (c.duration_s == 0.0 && c.hal != "sim") ex.at("duration").fail("missing required key (hardware runs need a duration)");
  c.estimator = root.get_enum_or("estimator", c.hal == "sim" ? "ground_truth" : "kalman", {"ground_truth", "kalman"});
  if (c.estimator == "ground_truth" && c.hal != "sim") {
    root.at("estimator").fail("ground_truth needs the sim backend (hardware has no ground truth)");
  }
  c.camera_rate_hz = root.get_double_or("camera_rate_hz", 0.0, -1.0, 1000.0);
  for (auto [key, out] : {std::pair<const char*, std::string*>{"perception", &c.perception_yaml},
                          {"regions", &c.regions_yaml}, {"planning", &c.planning_yaml},
                          {"control", &c.control_yaml}}) {
    if (auto n = root.find(key)) {
      *out = config::resolve_path(root, n->as_string());
      if (!fs::exists(*out)) n->fail("file '" + *out + "' does not exist");
    }
  }
  const bool quadpips = c.method == Method::kQuadPiPS;
  const bool method = c.method != Method::kNone;
  if (auto w = root.find("walking")) {
    w->expect_only({"gaits", "gait", "speed", "regions", "reference", "transitions", "continuous"});
    c.walking = true;
    c.gaits_yaml = config::resolve_path(*w, w->get_string_or("gaits", "gaits.yaml"));
    if (!fs::exists(c.gaits_yaml)) {
      const std::string what = "gaits file '" + c.gaits_yaml + "' does not exist";
      if (auto g = w->find("gaits")) g->fail(what);
      w->fail(what + " (the default, next to this file)");
    }
    c.gait = w->get_string_or("gait", "trot");
    c.walk_speed = w->get_double_or("speed", 0.5, 0.0, 1.5);
    c.walk_on_regions = w->get_bool_or("regions", true);
    // method: quadpips walks on the planner's stances, continuously, five transitions a reference;
    // the baselines on the twist.
    c.walk_reference = w->get_enum_or("reference", quadpips ? "swing_to" : "twist", {"twist", "swing_to"});
    if (method && !quadpips && c.walk_reference == "swing_to") {
      w->at("reference").fail(std::string("swing_to is QuadPiPS's reference; method ") + method_name(c.method) +
                              " walks on the twist (drop the key or the method)");
    }
    c.swing_to_transitions = static_cast<int>(w->get_int_or("transitions", quadpips ? 5 : 4, 1, 5));
    c.walk_continuous = w->get_bool_or("continuous", quadpips);
  } else if (method) {
    root.at("walking").fail(std::string("missing required key (method ") + method_name(c.method) +
                            " walks the robot: give at least `walking: {gaits: gaits.yaml}`)");
  }
  if (c.walking && c.walk_reference == "swing_to" && c.planning_yaml.empty()) {
    (root.has("method") && !root.has("planning") ? root.at("method") : root.at("walking"))
        .fail("swing_to needs the foothold planner: give the `planning` key");
  }
  // Region sources: QuadPiPS and S-MPC perceive superpixel regions, EM-MPC its elevation map.
  const char* source_default = c.method == Method::kEmMpc ? "elevation_map" : "perception";
  c.region_source = root.get_enum_or("region_source", source_default, {"perception", "elevation_map", "world"});
  if (c.region_source == "world" && c.hal != "sim") {
    root.at("region_source").fail("world needs the sim backend (hardware has no exact geometry)");
  }
  const bool needs_egocan = method && c.method != Method::kEmMpc;
  if ((needs_egocan && c.perception_yaml.empty()) || (method && c.regions_yaml.empty())) {
    root.at(c.regions_yaml.empty() ? "regions" : "perception")
        .fail(std::string("missing required key (method ") + method_name(c.method) + " perceives its regions)");
  }
  // EM-MPC's map is its whole perception: no egocan or steppability network runs for it.
  if (c.method == Method::kEmMpc) c.perception_yaml.clear();
  if (c.region_source == "elevation_map" && c.regions_yaml.empty()) {
    root.at("regions").fail("missing required key (region_source elevation_map reads its `elevation_map` and `em_planes` maps)");
  }
  // The baselines plan no footholds: no torso or foothold search runs for them.
  if (method && !quadpips) c.planning_yaml.clear();
  if (ov.seed >= 0) c.seed = static_cast<std::uint64_t>(ov.seed);
  c.go2 = root.find("go2");
  c.can = root.find("can");
  if (c.hal == "go2" && !c.go2) root.at("go2").fail("missing required key (hal: go2 needs its section, hal/go2/README.md)");
  if (c.hal == "can" && !c.can) root.at("can").fail("missing required key (hal: can needs its section, hal/can/README.md)");
  if (ov.seed < 0) c.seed = static_cast<std::uint64_t>(root.get_int_or("seed", 1, 0, INT64_MAX));
  c.report_dir = root.get_string_or("report_dir", "");
  c.trace = root.get_bool_or("trace", false);
  c.record_path = root.get_string_or("record", "");
  if (c.hal == "replay") {
    root.at("hal").fail("replay is not configured here: run `quadpips replay LOG` (it takes the recorded run's config)");
  }
  if (auto faults = root.find("faults")) {
    if (faults->size() > hal::FaultInjectionHal::kMaxFaults) {
      faults->fail("at most " + std::to_string(hal::FaultInjectionHal::kMaxFaults) + " faults");
    }
    for (std::size_t i = 0; i < faults->size(); ++i) {
      const Node f = (*faults)[i];
      f.expect_only({"kind", "start", "duration", "joint"});
      hal::Fault fault;
      const std::string kind = f.get_enum("kind", {"nan_joint", "frozen_imu", "drop_snapshots", "corrupt_depth"});
      fault.kind = kind == "nan_joint"        ? hal::Fault::Kind::kNanJoint
                   : kind == "frozen_imu"     ? hal::Fault::Kind::kFrozenImu
                   : kind == "drop_snapshots" ? hal::Fault::Kind::kDropSnapshots
                                              : hal::Fault::Kind::kCorruptDepth;
      fault.start = from_seconds(f.get_double("start", 0.0, 86400.0));
      fault.duration = from_seconds(f.get_double("duration", 0.0, 86400.0));
      fault.joint = static_cast<int>(f.get_int_or("joint", 0, 0, 11));
      c.faults.push_back(fault);
    }
  }
  return c;
}

}  // namespace quadpips::cli
