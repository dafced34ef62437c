// `arcnav report` end to end: a tiny real campaign, a seeded synthetic campaign over three
// planners and two scene kinds (counts and means against a brute-force recount), and the
// error paths. Every figure must be a valid PNG and SVG referenced by index.html.
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "command_test_util.h"  // beside this file

namespace arcnav {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using test::Arcnav;
using test::Command;
using test::ReadText;
using test::RunShell;
using test::TempDir;

// The report needs Debian's python3 with matplotlib and numpy; skip (with the reason) if not.
bool PythonReady(std::string* why) {
  if (!fs::exists("/usr/bin/python3")) {
    *why = "/usr/bin/python3 is absent";
    return false;
  }
  if (std::system("/usr/bin/python3 -c 'import matplotlib, numpy' >/dev/null 2>&1") != 0) {
    *why = "/usr/bin/python3 lacks matplotlib or numpy (apt install python3-matplotlib)";
    return false;
  }
  return true;
}

#define SKIP_WITHOUT_PYTHON()                    \
  do {                                           \
    std::string why;                             \
    if (!PythonReady(&why)) GTEST_SKIP() << why; \
  } while (0)

// PNG signature, IHDR first, width and height > 0.
void ExpectValidPng(const std::string& path) {
  const std::string b = ReadText(path);
  ASSERT_GE(b.size(), 24u) << path;
  EXPECT_EQ(b.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << path;
  EXPECT_EQ(b.substr(12, 4), "IHDR") << path;
  auto be32 = [&](std::size_t i) {
    return (std::uint32_t(std::uint8_t(b[i])) << 24) |
           (std::uint32_t(std::uint8_t(b[i + 1])) << 16) |
           (std::uint32_t(std::uint8_t(b[i + 2])) << 8) | std::uint32_t(std::uint8_t(b[i + 3]));
  };
  EXPECT_GT(be32(16), 0u) << path;
  EXPECT_GT(be32(20), 0u) << path;
  EXPECT_LT(be32(16), 20000u) << path;
}

// Checks every figure of a built report; returns summary.json.
json CheckReport(const std::string& rdir, const std::string& scratch) {
  const json summary = json::parse(ReadText(rdir + "/summary.json"));
  const std::string index = ReadText(rdir + "/index.html");
  EXPECT_NE(index.find("<table>"), std::string::npos);
  EXPECT_TRUE(fs::is_regular_file(rdir + "/summary.md"));
  EXPECT_FALSE(summary["figures"].empty());
  for (const auto& f : summary["figures"]) {
    const std::string png = f["png"], svg = f["svg"];
    ExpectValidPng(rdir + "/" + png);
    const std::string svg_text = ReadText(rdir + "/" + svg);
    EXPECT_NE(svg_text.find("<svg"), std::string::npos) << svg;
    EXPECT_NE(index.find("'" + png + "'"), std::string::npos) << png << " not in index.html";
    EXPECT_NE(index.find("'" + svg + "'"), std::string::npos) << svg << " not in index.html";
  }
  // The script's own check parses each SVG as XML with an <svg> root.
  const Command check = RunShell("/usr/bin/python3 '" + std::string(ARCNAV_SOURCE_DIR) +
                                     "/python/report.py' --check '" + rdir + "'",
                                 scratch);
  EXPECT_EQ(check.exit_code, 0) << check.err;
  return summary;
}

std::vector<std::string> FigureNames(const json& summary) {
  std::vector<std::string> names;
  for (const auto& f : summary["figures"]) names.push_back(f["name"]);
  return names;
}

bool Has(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

TEST(Report, BuildsFromASmallRealCampaign) {
  SKIP_WITHOUT_PYTHON();
  const std::string dir = TempDir("real");
  const std::string spec = dir + "/spec.yaml";
  // Two short trials: a tight time limit keeps them to a few simulated seconds.
  std::ofstream(spec) << "name: report_smoke\n"
                         "planners: [forward_arc, florence]\n"
                         "scenes:\n"
                         "  - {name: forest, densities_per_m2: [0.05], seeds: [1], pairs: [0]}\n"
                         "speeds_mps: [3]\n"
                         "runs: 1\n"
                         "overrides: {trial: {timeout_base_s: 3.0, timeout_factor: 0.0}}\n";
  const std::string cdir = dir + "/campaign";
  const Command campaign =
      RunShell(Arcnav() + " campaign '" + spec + "' --out '" + cdir + "' --jobs 1", dir);
  ASSERT_EQ(campaign.exit_code, 0) << campaign.err;
  fs::copy_file(spec, cdir + "/spec.yaml");
  std::vector<json> lines;
  {
    std::ifstream in(cdir + "/trials.jsonl");
    for (std::string l; std::getline(in, l);) lines.push_back(json::parse(l));
  }
  ASSERT_EQ(lines.size(), 2u);

  const std::string rdir = dir + "/report";
  const Command report = RunShell(Arcnav() + " report '" + cdir + "' --out '" + rdir + "'", dir);
  ASSERT_EQ(report.exit_code, 0) << report.err;
  const json summary = CheckReport(rdir, dir);
  const auto names = FigureNames(summary);
  for (const char* n : {"rate_success", "rate_collision", "rate_timeout", "metrics_forest",
                        "trajectories_forest"}) {
    EXPECT_TRUE(Has(names, n)) << n;
  }
  EXPECT_EQ(summary["configuration"]["trials"], 2);
  std::map<std::string, int> per_planner;
  for (const auto& l : lines) ++per_planner[l["planner"]];
  for (const auto& [p, n] : per_planner) {
    const json& s = summary["stats"]["per_planner"][p];
    EXPECT_EQ(s["trials"], n) << p;
    EXPECT_EQ(s["success"].get<int>() + s["collision"].get<int>() + s["timeout"].get<int>(), n);
  }
  // Obstacles came from `arcnav scene` (the binary passed down); the spec copy is shown.
  EXPECT_TRUE(summary["trajectory_cell"]["obstacles"].get<bool>());
  const std::string index = ReadText(rdir + "/index.html");
  EXPECT_NE(index.find("report_smoke"), std::string::npos);
  EXPECT_NE(index.find(lines[0]["config_hash"].get<std::string>()), std::string::npos);
}

TEST(Report, CountsACampaignsErrorRecordsApartAndDrawsTheRest) {
  SKIP_WITHOUT_PYTHON();
  const std::string dir = TempDir("with_errors");
  // A 4 m block of rock (a closed mesh): pair 0 starts inside it (an input error, found before
  // flying), pair 1 flies past it.
  const std::string obj = dir + "/block.obj";
  {
    std::ofstream f(obj);
    for (int c = 0; c < 8; ++c)
      f << "v " << 4 * (c & 1) << " " << 4 * ((c >> 1) & 1) << " " << 4 * ((c >> 2) & 1) << "\n";
    f << "f 1 2 4 3\nf 5 7 8 6\nf 1 5 6 2\nf 3 4 8 7\nf 1 3 7 5\nf 2 6 8 4\n";
  }
  std::ofstream(obj + ".pairs.yaml")
      << "pairs:\n  - {start: [2, 2, 2], goal: [12, 2, 2]}\n  - {start: [6, 2, 2], goal: [12, 2, "
         "2]}\n";
  const std::string spec = dir + "/spec.yaml";
  std::ofstream(spec) << "name: with_errors\nplanners: [forward_arc]\nscenes:\n  - {name: \"mesh:"
                      << obj << "\", pairs: 2}\nspeeds_mps: [3]\n"
                      << "overrides: {trial: {timeout_base_s: 4.0, timeout_factor: 0.0}}\n";
  const std::string cdir = dir + "/campaign";
  const Command campaign =
      RunShell(Arcnav() + " campaign '" + spec + "' --out '" + cdir + "' --jobs 1", dir);
  // Not a success: one trial could not run (exit 1, the error named).
  EXPECT_EQ(campaign.exit_code, 1) << campaign.err;
  EXPECT_NE(campaign.err.find("1 of 2 trials ended in error"), std::string::npos) << campaign.err;
  EXPECT_NE(campaign.err.find("cannot be reached from the start (2, 2, 2)"), std::string::npos)
      << campaign.err;
  std::vector<json> lines;
  {
    std::ifstream in(cdir + "/trials.jsonl");
    for (std::string l; std::getline(in, l);) lines.push_back(json::parse(l));
  }
  ASSERT_EQ(lines.size(), 2u);
  int errors = 0;
  for (const auto& l : lines) errors += l["outcome"] == "error";
  ASSERT_EQ(errors, 1);
  // An error record as older campaigns wrote it (trial id, outcome, message only) beside it.
  fs::create_directories(dir + "/old");
  std::ofstream(dir + "/old/trials.jsonl")
      << R"({"trial_id": "forest/d0.05/v3/rappids/s1/p0/r0", "outcome": "error", )"
      << R"("error": "rappids.foo: unknown key"})"
      << "\n";

  const std::string rdir = dir + "/report";
  const Command report = RunShell(
      Arcnav() + " report '" + cdir + "' '" + dir + "/old' --out '" + rdir + "' --no-obstacles",
      dir);
  ASSERT_EQ(report.exit_code, 0) << report.err;  // it failed with "missing field 'planner'"
  EXPECT_NE(report.err.find("2 trials ended in error"), std::string::npos) << report.err;
  const json summary = CheckReport(rdir, dir);
  const json& fa = summary["stats"]["per_planner"]["forward_arc"];
  EXPECT_EQ(fa["trials"], 2);
  EXPECT_EQ(fa["error"], 1);
  EXPECT_EQ(fa["n"], 1);  // rates over the flown trial only
  EXPECT_EQ(fa["success"].get<int>() + fa["collision"].get<int>() + fa["timeout"].get<int>(), 1);
  const json& rp = summary["stats"]["per_planner"]["rappids"];
  EXPECT_EQ(rp["error"], 1);
  EXPECT_EQ(rp["n"], 0);
  // The flown trial is drawn (disaster figures for the mesh scene, forest ones for the cell of
  // the old error record, which has no path), and the errors are listed with their messages.
  const auto names = FigureNames(summary);
  EXPECT_TRUE(Has(names, "outcomes_disaster"));
  EXPECT_TRUE(Has(names, "trajectories_disaster"));
  EXPECT_TRUE(Has(names, "rate_success"));
  ASSERT_EQ(summary["errors"].size(), 2u);
  const std::string index = ReadText(rdir + "/index.html");
  EXPECT_NE(index.find("Trials that ended in error"), std::string::npos);
  EXPECT_NE(index.find("rappids.foo: unknown key"), std::string::npos);
  EXPECT_NE(ReadText(rdir + "/summary.md").find("cannot be reached"), std::string::npos);
}

// A synthetic record with the fields the report reads.
json Record(const std::string& planner, const std::string& scene, double density, double speed,
            int seed, int pair, int run, const std::string& outcome, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::string id = scene + (scene == "forest" ? "/d" + std::to_string(density) : "") + "/v" +
                   std::to_string(speed) + "/" + planner + "/s" + std::to_string(seed) + "/p" +
                   std::to_string(pair) + "/r" + std::to_string(run);
  json path = json::array();
  const double y0 = -20.0 + 5.0 * pair;
  for (int i = 0; i <= 20; ++i)
    path.push_back({10.0 + 3.5 * i, y0 + 2.0 * std::sin(0.3 * i + u(*rng))});
  const double flight_time = 70.0 / speed * (1.0 + 0.4 * u(*rng));
  // The time breakdown (sim/metrics.h): parts that sum to the flight time.
  const double take_off = 1.0 + u(*rng), narrow = 3.0 * u(*rng), turning = 2.0 * u(*rng);
  return {{"trial_id", id},
          {"planner", planner},
          {"scene", scene},
          {"density_per_m2", density},
          {"speed_mps", speed},
          {"seed", seed},
          {"pair", pair},
          {"run", run},
          {"outcome", outcome},
          {"flight_time_s", flight_time},
          {"time_take_off_s", take_off},
          {"time_narrow_pass_s", narrow},
          {"time_turning_in_place_s", turning},
          {"time_at_rest_s", 0.0},
          {"time_below_80pct_s", 0.0},
          {"time_goal_approach_s", 0.0},
          {"time_cruise_s", flight_time - take_off - narrow - turning},
          {"path_length_m", 70.0 * (1.0 + 0.2 * u(*rng))},
          {"control_effort", std::pow(10.0, 1.0 + 2.0 * u(*rng))},
          {"path_xy", path},
          {"start", {10.0, y0, 1.5}},
          {"goal", {80.0, y0, 1.5}},
          {"config_hash", "0123456789abcdef"},
          {"git_rev", "synthetic"}};
}

TEST(Report, CountsAndMeansMatchABruteForceRecount) {
  SKIP_WITHOUT_PYTHON();
  const std::string dir = TempDir("synthetic");
  std::mt19937_64 rng(20241107);
  std::uniform_int_distribution<int> pick(0, 2);
  const char* outcomes[] = {"success", "collision", "timeout"};
  std::vector<json> records;
  for (const char* p : {"forward_arc", "rappids", "florence"}) {
    for (double d : {0.05, 0.10}) {
      for (double v : {2.0, 4.0}) {
        for (int pair = 0; pair < 5; ++pair) {
          records.push_back(Record(p, "forest", d, v, 1, pair, 0, outcomes[pick(rng)], &rng));
        }
      }
    }
    for (const char* s : {"cave1", "sewer2"}) {
      for (int run = 0; run < 4; ++run) {
        records.push_back(Record(p, s, 0.0, 3.0, 1, 0, run, outcomes[pick(rng)], &rng));
      }
    }
  }
  // Two campaign directories (shards); one line appears in both, the second ends torn.
  fs::create_directories(dir + "/a");
  fs::create_directories(dir + "/b");
  {
    std::ofstream a(dir + "/a/trials.jsonl"), b(dir + "/b/trials.jsonl");
    for (std::size_t i = 0; i < records.size(); ++i) {
      (i % 2 == 0 ? a : b) << records[i].dump() << "\n";
    }
    b << records[0].dump() << "\n";
    b << records[1].dump().substr(0, 40);  // killed mid-write
  }
  const std::string rdir = dir + "/report";
  const Command report = RunShell(Arcnav() + " report '" + dir + "/a' '" + dir + "/b' --out '" +
                                      rdir + "' --no-obstacles --cell-density 0.1 --cell-speed 4",
                                  dir);
  ASSERT_EQ(report.exit_code, 0) << report.err;
  EXPECT_NE(report.err.find("torn last line"), std::string::npos) << report.err;
  const json summary = CheckReport(rdir, dir);
  const auto names = FigureNames(summary);
  for (const char* n :
       {"rate_success", "rate_collision", "rate_timeout", "metrics_forest", "trajectories_forest",
        "outcomes_disaster", "metrics_disaster", "trajectories_disaster", "time_breakdown"}) {
    EXPECT_TRUE(Has(names, n)) << n;
  }
  EXPECT_EQ(summary["configuration"]["trials"], records.size());
  EXPECT_EQ(summary["configuration"]["duplicates_dropped"], 1);
  EXPECT_EQ(summary["trajectory_cell"]["density_per_m2"], 0.1);
  EXPECT_EQ(summary["trajectory_cell"]["speed_mps"], 4.0);
  EXPECT_FALSE(summary["trajectory_cell"]["obstacles"].get<bool>());

  // Brute-force recount per planner and per forest cell.
  struct Tally {
    int trials = 0, success = 0, collision = 0, timeout = 0;
    double sum_time = 0.0, sum_path = 0.0, sum_effort = 0.0, sum_narrow = 0.0, sum_cruise = 0.0;
  };
  std::map<std::string, Tally> per_planner;
  std::map<std::tuple<std::string, double, double>, Tally> per_cell;
  for (const auto& r : records) {
    for (Tally* t :
         {&per_planner[r["planner"]],
          r["scene"] == "forest" ? &per_cell[{r["planner"], r["speed_mps"], r["density_per_m2"]}]
                                 : nullptr}) {
      if (t == nullptr) continue;
      ++t->trials;
      const std::string o = r["outcome"];
      if (o == "success") {
        ++t->success;
        t->sum_time += r["flight_time_s"].get<double>();
        t->sum_path += r["path_length_m"].get<double>();
        t->sum_effort += r["control_effort"].get<double>();
        t->sum_narrow += r["time_narrow_pass_s"].get<double>();
        t->sum_cruise += r["time_cruise_s"].get<double>();
      }
      t->collision += o == "collision";
      t->timeout += o == "timeout";
    }
  }
  auto expect_same = [](const json& s, const Tally& t, const std::string& what) {
    EXPECT_EQ(s["trials"], t.trials) << what;
    EXPECT_EQ(s["success"], t.success) << what;
    EXPECT_EQ(s["collision"], t.collision) << what;
    EXPECT_EQ(s["timeout"], t.timeout) << what;
    EXPECT_NEAR(s["success_rate"].get<double>(), double(t.success) / t.trials, 1e-12) << what;
    if (t.success > 0) {
      EXPECT_NEAR(s["mean_flight_time_s"].get<double>(), t.sum_time / t.success, 1e-9) << what;
      EXPECT_NEAR(s["mean_path_length_m"].get<double>(), t.sum_path / t.success, 1e-9) << what;
      EXPECT_NEAR(s["mean_control_effort"].get<double>(), t.sum_effort / t.success, 1e-9) << what;
      EXPECT_NEAR(s["mean_time_narrow_pass_s"].get<double>(), t.sum_narrow / t.success, 1e-9)
          << what;
      EXPECT_NEAR(s["mean_time_cruise_s"].get<double>(), t.sum_cruise / t.success, 1e-9) << what;
    } else {
      EXPECT_TRUE(s["mean_flight_time_s"].is_null()) << what;
    }
  };
  for (const auto& [p, t] : per_planner) expect_same(summary["stats"]["per_planner"][p], t, p);
  ASSERT_EQ(summary["stats"]["forest_cells"].size(), per_cell.size());
  for (const auto& c : summary["stats"]["forest_cells"]) {
    const auto key = std::make_tuple(c["planner"].get<std::string>(), c["speed_mps"].get<double>(),
                                     c["density_per_m2"].get<double>());
    ASSERT_TRUE(per_cell.count(key)) << c.dump();
    expect_same(c, per_cell[key], c["planner"].get<std::string>() + " cell");
  }
  // The Markdown summary carries one row per planner and per cell.
  const std::string md = ReadText(rdir + "/summary.md");
  for (const char* label : {"Forward-Arc", "RAPPIDS", "Florence"}) {
    EXPECT_NE(md.find("| " + std::string(label) + " |"), std::string::npos) << label;
  }
}

TEST(Report, RejectsMalformedInputWithAClearMessage) {
  SKIP_WITHOUT_PYTHON();
  const std::string dir = TempDir("errors");
  std::mt19937_64 rng(7);
  const json record = Record("forward_arc", "forest", 0.05, 3.0, 1, 0, 0, "success", &rng);
  const std::string good = record.dump();
  json crashed = record;
  crashed["outcome"] = "crashed";
  struct Case {
    std::string name, content, expect;
  };
  const std::vector<Case> cases = {
      {"middle", good + "\n{not json\n" + good + "\n", "trials.jsonl:2: bad JSON"},
      {"outcome", good + "\n" + crashed.dump() + "\n" + good + "\n",
       "trials.jsonl:2: unknown outcome 'crashed'"},
      {"empty", "", "no trials (empty file)"},
      {"missing", "", "no trials.jsonl"},
      {"field", "{\"trial_id\": \"x\", \"planner\": \"forward_arc\", \"scene\": \"forest\"}\n",
       "trials.jsonl:1: missing field 'outcome'"},
  };
  for (const auto& c : cases) {
    const std::string cdir = dir + "/" + c.name;
    fs::create_directories(cdir);
    if (c.name != "missing") std::ofstream(cdir + "/trials.jsonl") << c.content;
    const Command r = RunShell(Arcnav() + " report '" + cdir + "' --out '" + cdir + "/r'", dir);
    EXPECT_EQ(r.exit_code, 2) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find("arcnav: error:"), std::string::npos) << c.name << ": " << r.err;
    if (!c.expect.empty()) {
      EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.name << ": " << r.err;
    }
  }
}

}  // namespace
}  // namespace arcnav
