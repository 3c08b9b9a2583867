#include "cli/stack_config.hpp"

#include <filesystem>

#include "common/config/config.hpp"

namespace quadpips::cli {

StackConfig load_stack_config(const std::string& path) {
  using config::Node;
  const Node root = Node::load_file(path);
  root.expect_only({"robot", "world", "hal", "executive", "estimator", "seed", "report_dir", "faults", "go2", "can", "camera_rate_hz", "perception", "regions", "region_source", "planning", "walking", "record"});
  StackConfig c;
  c.file = path;
  c.robot_yaml = config::resolve_path(root, root.get_string("robot"));
  if (!std::filesystem::exists(c.robot_yaml)) root.at("robot").fail("robot file '" + c.robot_yaml + "' does not exist");
  c.hal = root.get_enum("hal", {"sim", "go2", "can", "replay"});
  if (auto w = root.find("world")) {
    c.world_yaml = config::resolve_path(root, w->as_string());
    if (!std::filesystem::exists(c.world_yaml)) w->fail("world file '" + c.world_yaml + "' does not exist");
  } else if (c.hal == "sim") {
    root.at("world").fail("missing required key (the sim backend needs a world)");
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
                          {"regions", &c.regions_yaml}, {"planning", &c.planning_yaml}}) {
    if (auto n = root.find(key)) {
      *out = config::resolve_path(root, n->as_string());
      if (!std::filesystem::exists(*out)) n->fail("file '" + *out + "' does not exist");
    }
  }
  if (auto w = root.find("walking")) {
    w->expect_only({"gaits", "gait", "speed", "regions", "reference", "transitions", "continuous"});
    c.walking = true;
    c.gaits_yaml = config::resolve_path(*w, w->get_string_or("gaits", "gaits.yaml"));
    if (!std::filesystem::exists(c.gaits_yaml)) {
      const std::string what = "gaits file '" + c.gaits_yaml + "' does not exist";
      if (auto g = w->find("gaits")) g->fail(what);
      w->fail(what + " (the default, next to this file)");
    }
    c.gait = w->get_string_or("gait", "trot");
    c.walk_speed = w->get_double_or("speed", 0.5, 0.0, 1.5);
    c.walk_on_regions = w->get_bool_or("regions", true);
    c.walk_reference = w->get_enum_or("reference", "twist", {"twist", "swing_to"});
    c.swing_to_transitions = static_cast<int>(w->get_int_or("transitions", 4, 1, 5));
    c.walk_continuous = w->get_bool_or("continuous", false);
    if (c.walk_reference == "swing_to" && c.planning_yaml.empty()) {
      w->at("reference").fail("swing_to needs the foothold planner: give the `planning` key");
    }
  }
  c.region_source = root.get_enum_or("region_source", "perception", {"perception", "world"});
  if (c.region_source == "world" && c.hal != "sim") {
    root.at("region_source").fail("world needs the sim backend (hardware has no exact geometry)");
  }
  c.go2 = root.find("go2");
  c.can = root.find("can");
  if (c.hal == "go2" && !c.go2) root.at("go2").fail("missing required key (hal: go2 needs its section, hal/go2/README.md)");
  if (c.hal == "can" && !c.can) root.at("can").fail("missing required key (hal: can needs its section, hal/can/README.md)");
  c.seed = static_cast<std::uint64_t>(root.get_int_or("seed", 1, 0, INT64_MAX));
  c.report_dir = root.get_string_or("report_dir", "");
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
