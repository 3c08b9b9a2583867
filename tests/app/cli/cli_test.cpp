#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "common/testing/subprocess.hpp"

namespace {

using Result = quadpips::testing::CommandResult;

Result run(const std::string& args) { return quadpips::testing::run_command(std::string(QUADPIPS_BINARY) + " " + args); }

TEST(Cli, HelpListsEverySubcommand) {
  const Result r = run("--help");
  EXPECT_EQ(r.code, 0);
  for (const char* sub : {"run", "bench", "replay", "timing", "version"}) {
    EXPECT_NE(r.out.find(sub), std::string::npos) << sub;
  }
  for (const char* sub : {"run", "replay", "timing", "version", "bench"}) {
    const Result h = run(std::string(sub) + " --help");
    EXPECT_EQ(h.code, 0) << sub << ": " << h.out;
    EXPECT_NE(h.out.find("sage"), std::string::npos) << sub << ": " << h.out;
  }
}

TEST(Cli, VersionNamesArchitecture) {
  const Result r = run("version");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("quadpips 0."), std::string::npos) << r.out;
}

TEST(Cli, BadStackConfigStopsStartupWithOneLine) {
  const auto dir = std::filesystem::temp_directory_path() / "quadpips_cli_test";
  std::filesystem::create_directories(dir);
  const auto bad = dir / "bad_stack.yaml";
  std::ofstream(bad) << "robot: " << quadpips::testing::source_path("config/robots/go2.yaml") << "\nhal: sim\nworld: nowhere.yaml\n"
                     << "executive: {mode: deterministic, duration: 1.0}\n";
  Result r = run("run --config " + bad.string());
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("bad_stack.yaml:3: key 'world': world file"), std::string::npos) << r.out;
  std::ofstream(bad) << "robot: " << quadpips::testing::source_path("config/robots/go2.yaml") << "\nhal: warp\n";
  r = run("run --config " + bad.string());
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("key 'hal': expected one of: sim, go2, can, replay, got 'warp'"), std::string::npos) << r.out;
}

// Arguments that cannot make a run stop it at start-up, naming what was wrong (before: inf ran 0
// ticks, nan and -1 were ignored, a directory as config threw 'basic_filebuf::underflow error',
// an unwritable report directory was found only after the whole run).
TEST(Cli, BadRunArgumentsStopBeforeTheRun) {
  const std::string stack = " --config " + quadpips::testing::source_path("config/stack.yaml");
  for (const char* d : {"inf", "nan", "-1", "0"}) {
    const Result r = run("run" + stack + " --duration " + d);
    EXPECT_EQ(r.code, 1) << d;
    EXPECT_NE(r.out.find(std::string("--duration ") + d + ": expected seconds in (0, 86400]"), std::string::npos) << r.out;
  }
  const auto dir = std::filesystem::temp_directory_path() / "quadpips_cli_test" / "a_directory.yaml";
  std::filesystem::create_directories(dir);
  Result r = run("run --config " + dir.string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find(dir.string() + ": is a directory, expected a YAML file"), std::string::npos) << r.out;
  const auto file = std::filesystem::temp_directory_path() / "quadpips_cli_test" / "a_file";
  std::ofstream(file) << "x";
  r = run("run" + stack + " --duration 5 --report-dir " + (file / "report").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("report_dir '" + (file / "report").string() + "': cannot create it"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("nothing was run"), std::string::npos) << r.out;
}

// Ctrl-C while walking: the first SIGINT makes the monitor hold the stance, then damp, and the
// run still ends with its report (before: the process died and wrote nothing). The status line
// (--progress, as on a terminal) says what the run is doing while it runs.
TEST(Cli, InterruptHoldsDampsAndWritesTheReport) {
  const auto dir = std::filesystem::temp_directory_path() / "quadpips_cli_test" / "interrupted";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string log = (dir / "run.log").string();
  const std::string cmd = std::string(QUADPIPS_BINARY) + " run --config " + quadpips::testing::source_path("config/stack.yaml") +
                          " --duration 600 --progress --report-dir " + (dir / "report").string() + " > " + log + " 2>&1 & pid=$!; " +
                          "for i in $(seq 1 1200); do grep -q 'real time' " + log + " && break; sleep 0.1; done; " +
                          "kill -INT $pid; wait $pid; echo \"exit $?\"; cat " + log;
  const Result r = quadpips::testing::run_command(cmd);
  EXPECT_NE(r.out.find("exit 0"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("x real time"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("stopped on request: held the stance, then damped"), std::string::npos) << r.out;
  std::ifstream summary(dir / "report" / "summary.txt");
  std::stringstream text;
  text << summary.rdbuf();
  const std::string s = text.str();
  EXPECT_NE(s.find("stopped by the operator"), std::string::npos) << s;
  EXPECT_NE(s.find("operator_stop -> hold_stance"), std::string::npos) << s;
  EXPECT_NE(s.find("operator_stop -> damp"), std::string::npos) << s;
  EXPECT_TRUE(std::filesystem::exists(dir / "report" / "trial.json"));
  std::ifstream report(dir / "report" / "report.json");
  std::stringstream json;
  json << report.rdbuf();
  EXPECT_NE(json.str().find("\"operator_stop\": true"), std::string::npos) << json.str();
}

TEST(Cli, TimingVerifiesBudgets) {
  const auto dir = std::filesystem::temp_directory_path() / "quadpips_cli_test";
  std::filesystem::create_directories(dir);
  const auto ok = dir / "timing_ok.json";
  std::ofstream(ok) << R"({"tick_ns":1000000,"tasks":[{"name":"wbc","period_ticks":1,"priority":87,"budget_ns":400000,)"
                    << R"("bound":true,"executions":1000,"min_ns":1000,"mean_ns":200000,"p99_ns":300000,"max_ns":390000,)"
                    << R"("overruns":0,"slips":0,"histogram":[]}]})";
  Result r = run("timing " + ok.string());
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("0 task(s) over budget"), std::string::npos) << r.out;
  const auto over = dir / "timing_over.json";
  std::ofstream(over) << R"({"tick_ns":1000000,"tasks":[{"name":"wbc","period_ticks":1,"priority":87,"budget_ns":400000,)"
                      << R"("bound":true,"executions":1000,"min_ns":1000,"mean_ns":200000,"p99_ns":450000,"max_ns":900000,)"
                      << R"("overruns":20,"slips":0,"histogram":[]}]})";
  r = run("timing " + over.string());
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("FAIL"), std::string::npos) << r.out;
  r = run("timing --table");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("swing_to"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("at the budgets:"), std::string::npos) << r.out;

  // Every task within its budget, yet the two rate groups cannot share one core: 0.6 ms every
  // 1 ms and 2.5 ms every 5 ms (R = 2.5 + 3 x 0.6 + ... > 5). Two cores hold them.
  const auto groups = dir / "timing_groups.json";
  std::ofstream(groups) << R"({"tick_ns":1000000,"tasks":[)"
                        << R"({"name":"wbc","period_ticks":1,"priority":87,"budget_ns":700000,"bound":true,"executions":1000,)"
                        << R"("min_ns":1000,"mean_ns":500000,"p99_ns":600000,"max_ns":600000,"overruns":0,"slips":0,"histogram":[]},)"
                        << R"({"name":"egocan_insert","period_ticks":5,"priority":78,"budget_ns":3000000,"bound":true,"executions":200,)"
                        << R"("min_ns":1000,"mean_ns":2000000,"p99_ns":2500000,"max_ns":2500000,"overruns":0,"slips":0,"histogram":[]}]})";
  r = run("timing --cores 1 " + groups.string());
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("0 task(s) over budget"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("a deadline is missed"), std::string::npos) << r.out;
  r = run("timing --cores 2 " + groups.string());
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("every deadline is met"), std::string::npos) << r.out;
}

