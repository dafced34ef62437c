#include "arcnav/experiments/campaign.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {
namespace {

namespace fs = std::filesystem;

const char* kSpec = R"(
name: test
planners: [forward_arc, rappids]
scenes:
  - {name: forest, densities_per_m2: [0.05, 0.1], seeds: [1, 2], pairs: 3}
  - {name: empty, pairs: [0]}
speeds_mps: [2, 3]
runs: 2
overrides: {forward_arc: {collision_radius_m: 0.6}}
)";

std::string TempDir(const std::string& name) {
  const fs::path dir = fs::path(ARCNAV_TEST_TMPDIR) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

// A deterministic stand-in for a flight: the outcome depends only on the spec.
nlohmann::json FakeTrial(const TrialSpec& t) {
  nlohmann::json r;
  r["outcome"] = (t.pair + t.run) % 3 == 0 ? "collision" : "success";
  r["speed_mps"] = t.speed_mps;
  r["seed"] = t.seed;
  return r;
}

TEST(Campaign, ExpansionIsDeterministicWithStableIds) {
  const auto a = LoadCampaignSpec(ParseYaml(kSpec, "spec"), "spec");
  const auto b = LoadCampaignSpec(ParseYaml(kSpec, "spec"), "spec");
  // forest: 2 densities x 2 speeds x 2 planners x 2 seeds x 3 pairs x 2 runs = 96; empty: 8.
  ASSERT_EQ(a.trials.size(), 104u);
  std::set<std::string> ids;
  for (std::size_t i = 0; i < a.trials.size(); ++i) {
    EXPECT_EQ(a.trials[i].trial_id, b.trials[i].trial_id);
    ids.insert(a.trials[i].trial_id);
  }
  EXPECT_EQ(ids.size(), a.trials.size());
  EXPECT_EQ(a.trials.front().trial_id, "forest/d0.05/v2/forward_arc/s1/p0/r0");
  EXPECT_TRUE(a.trials.front().overrides["collision_radius_m"]);
  EXPECT_FALSE(a.trials[2 * 3 * 2].overrides.IsDefined() && a.trials[12].planner == "rappids" &&
               a.trials[12].overrides.IsMap());
}

TEST(Campaign, SpecErrorsNameTheKey) {
  EXPECT_THAT(
      [] {
        LoadCampaignSpec(
            ParseYaml("planners: [a]\nscenes: [{name: x}]\nspeeds_mps: [1]\nspeed: 1", "s"), "s");
      },
      ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("s.speed: unknown key")));
  EXPECT_THAT(
      [] {
        LoadCampaignSpec(
            ParseYaml("planners: [a]\nscenes: [{name: x, pair: 1}]\nspeeds_mps: [1]", "s"), "s");
      },
      ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("s.scenes[0].pair: unknown key")));
  EXPECT_THROW(ParseShard("3/3"), InputError);
  EXPECT_THROW(ParseShard("1-3"), InputError);
  EXPECT_EQ(ParseShard("2/5").index, 2);
}

TEST(Campaign, ShardsPartitionTheTrialsAndConcatenateToTheWhole) {
  const auto spec = LoadCampaignSpec(ParseYaml(kSpec, "spec"), "spec");
  const std::string whole = TempDir("whole");
  CampaignRunOptions options;
  options.jobs = 3;
  RunCampaign(spec, whole, FakeTrial, options);
  std::map<std::string, std::string> expected;
  for (const auto& r : ReadTrialsFile(whole + "/trials.jsonl", false)) {
    expected[r["trial_id"]] = r.dump();
  }
  ASSERT_EQ(expected.size(), spec.trials.size());

  std::map<std::string, std::string> merged;
  for (int i = 0; i < 4; ++i) {
    const std::string dir = TempDir("shard" + std::to_string(i));
    options.shard = Shard{i, 4};
    options.jobs = 1 + i % 2;
    RunCampaign(spec, dir, FakeTrial, options);
    for (const auto& r : ReadTrialsFile(dir + "/trials.jsonl", false)) {
      EXPECT_TRUE(merged.emplace(r["trial_id"], r.dump()).second) << "in two shards";
    }
  }
  EXPECT_EQ(merged, expected);
}

TEST(Campaign, TornLastLineIsRecovered) {
  const auto spec = LoadCampaignSpec(ParseYaml(kSpec, "spec"), "spec");
  const std::string dir = TempDir("torn");
  CampaignRunOptions options;
  RunCampaign(spec, dir, FakeTrial, options);
  const std::string path = dir + "/trials.jsonl";
  // Cut the file in the middle of the last line.
  const auto size = fs::file_size(path);
  fs::resize_file(path, size - 10);
  bool repaired = false;
  const auto records = ReadTrialsFile(path, /*repair=*/false, &repaired);
  EXPECT_TRUE(repaired);
  EXPECT_EQ(records.size(), spec.trials.size() - 1);
  const auto summary = RunCampaign(spec, dir, FakeTrial, options);
  EXPECT_TRUE(summary.repaired_torn_line);
  EXPECT_EQ(summary.ran, 1);
  EXPECT_EQ(ReadTrialsFile(path, false).size(), spec.trials.size());

  // A corrupt line in the middle is not ours to repair.
  std::ofstream(dir + "/bad.jsonl") << "{\"trial_id\": \"a\"}\nnot json\n{\"trial_id\": \"b\"}\n";
  EXPECT_THROW(ReadTrialsFile(dir + "/bad.jsonl", true), InputError);
}

TEST(Campaign, ResumeAfterKillLosesAndDuplicatesNothing) {
  const auto spec = LoadCampaignSpec(ParseYaml(kSpec, "spec"), "spec");
  const std::string dir = TempDir("kill");
  const std::string path = dir + "/trials.jsonl";
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    CampaignRunOptions options;
    options.jobs = 2;
    RunCampaign(
        spec, dir,
        [](const TrialSpec& t) {
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
          return FakeTrial(t);
        },
        options);
    _exit(0);
  }
  // Wait until some, but not all, trials are done, then kill -9.
  std::size_t lines = 0;
  for (int i = 0; i < 2000 && lines < 10; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    lines = ReadTrialsFile(path, false).size();
  }
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the campaign finished before it was killed";
  const auto before = ReadTrialsFile(path, false);
  ASSERT_GE(before.size(), 10u);
  ASSERT_LT(before.size(), spec.trials.size());

  CampaignRunOptions options;
  options.jobs = 2;
  const auto summary = RunCampaign(spec, dir, FakeTrial, options);
  EXPECT_EQ(summary.skipped, static_cast<int>(before.size()));
  const auto after = ReadTrialsFile(path, false);
  ASSERT_EQ(after.size(), spec.trials.size());
  std::set<std::string> ids;
  for (const auto& r : after) EXPECT_TRUE(ids.insert(r["trial_id"]).second) << r["trial_id"];
  // Records finished before the kill are kept as they were.
  for (std::size_t i = 0; i < before.size(); ++i) EXPECT_EQ(before[i], after[i]);
}

}  // namespace
}  // namespace arcnav
