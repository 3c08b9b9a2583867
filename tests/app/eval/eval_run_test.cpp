// quadpips eval end to end, as a user runs it: a small benchmark (2 short worlds x 3 methods x 2
// seeds, --jobs 2) with one trial made to crash, then a resumed run, then the --emit-jobs /
// GNU parallel / --collect round trip.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <string>

#include "common/testing/subprocess.hpp"

namespace {

namespace fs = std::filesystem;

using quadpips::testing::run_command;
using quadpips::testing::source_path;
using Result = quadpips::testing::CommandResult;

std::string worlds() { return source_path("tests/app/eval/worlds/short_flat.yaml") + "," + source_path("tests/app/eval/worlds/short_step.yaml"); }

nlohmann::json load(const fs::path& p) {
  std::ifstream f(p);
  return nlohmann::json::parse(f);
}

class SmallBenchmark : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    out_ = fs::temp_directory_path() / "quadpips_eval_run";
    fs::remove_all(out_);
    first_ = run_command(command());
  }
  static std::string command() {
    return std::string(QUADPIPS_BINARY) + " eval --config " + source_path("config/benchmark.yaml") + " --robot go2 --worlds " + worlds() +
           " --methods quadpips,smpc,emmpc --trials 2 --jobs 2 --runner 'bash " + source_path("tests/app/eval/crash_runner.sh") +
           "' --out " + out_.string();
  }
  static fs::path out_;
  static Result first_;
};
fs::path SmallBenchmark::out_;
Result SmallBenchmark::first_;

TEST_F(SmallBenchmark, ResultsAgreeWithEveryTrialAndTheCrashIsRecorded) {
  ASSERT_EQ(first_.code, 0) << first_.out;
  const auto j = load(out_ / "results.json");
  ASSERT_EQ(j["trials"].size(), 12u) << first_.out;
  std::map<std::string, std::map<std::string, int>> successes;
  int crashed = 0;
  for (const auto& t : j["trials"]) {
    const fs::path d = out_ / t["dir"].get<std::string>();
    ASSERT_TRUE(fs::exists(d / "eval.json")) << d;
    const bool is_crash = t["method"] == "smpc" && t["world"] == "short_step" && t["seed"] == 2;
    if (is_crash) {
      EXPECT_EQ(t["outcome"], "crashed");
      EXPECT_EQ(t["exit_code"], -11);
      ++crashed;
      continue;
    }
    const auto own = load(d / "trial.json");
    EXPECT_EQ(t["outcome"], own["outcome"]) << d;
    EXPECT_NE(t["outcome"], "running") << d;
    EXPECT_DOUBLE_EQ(t["sim_time"].get<double>(), own["time"].get<double>());
    EXPECT_GT(t["wall_s"].get<double>(), 0.0);
    EXPECT_FALSE(t["config_hash"].get<std::string>().empty());
    if (own["outcome"] == "success") ++successes[t["world"]][t["method"]];
  }
  EXPECT_EQ(crashed, 1) << "the others finished";
  for (const auto& [world, row] : j["summary"]["go2"].items()) {
    if (world == "total") continue;
    for (const auto& [method, cell] : row.items()) {
      EXPECT_EQ(cell["successes"].get<int>(), successes[world][method]) << world << " " << method;
      EXPECT_EQ(cell["trials"].get<int>(), 2);
    }
  }
  // results.csv: a header and one row per trial.
  std::ifstream csv(out_ / "results.csv");
  int rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 13);
}

TEST_F(SmallBenchmark, ReportHasABarPerWorldAndMethodAndACurvePerTrial) {
  ASSERT_EQ(first_.code, 0);
  std::ifstream f(out_ / "report.html");
  const std::string html((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const auto j = load(out_ / "results.json");
  const std::regex bar("<rect class=\"bar\" data-robot=\"go2\" data-world=\"([a-z_]+)\" data-method=\"([a-z]+)\" data-successes=\"([0-9]+)\"");
  int bars = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), bar); it != std::sregex_iterator(); ++it) {
    ++bars;
    EXPECT_EQ(std::stoi((*it)[3]), j["summary"]["go2"][(*it)[1].str()][(*it)[2].str()]["successes"].get<int>());
  }
  EXPECT_EQ(bars, 6);
  const std::regex curve("<polyline class=\"curve\"");
  EXPECT_EQ(std::distance(std::sregex_iterator(html.begin(), html.end(), curve), std::sregex_iterator()), 12);
}