TEST(Cli, BenchPassesGoogleBenchmarkFlags) {
  const Result r = run("bench --benchmark_filter=BM_RingBuffer_PushPop$ --benchmark_min_time=0.01 --benchmark_format=json");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("\"name\": \"BM_RingBuffer_PushPop\""), std::string::npos) << r.out;
}

TEST(Cli, EgocanViewWritesTheImages) {
  const auto dir = std::filesystem::temp_directory_path() / "quadpips_cli_test" / "egocan";
  std::filesystem::remove_all(dir);
  const Result r = run("egocan view --duration 0.4 --config-dir " + quadpips::testing::source_path("config") + " --out " + dir.string());
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* f : {"cylinder_range.png", "floor_abs_y.png", "floor_normals.png", "floor_labels.png", "floor_valid_mask.png"}) {
    EXPECT_GT(std::filesystem::file_size(dir / f), 100u) << f;
  }
  const Result bad = run("egocan view --world atlantis --config-dir " + quadpips::testing::source_path("config") + " --out " + dir.string());
  EXPECT_EQ(bad.code, 1);
  EXPECT_NE(bad.out.find("atlantis.yaml: no such file"), std::string::npos) << bad.out;
}

// Record a short walk (`record:` in the stack YAML), replay it: every command bit-identical.
// A changed controller (another walking speed) diverges, with exit status 3 and the first
// difference; a missing or corrupt log is named, exit status 1.
TEST(Cli, ReplayOfARecordedWalkIsBitIdentical) {
  const auto dir = std::filesystem::temp_directory_path() / "quadpips_cli_replay";
  std::filesystem::create_directories(dir);
  const std::string cfg = quadpips::testing::source_path("config");
  const auto yaml = [&](double speed) {
    return "robot: " + cfg + "/robots/go2.yaml\nworld: " + cfg + "/worlds/go2/flat.yaml\nhal: sim\n" +
           "executive: {mode: deterministic, duration: 1.0}\nseed: 4\n" +
           "walking: {gaits: " + cfg + "/gaits.yaml, gait: trot, speed: " + std::to_string(speed) + "}\n" +
           "record: " + (dir / "walk.qlog").string() + "\n";
  };
  std::ofstream(dir / "walk.yaml") << yaml(0.5);
  Result r = run("run --config " + (dir / "walk.yaml").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("recording: " + (dir / "walk.qlog").string()), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("dropped 0"), std::string::npos) << r.out;

  r = run("replay " + (dir / "walk.qlog").string() + " --report-dir " + (dir / "replay").string());
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("replay: identical (1000 commands)"), std::string::npos) << r.out;
  EXPECT_TRUE(std::filesystem::exists(dir / "replay" / "replay.txt"));

  std::ofstream(dir / "slower.yaml") << yaml(0.3);
  r = run("replay " + (dir / "walk.qlog").string() + " --config " + (dir / "slower.yaml").string());
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("replay: diverged at t="), std::string::npos) << r.out;

  r = run("replay " + (dir / "nowhere.qlog").string());
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("nowhere.qlog"), std::string::npos) << r.out;
  std::ofstream(dir / "garbage.qlog") << "this is not a log file at all, not even close to one";
  r = run("replay " + (dir / "garbage.qlog").string());
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("byte offset 0"), std::string::npos) << r.out;
}

}  // namespace
