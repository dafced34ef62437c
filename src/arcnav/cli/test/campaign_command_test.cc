// `arcnav campaign` and `arcnav merge` end to end with the real binary: what a user typing
// the commands sees (exit status, messages) and what lands in the directory.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "command_test_util.h"  // beside this file

namespace arcnav {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using test::Command;
using test::ReadText;
using test::TempDir;

Command Arcnav(const std::string& args, const std::string& scratch) {
  return test::RunShell(test::Arcnav() + " " + args, scratch);
}

std::vector<json> Lines(const std::string& dir) {
  std::vector<json> lines;
  std::ifstream in(dir + "/trials.jsonl");
  for (std::string l; std::getline(in, l);) lines.push_back(json::parse(l));
  return lines;
}

// Six 1 s trials in the open ("empty" scene): the time limit ends them.
const char* kSpec =
    "name: cli\n"
    "planners: [forward_arc, florence]\n"
    "scenes:\n"
    "  - {name: empty, pairs: [0, 4, 9]}\n"
    "speeds_mps: [3]\n"
    "overrides: {trial: {timeout_base_s: 1.0}}\n";

TEST(CampaignCommand, SetAddsToTheSpecsOverridesAndAChangedSetIsRefused) {
  const std::string dir = TempDir("cli_resume");
  std::ofstream(dir + "/spec.yaml") << kSpec;
  const std::string base = "campaign '" + dir + "/spec.yaml' --out '" + dir + "/c' --jobs 2";
  // The spec sets timeout_base_s, --set the factor: both apply (the spec's trial section used
  // to replace the command line's), so the limit is 1 s, not 1 + 3 x 70 / 3 s.
  Command c = Arcnav(base + " --set trial.timeout_factor=0", dir);
  ASSERT_EQ(c.exit_code, 0) << c.err;
  auto lines = Lines(dir + "/c");
  ASSERT_EQ(lines.size(), 6u);
  for (const auto& l : lines) EXPECT_DOUBLE_EQ(l["time_limit_s"].get<double>(), 1.0) << l.dump();
  // Every record names the revision the binary was built from, the one `arcnav version` prints.
  const Command v = Arcnav("version", dir);
  ASSERT_EQ(v.exit_code, 0) << v.err;
  const std::size_t open = v.out.find('('), close = v.out.find(')');
  ASSERT_TRUE(open != std::string::npos && close != std::string::npos && open < close) << v.out;
  const std::string rev = v.out.substr(open + 1, close - open - 1);
  EXPECT_TRUE(std::regex_match(rev, std::regex("[0-9a-f]{12}(-dirty)?|unknown"))) << rev;
  for (const auto& l : lines) EXPECT_EQ(l["git_rev"].get<std::string>(), rev) << l.dump();

  c = Arcnav(base + " --set trial.timeout_factor=0", dir);
  EXPECT_EQ(c.exit_code, 0) << c.err;
  EXPECT_NE(c.out.find("ran 0, skipped 6"), std::string::npos) << c.out;

  // Resumed with another --set: refused, naming the key, nothing run.
  c = Arcnav(base + " --set trial.timeout_factor=0.5", dir);
  EXPECT_EQ(c.exit_code, 2);
  EXPECT_NE(c.err.find("config.trial.timeout_factor: 0 when"), std::string::npos) << c.err;
  EXPECT_NE(c.err.find("0.5 now"), std::string::npos) << c.err;
  EXPECT_EQ(Lines(dir + "/c").size(), 6u);

  // --set has the last word over the spec; --fresh starts afresh and keeps the old results.
  c = Arcnav(base + " --set trial.timeout_factor=0 --set trial.timeout_base_s=2 --fresh", dir);
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_NE(c.out.find("started afresh; the earlier results are in"), std::string::npos) << c.out;
  for (const auto& l : Lines(dir + "/c")) EXPECT_DOUBLE_EQ(l["time_limit_s"].get<double>(), 2.0);
  ASSERT_TRUE(fs::is_directory(dir + "/c/superseded"));
  int kept = 0;
  for (const auto& e : fs::directory_iterator(dir + "/c/superseded")) {
    kept += static_cast<int>(Lines(e.path().string()).size());
  }
  EXPECT_EQ(kept, 6);

  // A far time limit is refused before anything runs.
  c = Arcnav(base + " --set trial.timeout_factor=0 --set trial.timeout_base_s=1e10 --fresh", dir);
  EXPECT_EQ(c.exit_code, 2);
  EXPECT_NE(c.err.find("trial.timeout_base_s: 1e+10 s exceeds the cap"), std::string::npos)
      << c.err;
}

TEST(CampaignCommand, ShardsMergeIntoTheWholeCampaignOrTheMergeSaysWhatIsMissing) {
  const std::string dir = TempDir("cli_merge");
  std::string text = kSpec;
  text.replace(text.find("timeout_base_s: 1.0"), 19, "timeout_base_s: 1.0, timeout_factor: 0.0");
  std::ofstream(dir + "/spec.yaml") << text;
  const std::string spec = "'" + dir + "/spec.yaml'";
  ASSERT_EQ(Arcnav("campaign " + spec + " --out '" + dir + "/whole' --jobs 2", dir).exit_code, 0);
  for (int i = 0; i < 3; ++i) {
    const Command c = Arcnav("campaign " + spec + " --out '" + dir + "/shards/" +
                                 std::to_string(i) + "' --shard " + std::to_string(i) + "/3",
                             dir);
    ASSERT_EQ(c.exit_code, 0) << c.err;
  }
  const std::string shards = "'" + dir + "/shards/0' '" + dir + "/shards/1' '" + dir + "/shards/2'";
  // Without shard 2: refused, nothing written.
  Command c =
      Arcnav("merge '" + dir + "/shards/0' '" + dir + "/shards/1' --out '" + dir + "/m'", dir);
  EXPECT_EQ(c.exit_code, 2);
  EXPECT_NE(c.err.find("1 of 3 shards not given: 2"), std::string::npos) << c.err;
  EXPECT_FALSE(fs::exists(dir + "/m/trials.jsonl"));
  c = Arcnav("merge " + shards + " --out '" + dir + "/m'", dir);
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_NE(c.out.find("3 shards, 6 trials, each once and finished"), std::string::npos) << c.out;
  // The same records as the unsharded campaign, apart from the wall-clock fields.
  auto strip = [](json r) {
    for (const char* k : {"planner_ms_p50", "planner_ms_p99", "planner_ms_max", "wall_time_s",
                          "render_ms_mean", "realtime_factor"}) {
      r.erase(k);
    }
    return r;
  };
  std::map<std::string, json> whole, merged;
  for (const auto& r : Lines(dir + "/whole")) whole[r["trial_id"]] = strip(r);
  for (const auto& r : Lines(dir + "/m")) merged[r["trial_id"]] = strip(r);
  EXPECT_EQ(merged, whole);
}

}  // namespace
}  // namespace arcnav
