#include "eval/eval.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "common/config/config.hpp"

namespace quadpips::eval {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace {

bool read_json(const fs::path& p, nlohmann::json& out) {
  std::ifstream f(p);
  if (!f) return false;
  try {
    out = nlohmann::json::parse(f);
  } catch (const nlohmann::json::exception&) {
    return false;
  }
  return true;
}

std::string fixed(double v, int digits) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string html_escape(const std::string& s) {
  std::string o;
  for (const char c : s) {
    switch (c) {
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '&': o += "&amp;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string o = "\"";
  for (const char c : s) {
    if (c == '"') o += '"';
    o += c;
  }
  return o + "\"";
}

bool record_less(const TrialRecord& a, const TrialRecord& b) {
  return std::tie(a.spec.robot, a.spec.method, a.spec.world, a.spec.seed) <
         std::tie(b.spec.robot, b.spec.method, b.spec.world, b.spec.seed);
}

}  // namespace

std::string TrialSpec::world_name() const { return fs::path(world).stem().string(); }

std::string TrialSpec::dir() const {
  return (fs::path("trials") / robot / method / world_name() / ("seed" + std::to_string(seed))).string();
}

std::vector<std::string> paper_worlds() {
  return {"ramp", "stairs", "rubble", "pegboard", "balance_beam", "ramped_balance_beam", "ramped_stepping_stones",
          "sparse_stepping_stones", "obstructed_balance_beam", "winding_balance_beam"};
}

std::vector<std::string> all_worlds(const std::string& worlds_dir, const std::string& robot) {
  std::vector<std::string> out;
  const fs::path d = fs::path(worlds_dir) / robot;
  if (!fs::is_directory(d)) return out;
  for (const auto& e : fs::directory_iterator(d)) {
    if (e.path().extension() == ".yaml") out.push_back(e.path().stem().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<TrialSpec> trial_list(const std::vector<std::string>& robots, const std::vector<std::string>& worlds,
                                  const std::vector<std::string>& methods, int trials, std::uint64_t first_seed) {
  std::vector<TrialSpec> out;
  for (const auto& r : robots) {
    for (const auto& w : worlds) {
      for (const auto& m : methods) {
        for (int k = 0; k < trials; ++k) out.push_back({r, w, m, first_seed + static_cast<std::uint64_t>(k)});
      }
    }
  }
  return out;
}

void write_account(const std::string& trial_dir, const RunnerAccount& a) {
  json j;
  j["exit_code"] = a.exit_code;
  j["timed_out"] = a.timed_out;
  j["wall_s"] = std::round(a.wall_s * 1000.0) / 1000.0;
  j["command"] = a.command;
  // Written whole, then renamed: a half-written account never marks a trial finished.
  const fs::path tmp = fs::path(trial_dir) / "eval.json.tmp";
  std::ofstream(tmp) << j.dump(2) << "\n";
  fs::rename(tmp, fs::path(trial_dir) / "eval.json");
}

bool read_account(const std::string& trial_dir, RunnerAccount& a) {
  nlohmann::json j;
  if (!read_json(fs::path(trial_dir) / "eval.json", j)) return false;
  try {
    a.exit_code = j.at("exit_code").get<int>();
    a.timed_out = j.at("timed_out").get<bool>();
    a.wall_s = j.at("wall_s").get<double>();
    a.command = j.value("command", "");
  } catch (const nlohmann::json::exception&) {
    return false;
  }
  return true;
}

bool read_trial(const std::string& out_dir, const TrialSpec& spec, TrialRecord& rec) {
  const fs::path d = fs::path(out_dir) / spec.dir();
  RunnerAccount acc;
  if (!read_account(d.string(), acc)) return false;
  rec = TrialRecord{};
  rec.spec = spec;
  rec.exit_code = acc.exit_code;
  rec.wall_s = acc.wall_s;
  nlohmann::json t;
  const bool verdict = read_json(d / "trial.json", t) && t.contains("outcome") && t["outcome"] != "running";
  if (acc.timed_out) {
    rec.outcome = "hung";
    rec.reason = "killed at the per-trial wall-clock limit after " + fixed(acc.wall_s, 1) + " s";
  } else if (acc.exit_code < 0) {
    rec.outcome = "crashed";
    rec.reason = "killed by signal " + std::to_string(-acc.exit_code);
  } else if (!verdict) {
    rec.outcome = "crashed";
    rec.reason = "exit code " + std::to_string(acc.exit_code) + " without a trial verdict (see run.log)";
  }
  if (verdict) {
    if (rec.outcome.empty()) {
      rec.outcome = t["outcome"].get<std::string>();
      rec.reason = t.value("reason", "");
    }
    rec.sim_time = t.value("time", 0.0);
    if (t.contains("progress")) {
      rec.progress_t = t["progress"].value("t", std::vector<double>{});
      rec.progress_fraction = t["progress"].value("fraction", std::vector<double>{});
    }
    if (!rec.progress_fraction.empty()) rec.progress = rec.progress_fraction.back();
  }
  nlohmann::json r;
  if (read_json(d / "report.json", r)) {
    rec.config_hash = r.value("config_hash", "");
    if (r.contains("monitor") && r["monitor"].contains("events")) {
      for (const auto& e : r["monitor"]["events"]) {
        rec.monitor.push_back({e.value("t", 0.0), e.value("cause", ""), e.value("action", "")});
      }
    }
  }
  nlohmann::json tm;
  if (read_json(d / "timing.json", tm) && tm.contains("tasks")) {
    for (const auto& task : tm["tasks"]) {
      if (!task.value("bound", false)) continue;
      rec.timing.push_back({task.value("name", ""), task.value("p99_ns", 0.0) * 1e-6, task.value("max_ns", 0.0) * 1e-6,
                            task.value("overruns", std::uint64_t{0}), task.value("slips", std::uint64_t{0})});
    }
  }
  return true;
}

Summary summarise(const std::vector<TrialRecord>& records) {
  Summary s;
  for (const auto& r : records) {
    Cell& c = s.cells[r.spec.robot][r.spec.world_name()][r.spec.method];
    Cell& t = s.totals[r.spec.robot][r.spec.method];
    ++c.trials;
    ++t.trials;
    if (r.success()) {
      ++c.successes;
      ++t.successes;
    }
  }
  return s;
}

std::string summary_table(const Summary& s, const std::vector<std::string>& methods) {
  std::ostringstream o;
  for (const auto& [robot, worlds] : s.cells) {
    o << "robot " << robot << " (successes of trials)\n";
    char buf[64];
    std::snprintf(buf, sizeof buf, "  %-26s", "world");
    o << buf;
    for (const auto& m : methods) {
      std::snprintf(buf, sizeof buf, " %10s", m.c_str());
      o << buf;
    }
    o << "\n";
    auto row = [&](const std::string& name, const std::map<std::string, Cell>& cells) {
      std::snprintf(buf, sizeof buf, "  %-26s", name.c_str());
      o << buf;
      for (const auto& m : methods) {
        const auto it = cells.find(m);
        const std::string v = it == cells.end() ? "-" : std::to_string(it->second.successes) + "/" + std::to_string(it->second.trials);
        std::snprintf(buf, sizeof buf, " %10s", v.c_str());
        o << buf;
      }
      o << "\n";
    };
    for (const auto& [world, cells] : worlds) row(world, cells);
    row("total", s.totals.at(robot));
  }
  return o.str();
}

PaperCounts load_paper_counts(const std::string& yaml_path) {
  PaperCounts out;
  const config::Node root = config::Node::load_file(yaml_path);
  root.expect_only({"successes_of_10"});
  const config::Node w = root.at("successes_of_10");
  for (const auto& world : w.keys()) {
    const config::Node m = w.at(world);
    m.expect_only({"quadpips", "smpc", "emmpc"});
    for (const auto& method : m.keys()) out[world][method] = static_cast<int>(m.get_int(method, 0, 10));
  }
  return out;
}

std::string results_json(const ResultsMeta& meta, const std::vector<TrialRecord>& records_in,
                         const std::vector<std::string>& methods) {
  std::vector<TrialRecord> records = records_in;
  std::sort(records.begin(), records.end(), record_less);
  json j;
  j["software"] = meta.software;
  j["base_config"] = meta.base_config;
  j["command"] = meta.command;
  const Summary s = summarise(records);
  json summary = json::object();
  for (const auto& [robot, worlds] : s.cells) {
    json rj = json::object();
    for (const auto& [world, cells] : worlds) {
      json wj = json::object();
      for (const auto& m : methods) {
        const auto it = cells.find(m);
        if (it != cells.end()) wj[m] = {{"successes", it->second.successes}, {"trials", it->second.trials}};
      }
      rj[world] = wj;
    }
    json tj = json::object();
    for (const auto& m : methods) {
      const auto it = s.totals.at(robot).find(m);
      if (it != s.totals.at(robot).end()) tj[m] = {{"successes", it->second.successes}, {"trials", it->second.trials}};
    }
    rj["total"] = tj;
    summary[robot] = rj;
  }
  j["summary"] = summary;
  json trials = json::array();
  double wall_total = 0.0;
  for (const auto& r : records) {
    json t;
    t["robot"] = r.spec.robot;
    t["method"] = r.spec.method;
    t["world"] = r.spec.world_name();
    t["seed"] = r.spec.seed;
    t["outcome"] = r.outcome;
    t["reason"] = r.reason;
    t["sim_time"] = r.sim_time;
    t["progress"] = r.progress;
    t["config_hash"] = r.config_hash;
    t["exit_code"] = r.exit_code;
    json mon = json::array();
    for (const auto& m : r.monitor) mon.push_back({{"t", m.t}, {"cause", m.cause}, {"action", m.action}});
    t["monitor"] = mon;
    json tim = json::object();
    for (const auto& k : r.timing) {
      tim[k.name] = {{"p99_ms", std::round(k.p99_ms * 1000.0) / 1000.0}, {"max_ms", std::round(k.max_ms * 1000.0) / 1000.0},
                     {"overruns", k.overruns}, {"slips", k.slips}};
    }
    t["timing"] = tim;  // wall-clock measurements, like wall_s
    t["progress_curve"] = {{"t", r.progress_t}, {"fraction", r.progress_fraction}};
    t["dir"] = r.spec.dir();
    t["wall_s"] = r.wall_s;
    wall_total += r.wall_s;
    trials.push_back(t);
  }
  j["trials"] = trials;
  j["wall_s_total"] = std::round(wall_total * 10.0) / 10.0;
  return j.dump(1);
}

std::string results_csv(const std::vector<TrialRecord>& records_in) {
  std::vector<TrialRecord> records = records_in;
  std::sort(records.begin(), records.end(), record_less);
  std::ostringstream o;
  o << "robot,method,world,seed,outcome,reason,sim_time,progress,monitor_triggers,first_trigger,config_hash,exit_code,wall_s\n";
  for (const auto& r : records) {
    o << r.spec.robot << "," << r.spec.method << "," << csv_field(r.spec.world_name()) << "," << r.spec.seed << ","
      << r.outcome << "," << csv_field(r.reason) << "," << fixed(r.sim_time, 3) << "," << fixed(r.progress, 4) << ","
      << r.monitor.size() << "," << csv_field(r.monitor.empty() ? "" : r.monitor[0].cause + "@" + fixed(r.monitor[0].t, 3))
      << "," << r.config_hash << "," << r.exit_code << "," << fixed(r.wall_s, 2) << "\n";
  }
  return o.str();
}

namespace {

const char* method_colour(const std::string& m) {
  if (m == "quadpips") return "#1f77b4";
  if (m == "smpc") return "#2ca02c";
  if (m == "emmpc") return "#d62728";
  return "#7f7f7f";
}

const char* method_label(const std::string& m) {
  if (m == "quadpips") return "QuadPiPS";
  if (m == "smpc") return "S-MPC";
  if (m == "emmpc") return "EM-MPC";
  return m.c_str();
}

// Success bars: per method, ours (solid) and the paper's (hatched, scaled to our trial count).
std::string bars_svg(const std::string& robot, const std::string& world, const std::map<std::string, Cell>& cells,
                     const std::vector<std::string>& methods, const PaperCounts& paper) {
  const double W = 300, H = 220, left = 36, bottom = 30, top = 16, plot_h = H - bottom - top;
  std::ostringstream o;
  o << "<svg class=\"bars\" width=\"" << W << "\" height=\"" << H << "\" viewBox=\"0 0 " << W << " " << H
    << "\" xmlns=\"http://www.w3.org/2000/svg\">";
  o << "<line x1=\"" << left << "\" y1=\"" << top << "\" x2=\"" << left << "\" y2=\"" << H - bottom
    << "\" stroke=\"#333\"/><line x1=\"" << left << "\" y1=\"" << H - bottom << "\" x2=\"" << W - 6 << "\" y2=\""
    << H - bottom << "\" stroke=\"#333\"/>";
  for (int k = 0; k <= 4; ++k) {
    const double y = H - bottom - plot_h * k / 4.0;
    o << "<text x=\"" << left - 4 << "\" y=\"" << y + 4 << "\" font-size=\"10\" text-anchor=\"end\">" << 25 * k
      << "%</text><line x1=\"" << left << "\" y1=\"" << y << "\" x2=\"" << W - 6 << "\" y2=\"" << y
      << "\" stroke=\"#ddd\"/>";
  }
  const double slot = (W - left - 10) / static_cast<double>(std::max<std::size_t>(1, methods.size()));
  const auto pw = paper.find(world);
  for (std::size_t i = 0; i < methods.size(); ++i) {
    const std::string& m = methods[i];
    const double x0 = left + 6 + slot * static_cast<double>(i);
    const auto it = cells.find(m);
    const int succ = it == cells.end() ? 0 : it->second.successes, n = it == cells.end() ? 0 : it->second.trials;
    const double frac = n > 0 ? static_cast<double>(succ) / n : 0.0;
    const double h = plot_h * frac;
    const double bw = slot * 0.38;
    o << "<rect class=\"bar\" data-robot=\"" << html_escape(robot) << "\" data-world=\"" << html_escape(world)
      << "\" data-method=\"" << m << "\" data-successes=\"" << succ << "\" data-trials=\"" << n << "\" x=\"" << fixed(x0, 2)
      << "\" y=\"" << fixed(H - bottom - h, 2) << "\" width=\"" << fixed(bw, 2) << "\" height=\"" << fixed(h, 2)
      << "\" fill=\"" << method_colour(m) << "\"><title>" << method_label(m) << ": " << succ << " of " << n
      << "</title></rect>";
    o << "<text x=\"" << fixed(x0 + bw / 2, 2) << "\" y=\"" << fixed(H - bottom - h - 3, 2)
      << "\" font-size=\"10\" text-anchor=\"middle\">" << succ << "/" << n << "</text>";
    if (pw != paper.end() && pw->second.count(m) != 0) {
      const int ps = pw->second.at(m);
      const double ph = plot_h * ps / 10.0;
      o << "<rect class=\"paper-bar\" data-method=\"" << m << "\" data-successes=\"" << ps << "\" x=\"" << fixed(x0 + bw + 2, 2)
        << "\" y=\"" << fixed(H - bottom - ph, 2) << "\" width=\"" << fixed(bw, 2) << "\" height=\"" << fixed(ph, 2)
        << "\" fill=\"none\" stroke=\"" << method_colour(m) << "\" stroke-dasharray=\"3,2\"><title>paper: " << ps
        << " of 10</title></rect>";
      o << "<text x=\"" << fixed(x0 + 1.5 * bw + 2, 2) << "\" y=\"" << fixed(H - bottom - ph - 3, 2)
        << "\" font-size=\"9\" fill=\"#666\" text-anchor=\"middle\">" << ps << "/10</text>";
    }
    o << "<text x=\"" << fixed(x0 + bw, 2) << "\" y=\"" << H - bottom + 14 << "\" font-size=\"10\" text-anchor=\"middle\">"
      << method_label(m) << "</text>";
  }
  o << "</svg>";
  return o.str();
}

// Progress over time, one polyline per trial.
std::string progress_svg(const std::vector<const TrialRecord*>& trials, const WorldInfo& info) {
  const double W = 420, H = 220, left = 40, bottom = 30, top = 12, right = 10;
  const double pw = W - left - right, ph = H - top - bottom;
  double tmax = info.time_limit;
  for (const auto* r : trials) {
    if (!r->progress_t.empty()) tmax = std::max(tmax, r->progress_t.back());
  }
  tmax = std::max(tmax, 1.0);
  std::ostringstream o;
  o << "<svg class=\"progress\" width=\"" << W << "\" height=\"" << H << "\" viewBox=\"0 0 " << W << " " << H
    << "\" xmlns=\"http://www.w3.org/2000/svg\">";
  o << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << pw << "\" height=\"" << ph
    << "\" fill=\"none\" stroke=\"#333\"/>";
  for (int k = 0; k <= 4; ++k) {
    const double y = top + ph - ph * k / 4.0;
    o << "<text x=\"" << left - 4 << "\" y=\"" << y + 4 << "\" font-size=\"10\" text-anchor=\"end\">" << 25 * k << "%</text>";
  }
  for (int k = 0; k <= 4; ++k) {
    const double x = left + pw * k / 4.0;
    o << "<text x=\"" << x << "\" y=\"" << H - bottom + 14 << "\" font-size=\"10\" text-anchor=\"middle\">"
      << fixed(tmax * k / 4.0, 0) << "</text>";
  }
  o << "<text x=\"" << left + pw / 2 << "\" y=\"" << H - 4 << "\" font-size=\"10\" text-anchor=\"middle\">time (s)</text>";
  for (const auto& [name, p] : info.features) {
    const double y = top + ph - ph * p;
    o << "<line class=\"feature\" x1=\"" << left << "\" y1=\"" << fixed(y, 2) << "\" x2=\"" << left + pw << "\" y2=\""
      << fixed(y, 2) << "\" stroke=\"#999\" stroke-dasharray=\"1,3\"/><text x=\"" << left + pw - 2 << "\" y=\""
      << fixed(y - 2, 2) << "\" font-size=\"9\" fill=\"#777\" text-anchor=\"end\">" << html_escape(name) << "</text>";
  }
  for (const auto* r : trials) {
    o << "<polyline class=\"curve\" data-method=\"" << r->spec.method << "\" data-seed=\"" << r->spec.seed
      << "\" data-outcome=\"" << r->outcome << "\" fill=\"none\" stroke=\"" << method_colour(r->spec.method)
      << "\" stroke-width=\"1.3\"" << (r->success() ? "" : " stroke-dasharray=\"4,3\"") << " points=\"";
    for (std::size_t i = 0; i < r->progress_t.size() && i < r->progress_fraction.size(); ++i) {
      o << fixed(left + pw * r->progress_t[i] / tmax, 1) << "," << fixed(top + ph - ph * r->progress_fraction[i], 1) << " ";
    }
    o << "\"><title>" << method_label(r->spec.method) << " seed " << r->spec.seed << ": " << html_escape(r->outcome)
      << " (" << html_escape(r->reason) << ")</title></polyline>";
  }
  o << "</svg>";
  return o.str();
}

}  // namespace

std::string report_html(const ResultsMeta& meta, const std::vector<TrialRecord>& records_in,
                        const std::vector<std::string>& methods, const PaperCounts& paper,
                        const std::map<std::string, WorldInfo>& worlds) {
  std::vector<TrialRecord> records = records_in;
  std::sort(records.begin(), records.end(), record_less);
  const Summary s = summarise(records);
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>QuadPiPS benchmark</title><style>"
       "body{font-family:sans-serif;margin:20px;color:#222}h1{font-size:20px}h2{font-size:17px;margin-top:28px}"
       "h3{font-size:14px;margin:14px 0 4px}.world{display:inline-block;vertical-align:top;margin:6px 14px 14px 0;"
       "border:1px solid #ddd;padding:6px}table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;"
       "padding:3px 8px;text-align:center}.meta{font-size:12px;color:#555}.legend span{display:inline-block;"
       "margin-right:14px}.sw{display:inline-block;width:12px;height:12px;margin-right:4px;vertical-align:middle}"
       "</style></head><body>\n";
  o << "<h1>QuadPiPS closed-loop benchmark (paper Sec. VIII-B)</h1>\n<p class=\"meta\">" << html_escape(meta.software)
    << "<br>base configuration: " << html_escape(meta.base_config) << "<br>command: <code>" << html_escape(meta.command)
    << "</code><br>" << records.size() << " trials</p>\n<p class=\"legend\">";
  for (const auto& m : methods) {
    o << "<span><span class=\"sw\" style=\"background:" << method_colour(m) << "\"></span>" << method_label(m) << "</span>";
  }
  o << "<span>bars: ours (filled), the paper's ANYmal C counts (dashed outline, of 10)</span>"
       "<span>curves: solid success, dashed failure</span></p>\n";
  for (const auto& [robot, wmap] : s.cells) {
    o << "<h2>" << html_escape(robot) << "</h2>\n<table><tr><th>world</th>";
    for (const auto& m : methods) o << "<th>" << method_label(m) << "</th>";
    o << "<th>mean wall s / trial</th></tr>\n";
    for (const auto& [world, cells] : wmap) {
      o << "<tr><td>" << html_escape(world) << "</td>";
      for (const auto& m : methods) {
        const auto it = cells.find(m);
        o << "<td>" << (it == cells.end() ? std::string("-") : std::to_string(it->second.successes) + "/" + std::to_string(it->second.trials))
          << "</td>";
      }
      double wall = 0.0;
      int n = 0;
      for (const auto& r : records) {
        if (r.spec.robot == robot && r.spec.world_name() == world) {
          wall += r.wall_s;
          ++n;
        }
      }
      o << "<td>" << fixed(n > 0 ? wall / n : 0.0, 1) << "</td></tr>\n";
    }
    o << "<tr><th>total</th>";
    for (const auto& m : methods) {
      const auto it = s.totals.at(robot).find(m);
      o << "<th>" << (it == s.totals.at(robot).end() ? std::string("-") : std::to_string(it->second.successes) + "/" + std::to_string(it->second.trials))
        << "</th>";
    }
    o << "<th></th></tr></table>\n";
    for (const auto& [world, cells] : wmap) {
      std::vector<const TrialRecord*> trials;
      for (const auto& r : records) {
        if (r.spec.robot == robot && r.spec.world_name() == world) trials.push_back(&r);
      }
      const auto wi = worlds.find(robot + "/" + world);
      o << "<div class=\"world\" data-world=\"" << html_escape(world) << "\"><h3>" << html_escape(world) << "</h3>"
        << bars_svg(robot, world, cells, methods, robot == "anymal_c" ? paper : PaperCounts{})
        << progress_svg(trials, wi == worlds.end() ? WorldInfo{} : wi->second) << "</div>\n";
    }
  }
  o << "<h2>Trials</h2>\n<table><tr><th>robot</th><th>method</th><th>world</th><th>seed</th><th>outcome</th><th>reason</th>"
       "<th>sim s</th><th>progress</th><th>wall s</th></tr>\n";
  for (const auto& r : records) {
    o << "<tr><td>" << html_escape(r.spec.robot) << "</td><td>" << method_label(r.spec.method) << "</td><td>"
      << html_escape(r.spec.world_name()) << "</td><td>" << r.spec.seed << "</td><td>" << html_escape(r.outcome) << "</td><td>"
      << html_escape(r.reason) << "</td><td>" << fixed(r.sim_time, 1) << "</td><td>" << fixed(100.0 * r.progress, 0)
      << "%</td><td>" << fixed(r.wall_s, 1) << "</td></tr>\n";
  }
  o << "</table>\n</body></html>\n";
  return o.str();
}

}  // namespace quadpips::eval
