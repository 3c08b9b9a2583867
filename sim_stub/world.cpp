#include "sim_stub/world.hpp"

#include <cmath>
#include <numbers>

#include "common/config/config.hpp"

namespace quadpips::sim {

using config::Node;

const char* shape_name(Shape s) {
  switch (s) {
    case Shape::kBox: return "box";
    case Shape::kCylinder: return "cylinder";
    case Shape::kSphere: return "sphere";
    case Shape::kCapsule: return "capsule";
    case Shape::kWedge: return "wedge";
  }
  return "?";
}

const char* role_name(Role r) {
  switch (r) {
    case Role::kTerrain: return "terrain";
    case Role::kObstacle: return "obstacle";
    case Role::kHazard: return "hazard";
  }
  return "?";
}

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kMaxCoord = 1000.0;  // m: anything larger is a typo
constexpr double kMinSize = 1e-3;     // m: MuJoCo needs a positive size
constexpr double kMaxSize = 1000.0;

Role parse_role(const Node& n, bool allow_obstacle) {
  const std::string s = allow_obstacle ? n.as_enum({"terrain", "obstacle", "hazard"}) : n.as_enum({"terrain", "hazard"});
  if (s == "terrain") return Role::kTerrain;
  if (s == "obstacle") return Role::kObstacle;
  return Role::kHazard;
}

LabelPolicy parse_label(const Node& n) {
  const std::string s = n.as_enum({"auto", "steppable", "passable", "nonpassable"});
  if (s == "steppable") return LabelPolicy::kSteppable;
  if (s == "passable") return LabelPolicy::kPassable;
  if (s == "nonpassable") return LabelPolicy::kNonPassable;
  return LabelPolicy::kAuto;
}

Eigen::Vector3d vec3(const Node& parent, std::string_view key, double lo, double hi) {
  const auto a = parent.get_array<3>(key, lo, hi);
  return {a[0], a[1], a[2]};
}

WorldGeom parse_geom(const Node& g, std::size_t index) {
  WorldGeom out;
  out.line = g.line();
  if (!g.is_map()) g.fail("expected a map {shape: ..., ...}");
  const std::string shape = g.get_enum("shape", {"box", "cylinder", "sphere", "capsule", "wedge"});
  if (shape == "box") {
    g.expect_only({"shape", "size", "pos", "rpy", "role", "label", "name"});
    out.shape = Shape::kBox;
    out.size = vec3(g, "size", kMinSize, kMaxSize);
  } else if (shape == "wedge") {
    g.expect_only({"shape", "size", "pos", "yaw", "role", "label", "name"});
    out.shape = Shape::kWedge;
    out.size = vec3(g, "size", kMinSize, kMaxSize);
    out.rpy.z() = g.get_double_or("yaw", 0.0, -2.0 * kPi, 2.0 * kPi);
  } else if (shape == "sphere") {
    // rpy is accepted (and meaningless) so that generated files may carry it uniformly.
    g.expect_only({"shape", "radius", "pos", "rpy", "role", "label", "name"});
    out.shape = Shape::kSphere;
    out.radius = g.get_double("radius", kMinSize, kMaxSize);
    out.size = Eigen::Vector3d::Constant(2.0 * out.radius);
  } else {
    g.expect_only({"shape", "radius", "length", "pos", "rpy", "role", "label", "name"});
    out.shape = shape == "cylinder" ? Shape::kCylinder : Shape::kCapsule;
    out.radius = g.get_double("radius", kMinSize, kMaxSize);
    out.length = g.get_double("length", kMinSize, kMaxSize);
    if (out.shape == Shape::kCapsule && out.length < 2.0 * out.radius) {
      g.at("length").fail("a capsule's length is tip to tip and must be at least 2 * radius (" +
                          std::to_string(2.0 * out.radius) + ")");
    }
    out.size = Eigen::Vector3d(2.0 * out.radius, 2.0 * out.radius, out.length);
  }
  out.pos = vec3(g, "pos", -kMaxCoord, kMaxCoord);
  if (g.has("rpy")) out.rpy = vec3(g, "rpy", -2.0 * kPi, 2.0 * kPi);
  if (auto r = g.find("role")) out.role = parse_role(*r, true);
  if (auto l = g.find("label")) out.label = parse_label(*l);
  out.name = g.get_string_or("name", "geoms[" + std::to_string(index) + "]");
  if (out.name.empty() || out.name == "ground") g.at("name").fail("expected a non-empty name other than 'ground'");
  return out;
}

}  // namespace

World parse_world(const Node& root) {
  root.expect_only({"name", "start", "goal", "time_limit", "ground", "trial", "geoms", "features"});
  World w;
  w.file = root.file();
  w.name = root.get_string("name");
  if (w.name.empty()) root.at("name").fail("expected a non-empty world name");

  const Node start = root.at("start");
  start.expect_only({"x", "y", "yaw"});
  w.start.x = start.get_double("x", -kMaxCoord, kMaxCoord);
  w.start.y = start.get_double("y", -kMaxCoord, kMaxCoord);
  w.start.yaw = start.get_double_or("yaw", 0.0, -2.0 * kPi, 2.0 * kPi);

  const Node goal = root.at("goal");
  goal.expect_only({"x", "y", "radius"});
  w.goal.x = goal.get_double("x", -kMaxCoord, kMaxCoord);
  w.goal.y = goal.get_double("y", -kMaxCoord, kMaxCoord);
  w.goal.radius = goal.get_double_or("radius", 0.25, 0.01, 100.0);
  if (std::hypot(w.goal.x - w.start.x, w.goal.y - w.start.y) <= w.goal.radius) {
    goal.fail("the start already lies within the goal radius");
  }

  w.time_limit = root.get_double("time_limit", 0.1, 3600.0);

  if (auto ground = root.find("ground")) {
    ground->expect_only({"z", "role", "label"});
    w.ground.z = ground->get_double_or("z", 0.0, -kMaxCoord, kMaxCoord);
    if (auto r = ground->find("role")) w.ground.role = parse_role(*r, false);
    if (auto l = ground->find("label")) w.ground.label = parse_label(*l);
  }

  if (auto features = root.find("features")) {
    for (std::size_t i = 0; i < features->size(); ++i) {
      const config::Node f = (*features)[i];
      f.expect_only({"name", "progress"});
      w.features.push_back({f.get_string("name"), f.get_double("progress", 0.0, 1.0)});
    }
  }
  if (auto trial = root.find("trial")) {
    trial->expect_only({"start_xy", "start_yaw"});
    w.trial.start_xy = trial->get_double_or("start_xy", 0.0, 0.0, 10.0);
    w.trial.start_yaw = trial->get_double_or("start_yaw", 0.0, 0.0, kPi);
  }

  if (auto geoms = root.find("geoms")) {
    if (!geoms->is_sequence()) geoms->fail("expected a sequence of geoms");
    const std::size_t n = geoms->size();
    w.geoms.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Node g = (*geoms)[i];
      w.geoms.push_back(parse_geom(g, i));
      for (std::size_t j = 0; j < i; ++j) {
        if (w.geoms[j].name == w.geoms[i].name) g.at("name").fail("name '" + w.geoms[i].name + "' is used twice");
      }
    }
  }
  return w;
}

World load_world(const std::string& path) { return parse_world(Node::load_file(path)); }

World load_world_string(const std::string& text, const std::string& name) {
  return parse_world(Node::load_string(text, name));
}

}  // namespace quadpips::sim
