// The benchmark's bookkeeping (app/eval) on hand-made trial directories: what a trial says, the
// summary, results.json against the trials' own files, and the report's bars and curves.
#include "eval/eval.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

namespace quadpips::eval {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("quadpips_eval_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A trial directory as `quadpips run` and the runner leave it.
void make_trial(const fs::path& out, const TrialSpec& s, const std::string& outcome, int exit_code = 0,
                bool timed_out = false, bool write_trial = true) {
  const fs::path d = out / s.dir();
  fs::create_directories(d);
  if (write_trial) {
    std::ofstream(d / "trial.json") << "{\"robot\": \"" << s.robot << "\", \"outcome\": \"" << outcome
                                    << "\", \"time\": 12.5, \"reason\": \"because\", \"geom\": \"\", "
                                       "\"progress\": {\"t\": [0.0, 0.1, 0.2], \"fraction\": [0.0, 0.5, 0.75]}}";
    std::ofstream(d / "report.json") << R"({"config_hash": "0123456789abcdef", "monitor": {"events": [{"t": 1.5, "cause": "attitude", "action": "hold_stance"}]}})";
    std::ofstream(d / "timing.json") << R"({"tasks": [{"name": "wbc", "bound": true, "p99_ns": 120000, "max_ns": 900000, "overruns": 2, "slips": 0}, {"name": "idle", "bound": false}]})";
  }
  write_account(d.string(), {exit_code, timed_out, 3.25, "quadpips run ..."});
}

TEST(EvalTrials, ListNestsRobotsWorldsMethodsSeeds) {
  const auto l = trial_list({"go2"}, {"ramp", "stairs"}, {"quadpips", "smpc"}, 3, 5);
  ASSERT_EQ(l.size(), 12u);
  EXPECT_EQ(l[0].world, "ramp");
  EXPECT_EQ(l[0].method, "quadpips");
  EXPECT_EQ(l[0].seed, 5u);
  EXPECT_EQ(l[2].seed, 7u);
  EXPECT_EQ(l[3].method, "smpc");
  EXPECT_EQ(l[6].world, "stairs");
  EXPECT_EQ(l[0].dir(), "trials/go2/quadpips/ramp/seed5");
  EXPECT_EQ((TrialSpec{"go2", "/x/y/my_world.yaml", "smpc", 1}).dir(), "trials/go2/smpc/my_world/seed1");
  EXPECT_EQ(paper_worlds().size(), 10u);
}

TEST(EvalTrials, OutcomesComeFromTheJudgeOrTheRunner) {
  const fs::path out = fresh_dir("outcomes");
  const TrialSpec ok{"anymal_c", "ramp", "quadpips", 1}, fell{"anymal_c", "ramp", "quadpips", 2},
      crash{"anymal_c", "ramp", "quadpips", 3}, hang{"anymal_c", "ramp", "quadpips", 4}, err{"anymal_c", "ramp", "quadpips", 5},
      pending{"anymal_c", "ramp", "quadpips", 6};
  make_trial(out, ok, "success");
  make_trial(out, fell, "fell");
  make_trial(out, crash, "running", -11);          // killed by SIGSEGV mid-run
  make_trial(out, hang, "running", -9, true);      // killed at the wall-clock limit
  make_trial(out, err, "", 2, false, false);       // exited with an error, no verdict
  TrialRecord r;
  ASSERT_TRUE(read_trial(out.string(), ok, r));
  EXPECT_EQ(r.outcome, "success");
  EXPECT_TRUE(r.success());
  EXPECT_DOUBLE_EQ(r.sim_time, 12.5);
  EXPECT_DOUBLE_EQ(r.progress, 0.75);
  ASSERT_EQ(r.monitor.size(), 1u);
  EXPECT_EQ(r.monitor[0].cause, "attitude");
  ASSERT_EQ(r.timing.size(), 1u);  // unbound rows are not tasks of the run
  EXPECT_NEAR(r.timing[0].p99_ms, 0.12, 1e-12);
  EXPECT_EQ(r.timing[0].overruns, 2u);
  EXPECT_EQ(r.config_hash, "0123456789abcdef");
  EXPECT_DOUBLE_EQ(r.wall_s, 3.25);
  ASSERT_TRUE(read_trial(out.string(), fell, r));
  EXPECT_EQ(r.outcome, "fell");
  ASSERT_TRUE(read_trial(out.string(), crash, r));
  EXPECT_EQ(r.outcome, "crashed");
  EXPECT_NE(r.reason.find("signal 11"), std::string::npos) << r.reason;
  ASSERT_TRUE(read_trial(out.string(), hang, r));
  EXPECT_EQ(r.outcome, "hung");
  ASSERT_TRUE(read_trial(out.string(), err, r));
  EXPECT_EQ(r.outcome, "crashed");
  EXPECT_NE(r.reason.find("exit code 2"), std::string::npos) << r.reason;
  EXPECT_FALSE(read_trial(out.string(), pending, r)) << "no runner account: not finished, a resume reruns it";
}

struct Bench {
  fs::path out = fresh_dir("bench");
  std::vector<TrialRecord> records;
  std::vector<std::string> methods{"quadpips", "smpc", "emmpc"};
  Bench() {
    // ramp: quadpips 2 of 2, smpc 1 of 2, emmpc 0 of 2; stairs: quadpips 1 of 2 (one crashed).
    const char* outcome[2][3][2] = {{{"success", "success"}, {"success", "fell"}, {"timeout", "off_terrain"}},
                                    {{"success", "running"}, {"success", "success"}, {"fell", "fell"}}};
    const char* worlds[2] = {"ramp", "stairs"};
    for (int w = 0; w < 2; ++w) {
      for (int m = 0; m < 3; ++m) {
        for (int k = 0; k < 2; ++k) {
          const TrialSpec s{"anymal_c", worlds[w], methods[static_cast<std::size_t>(m)], static_cast<std::uint64_t>(k + 1)};
          const bool crashed = std::string(outcome[w][m][k]) == "running";
          make_trial(out, s, outcome[w][m][k], crashed ? -6 : 0);
          TrialRecord r;
          EXPECT_TRUE(read_trial(out.string(), s, r));
          records.push_back(r);
        }
      }
    }
  }
};

TEST(EvalResults, SummaryCountsWhatTheTrialsSay) {
  Bench b;
  const Summary s = summarise(b.records);
  const auto& a = s.cells.at("anymal_c");
  EXPECT_EQ(a.at("ramp").at("quadpips").successes, 2);
  EXPECT_EQ(a.at("ramp").at("smpc").successes, 1);
  EXPECT_EQ(a.at("ramp").at("emmpc").successes, 0);
  EXPECT_EQ(a.at("stairs").at("quadpips").successes, 1);
  EXPECT_EQ(a.at("stairs").at("quadpips").trials, 2);
  EXPECT_EQ(s.totals.at("anymal_c").at("quadpips").successes, 3);
  EXPECT_EQ(s.totals.at("anymal_c").at("smpc").successes, 3);
  EXPECT_EQ(s.totals.at("anymal_c").at("emmpc").trials, 4);
  const std::string t = summary_table(s, b.methods);
  EXPECT_NE(t.find("ramp"), std::string::npos);
  EXPECT_NE(t.find("3/4"), std::string::npos) << t;
}

TEST(EvalResults, ResultsFileAgreesWithEveryTrialsOwnFiles) {
  Bench b;
  const std::string text = results_json({"quadpips test", "base.yaml", "quadpips eval ..."}, b.records, b.methods);
  const auto j = nlohmann::json::parse(text);
  ASSERT_EQ(j["trials"].size(), b.records.size());
  for (const auto& t : j["trials"]) {
    const fs::path d = b.out / t["dir"].get<std::string>();
    nlohmann::json own;
    if (fs::exists(d / "trial.json")) {
      std::ifstream(d / "trial.json") >> own;
      if (own["outcome"] != "running") {
        EXPECT_EQ(t["outcome"], own["outcome"]) << d;
        EXPECT_EQ(t["sim_time"].get<double>(), own["time"].get<double>());
        EXPECT_EQ(t["progress_curve"]["fraction"], own["progress"]["fraction"]);
      } else {
        EXPECT_EQ(t["outcome"], "crashed") << d;
      }
    }
  }
  EXPECT_EQ(j["summary"]["anymal_c"]["total"]["quadpips"]["successes"], 3);
  // The same trials give the same file (sorted, wall times apart).
  std::vector<TrialRecord> shuffled(b.records.rbegin(), b.records.rend());
  EXPECT_EQ(results_json({"quadpips test", "base.yaml", "quadpips eval ..."}, shuffled, b.methods), text);
  const std::string csv = results_csv(b.records);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), static_cast<long>(b.records.size()) + 1);
}