TEST_F(SmallBenchmark, AResumedRunRerunsNothing) {
  ASSERT_EQ(first_.code, 0);
  std::map<std::string, fs::file_time_type> before;
  for (const auto& e : fs::recursive_directory_iterator(out_ / "trials")) {
    if (e.path().filename() == "trial.json" || e.path().filename() == "eval.json") before[e.path().string()] = fs::last_write_time(e.path());
  }
  const Result again = run_command(command());
  ASSERT_EQ(again.code, 0) << again.out;
  EXPECT_NE(again.out.find("12 already finished"), std::string::npos) << again.out;
  EXPECT_NE(again.out.find("0 to run"), std::string::npos) << again.out;
  for (const auto& [path, t] : before) EXPECT_EQ(fs::last_write_time(path), t) << path;
}

TEST(EvalJobs, EmittedCommandsRunUnderParallelAndCollectIntoTheResultOfOneRun) {
  if (run_command("command -v parallel").code != 0) GTEST_SKIP() << "GNU parallel is not installed (toolchains/install-deps.sh installs it)";
  const fs::path dir = fs::temp_directory_path() / "quadpips_eval_jobs";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string jobs = (dir / "jobs.txt").string();
  const Result emit = run_command(std::string(QUADPIPS_BINARY) + " eval --config " + source_path("config/benchmark.yaml") + " --robot go2 --worlds " +
                         source_path("tests/app/eval/worlds/short_flat.yaml") + " --methods smpc --trials 2 --out " + (dir / "part").string() +
                         " --emit-jobs " + jobs);
  ASSERT_EQ(emit.code, 0) << emit.out;
  std::ifstream f(jobs);
  int lines = 0;
  for (std::string line; std::getline(f, line);) ++lines;
  ASSERT_EQ(lines, 2);
  const Result par = run_command("parallel -j 2 < " + jobs);
  ASSERT_EQ(par.code, 0) << par.out;
  const Result col = run_command(std::string(QUADPIPS_BINARY) + " eval --config " + source_path("config/benchmark.yaml") + " --collect " +
                        (dir / "part").string() + " --out " + (dir / "merged").string());
  ASSERT_EQ(col.code, 0) << col.out;
  const auto j = load(dir / "merged" / "results.json");
  ASSERT_EQ(j["trials"].size(), 2u);
  for (const auto& t : j["trials"]) {
    const auto own = load(dir / "part" / t["dir"].get<std::string>() / "trial.json");
    EXPECT_EQ(t["outcome"], own["outcome"]);
  }
  EXPECT_TRUE(fs::exists(dir / "merged" / "report.html"));

  // The same seeds run directly give the same results, apart from the wall-clock fields (wall
  // time, per-task execution times) and the command line.
  const Result direct = run_command(std::string(QUADPIPS_BINARY) + " eval --config " + source_path("config/benchmark.yaml") +
                                    " --robot go2 --worlds " + source_path("tests/app/eval/worlds/short_flat.yaml") +
                                    " --methods smpc --trials 2 --jobs 2 --out " + (dir / "direct").string());
  ASSERT_EQ(direct.code, 0) << direct.out;
  const auto strip = [](nlohmann::json r) {
    r.erase("wall_s_total");
    r.erase("command");
    for (auto& t : r["trials"]) {
      t.erase("wall_s");
      t.erase("timing");
    }
    return r;
  };
  const auto d = load(dir / "direct" / "results.json");
  EXPECT_EQ(strip(d)["trials"], strip(j)["trials"]);
  EXPECT_EQ(strip(d)["summary"], strip(j)["summary"]);
}

TEST(EvalCli, HelpDocumentsEveryFlag) {
  const Result r = run_command(std::string(QUADPIPS_BINARY) + " eval --help");
  EXPECT_EQ(r.code, 0);
  for (const char* flag : {"--robot", "--worlds", "--methods", "--trials", "--jobs", "--config", "--out", "--emit-jobs", "--collect",
                           "--trial-timeout", "--runner", "--first-seed"}) {
    EXPECT_NE(r.out.find(flag), std::string::npos) << flag;
  }
  const Result bad = run_command(std::string(QUADPIPS_BINARY) + " eval --methods quadpips,nope --out /tmp/quadpips_eval_bad");
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.out.find("'nope' is not one of"), std::string::npos) << bad.out;
}

}  // namespace
