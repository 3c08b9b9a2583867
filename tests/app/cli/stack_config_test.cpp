// The stack configuration's `method:` and the command-line overrides (app/cli/stack_config):
// what each method sets, what an explicit key keeps, and the one-line errors.
#include "cli/stack_config.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include "common/testing/source_tree.hpp"

namespace quadpips::cli {
namespace {

namespace fs = std::filesystem;

std::string src(const std::string& rel) { return ::quadpips::testing::source_path(rel); }

std::string benchmark() { return src("config/benchmark.yaml"); }

// A stack file beside config/ (so its relative paths resolve), removed at the end of the test.
struct TempStack {
  fs::path path;
  explicit TempStack(const std::string& text, const std::string& name = "stack_config_test") {
    path = fs::path(src("config")) / ("." + name + ".yaml");
    std::ofstream(path) << text;
  }
  ~TempStack() { fs::remove(path); }
};

std::string error_of(const std::string& file, const StackOverrides& ov = {}) {
  try {
    load_stack_config(file, ov);
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(StackMethod, EachMethodSetsItsPipeline) {
  StackOverrides ov;
  ov.method = "quadpips";
  StackConfig q = load_stack_config(benchmark(), ov);
  EXPECT_EQ(q.method, Method::kQuadPiPS);
  EXPECT_EQ(q.walk_reference, "swing_to");
  EXPECT_TRUE(q.walk_continuous);
  EXPECT_EQ(q.swing_to_transitions, 5);
  EXPECT_EQ(q.region_source, "perception");
  EXPECT_FALSE(q.planning_yaml.empty());
  EXPECT_FALSE(q.perception_yaml.empty());

  ov.method = "smpc";
  StackConfig s = load_stack_config(benchmark(), ov);
  EXPECT_EQ(s.method, Method::kSmpc);
  EXPECT_EQ(s.walk_reference, "twist");
  EXPECT_TRUE(s.walk_on_regions);
  EXPECT_EQ(s.region_source, "perception");
  EXPECT_TRUE(s.planning_yaml.empty()) << "the baselines plan no footholds";
  EXPECT_FALSE(s.perception_yaml.empty());

  ov.method = "emmpc";
  StackConfig e = load_stack_config(benchmark(), ov);
  EXPECT_EQ(e.method, Method::kEmMpc);
  EXPECT_EQ(e.walk_reference, "twist");
  EXPECT_EQ(e.region_source, "elevation_map");
  EXPECT_TRUE(e.perception_yaml.empty()) << "EM-MPC runs no egocan";
  EXPECT_FALSE(e.regions_yaml.empty());
  // The hash names the configuration, not the trial: seeds share it, methods do not.
  StackOverrides a, b;
  a.seed = 1;
  b.seed = 7;
  EXPECT_EQ(config_hash(load_stack_config(benchmark(), a)), config_hash(load_stack_config(benchmark(), b)));
  EXPECT_NE(config_hash(q), config_hash(s));
}

TEST(StackMethod, OverridesPickRobotWorldAndSeed) {
  StackOverrides ov;
  ov.robot = "go2";
  StackConfig c = load_stack_config(benchmark(), ov);
  EXPECT_EQ(fs::path(c.robot_yaml).filename(), "go2.yaml");
  EXPECT_EQ(fs::path(c.world_yaml).parent_path().filename(), "go2") << "the file's world, for the other robot";
  ov.world = "stairs";
  ov.seed = 42;
  c = load_stack_config(benchmark(), ov);
  EXPECT_EQ(fs::path(c.world_yaml).filename(), "stairs.yaml");
  EXPECT_EQ(fs::path(c.world_yaml).parent_path().filename(), "go2");
  EXPECT_EQ(c.seed, 42u);
  ov.world = src("tests/app/eval/worlds/short_flat.yaml");
  EXPECT_EQ(load_stack_config(benchmark(), ov).world_yaml, ov.world);
}

TEST(StackMethod, BadOverridesAndMethodsSayWhat) {
  StackOverrides ov;
  ov.world = "no_such_world";
  EXPECT_NE(error_of(benchmark(), ov).find("--world 'no_such_world': no world file"), std::string::npos) << error_of(benchmark(), ov);
  ov = {};
  ov.robot = "spot";
  EXPECT_NE(error_of(benchmark(), ov).find("--robot 'spot'"), std::string::npos);
  ov = {};
  ov.method = "rl";
  EXPECT_NE(error_of(benchmark(), ov).find("expected one of quadpips, smpc, emmpc"), std::string::npos);
  {
    TempStack t("method: smpc\nrobot: robots/go2.yaml\nworld: worlds/go2/flat.yaml\nhal: sim\nexecutive: {mode: deterministic}\n"
                "perception: perception.yaml\nregions: regions.yaml\nwalking: {gaits: gaits.yaml, reference: swing_to}\n");
    EXPECT_NE(error_of(t.path.string()).find("swing_to is QuadPiPS's reference"), std::string::npos) << error_of(t.path.string());
  }
  {
    TempStack t("method: quadpips\nrobot: robots/go2.yaml\nworld: worlds/go2/flat.yaml\nhal: sim\nexecutive: {mode: deterministic}\n"
                "perception: perception.yaml\nregions: regions.yaml\nwalking: {gaits: gaits.yaml}\n");
    EXPECT_NE(error_of(t.path.string()).find("needs the foothold planner"), std::string::npos) << error_of(t.path.string());
  }
  {
    TempStack t("method: emmpc\nrobot: robots/go2.yaml\nworld: worlds/go2/flat.yaml\nhal: sim\nexecutive: {mode: deterministic}\n"
                "walking: {gaits: gaits.yaml}\n");
    const std::string e = error_of(t.path.string());
    EXPECT_NE(e.find("key 'regions'"), std::string::npos) << e;
  }
  {  // An explicit expert key stays as given.
    TempStack t("method: quadpips\nrobot: robots/go2.yaml\nworld: worlds/go2/flat.yaml\nhal: sim\nexecutive: {mode: deterministic}\n"
                "perception: perception.yaml\nregions: regions.yaml\nplanning: planning.yaml\n"
                "walking: {gaits: gaits.yaml, transitions: 3, continuous: false}\n");
    const StackConfig c = load_stack_config(t.path.string());
    EXPECT_EQ(c.swing_to_transitions, 3);
    EXPECT_FALSE(c.walk_continuous);
    EXPECT_EQ(c.walk_reference, "swing_to");
  }
}

}  // namespace
}  // namespace quadpips::cli
