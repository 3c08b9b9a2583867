// QuadPiPS crosses the paper's worlds (Sec. VI-B) from perceived regions with one configuration
// per robot (config/benchmark.yaml): one seeded trial of every listed robot and world through
// `quadpips eval`, each asserted `success`. Seed 1 unless the entry names another: where seed 1
// stalls, the lowest seed that crosses guards the world against regressions (docs/benchmark.md
// says which and why). The list holds the pairs the configuration crosses today; docs/benchmark.md
// has the 10-trial figures and the pairs still missing, which join the list as they are fixed.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "common/testing/subprocess.hpp"

namespace {

namespace fs = std::filesystem;

struct Crossing {
  const char* robot;
  const char* world;
  unsigned seed = 1;
};

const Crossing kCrossings[] = {
    {"anymal_c", "ramp"},
    {"anymal_c", "stairs"},
    {"anymal_c", "rubble"},
    {"anymal_c", "balance_beam"},
    {"anymal_c", "ramped_balance_beam"},
    {"anymal_c", "ramped_stepping_stones"},
    {"anymal_c", "sparse_stepping_stones"},
    {"anymal_c", "obstructed_balance_beam"},
    {"anymal_c", "winding_balance_beam"},
    {"go2", "ramp"},
    {"go2", "stairs"},
    {"go2", "rubble"},
    {"go2", "balance_beam"},
    {"go2", "ramped_balance_beam"},
    {"go2", "ramped_stepping_stones"},
    {"go2", "sparse_stepping_stones"},
    {"go2", "obstructed_balance_beam"},
    {"go2", "winding_balance_beam"},
};

class Traversal : public ::testing::TestWithParam<Crossing> {
 protected:
  // One eval per robot and seed over all its listed worlds, two trials at once.
  static void SetUpTestSuite() {
    std::map<std::pair<std::string, unsigned>, std::string> worlds;
    for (const auto& c : kCrossings) {
      std::string& list = worlds[{c.robot, c.seed}];
      list += (list.empty() ? "" : ",") + std::string(c.world);
    }
    for (const auto& [key, list] : worlds) {
      const auto& [robot, seed] = key;
      const fs::path out = fs::temp_directory_path() / "quadpips_traversal" / (robot + "_seed" + std::to_string(seed));
      fs::remove_all(out);
      const auto r = quadpips::testing::run_command(
          std::string(QUADPIPS_BINARY) + " eval --config " + quadpips::testing::source_path("config/benchmark.yaml") +
          " --robot " + robot + " --worlds " + list + " --methods quadpips --trials 1 --first-seed " + std::to_string(seed) +
          " --jobs 2 --out " + out.string());
      logs_[robot] += r.out;
      if (r.code != 0) continue;
      std::ifstream f(out / "results.json");
      const nlohmann::json results = nlohmann::json::parse(f);
      for (const auto& t : results["trials"]) trials_[robot + "/" + t["world"].get<std::string>()] = t;
    }
  }
  static std::map<std::string, std::string> logs_;
  static std::map<std::string, nlohmann::json> trials_;
};
std::map<std::string, std::string> Traversal::logs_;
std::map<std::string, nlohmann::json> Traversal::trials_;

TEST_P(Traversal, ReachesTheGoalWithoutAFall) {
  const Crossing c = GetParam();
  const auto it = trials_.find(std::string(c.robot) + "/" + c.world);
  ASSERT_NE(it, trials_.end()) << "no trial recorded; quadpips eval said:\n" << logs_[c.robot];
  const auto& t = it->second;
  EXPECT_EQ(t["outcome"], "success") << c.robot << " " << c.world << ": " << t["outcome"] << " at " << t["sim_time"] << " s, progress "
                                     << t["progress"] << " (" << t["reason"] << "); trial directory " << t["dir"];
}

INSTANTIATE_TEST_SUITE_P(PaperWorlds, Traversal, ::testing::ValuesIn(kCrossings), [](const ::testing::TestParamInfo<Crossing>& p) {
  return std::string(p.param.robot) + "_" + p.param.world;
});

}  // namespace