TEST(EvalReport, OneBarPerWorldAndMethodOfTheRightHeightAndOneCurvePerTrial) {
  Bench b;
  PaperCounts paper;
  paper["ramp"]["quadpips"] = 10;
  std::map<std::string, WorldInfo> worlds;
  worlds["anymal_c/ramp"] = {60.0, {{"ramp", 0.2}, {"top", 0.84}}};
  const std::string html = report_html({"quadpips test", "base.yaml", "quadpips eval ..."}, b.records, b.methods, paper, worlds);
  for (const char* fetch : {"src=", "href=", "<link", "@import", "url("}) {
    EXPECT_EQ(html.find(fetch), std::string::npos) << "self-contained, nothing fetched: " << fetch;
  }
  const std::regex bar("<rect class=\"bar\" data-robot=\"anymal_c\" data-world=\"([a-z_]+)\" data-method=\"([a-z]+)\" "
                       "data-successes=\"([0-9]+)\" data-trials=\"([0-9]+)\" x=\"[0-9.]+\" y=\"[0-9.]+\" width=\"[0-9.]+\" "
                       "height=\"([0-9.]+)\"");
  int bars = 0;
  double full = -1;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), bar); it != std::sregex_iterator(); ++it) {
    ++bars;
    const std::string world = (*it)[1], method = (*it)[2];
    const int succ = std::stoi((*it)[3]), n = std::stoi((*it)[4]);
    const auto& cell = summarise(b.records).cells.at("anymal_c").at(world).at(method);
    EXPECT_EQ(succ, cell.successes) << world << " " << method;
    EXPECT_EQ(n, cell.trials);
    const double h = std::stod((*it)[5]);
    if (succ == n) full = h;
    if (full > 0) {
      EXPECT_NEAR(h, full * succ / n, 0.05) << world << " " << method;
    }
  }
  EXPECT_EQ(bars, 6);  // 2 worlds x 3 methods
  EXPECT_GT(full, 0.0);
  const std::regex curve("<polyline class=\"curve\"");
  EXPECT_EQ(std::distance(std::sregex_iterator(html.begin(), html.end(), curve), std::sregex_iterator()), 12);
  // Failures dashed, successes solid.
  const std::regex dashed("class=\"curve\" data-method=\"[a-z]+\" data-seed=\"[0-9]+\" data-outcome=\"([a-z_]+)\" fill=\"none\" "
                          "stroke=\"#[0-9a-f]+\" stroke-width=\"1.3\"( stroke-dasharray)?");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), dashed); it != std::sregex_iterator(); ++it) {
    EXPECT_EQ((*it)[1] == "success", !(*it)[2].matched) << (*it)[0];
  }
  EXPECT_NE(html.find("class=\"paper-bar\" data-method=\"quadpips\" data-successes=\"10\""), std::string::npos);
  EXPECT_NE(html.find(">top</text>"), std::string::npos) << "the world's features are marked";
}

}  // namespace
}  // namespace quadpips::eval
