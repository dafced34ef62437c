#include "arcnav/experiments/merge.h"

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "arcnav/common/check.h"
#include "arcnav/common/test/scratch_files.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/experiments/campaign.h"
#include "arcnav/experiments/campaign_dir.h"

namespace arcnav {
namespace {

using test::ReadText;
using test::TempDir;

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

const char* kSpec = R"(
name: merge
planners: [forward_arc, rappids]
scenes:
  - {name: forest, densities_per_m2: [0.05], seeds: [1, 2], pairs: 3}
  - {name: cave1, pairs: [0, 1]}
speeds_mps: [2, 3]
runs: 1
)";

nlohmann::json FakeTrial(const TrialSpec& t) {
  nlohmann::json r;
  r["outcome"] = t.request.pair % 2 == 0 ? "success" : "timeout";
  r["planner"] = t.request.planner;
  r["speed_mps"] = t.request.speed_mps;
  r["git_rev"] = "rev";
  return r;
}

class Merge : public ::testing::Test {
 protected:
  void SetUp() override {
    spec_ = LoadCampaignSpec(ParseYaml(kSpec, "spec"), "spec");
    root_ = TempDir(::testing::UnitTest::GetInstance()->current_test_info()->name());
    for (int i = 0; i < kShards; ++i) {
      CampaignRunOptions options;
      options.shard = Shard{i, kShards};
      options.config = {{"trial", {{"timeout_base_s", 30}}}};
      options.git_rev = "rev";
      dirs_.push_back(root_ + "/shards/" + std::to_string(i));
      RunCampaign(spec_, dirs_.back(), FakeTrial, options);
    }
  }
  std::map<std::string, nlohmann::json> ById(const std::string& dir) {
    std::map<std::string, nlohmann::json> m;
    for (const auto& r : ReadTrialsFile(TrialsPath(dir), false)) m[r["trial_id"]] = r;
    return m;
  }
  static constexpr int kShards = 3;
  CampaignSpec spec_;
  std::string root_;
  std::vector<std::string> dirs_;
};

TEST_F(Merge, JoinsTheShardsIntoTheWholeCampaignInExpansionOrder) {
  const MergeSummary s = MergeShards(dirs_, root_);
  EXPECT_EQ(s.shards, kShards);
  EXPECT_EQ(s.trials, static_cast<int>(spec_.trials.size()));
  const auto merged = ReadTrialsFile(TrialsPath(root_), false);
  ASSERT_EQ(merged.size(), spec_.trials.size());
  for (std::size_t i = 0; i < merged.size(); ++i) {
    EXPECT_EQ(merged[i]["trial_id"], spec_.trials[i].trial_id);
  }
  // Record for record what the shards hold.
  std::map<std::string, nlohmann::json> shards;
  for (const auto& d : dirs_) {
    for (auto& [id, r] : ById(d)) EXPECT_TRUE(shards.emplace(id, r).second) << id;
  }
  EXPECT_EQ(ById(root_), shards);
  // The merged directory is a campaign directory of the whole campaign: the report reads it,
  // and resuming it (same spec and configuration, no shard) has nothing to do.
  const nlohmann::json m = ReadManifest(root_);
  EXPECT_EQ(m["shard"], "0/1");
  EXPECT_EQ(m["merged_from"].size(), static_cast<std::size_t>(kShards));
  CampaignRunOptions whole;
  whole.config = {{"trial", {{"timeout_base_s", 30}}}};
  const CampaignSummary resumed = RunCampaign(spec_, root_, FakeTrial, whole);
  EXPECT_EQ(resumed.ran, 0);
  EXPECT_EQ(resumed.skipped, static_cast<int>(spec_.trials.size()));
  // Merging again changes nothing.
  EXPECT_TRUE(MergeShards(dirs_, root_).unchanged);
}

TEST_F(Merge, RefusesAMissingShardOrTrialAndWritesNothing) {
  EXPECT_THAT(
      [&] {
        MergeShards({dirs_[0], dirs_[2]}, root_);
      },
      ThrowsMessage<InputError>(HasSubstr("1 of 3 shards not given: 1")));
  // A shard killed before it finished: its last trials are missing, and named.
  const auto lines = ReadTrialsFile(TrialsPath(dirs_[1]), false);
  std::string text;
  for (std::size_t i = 0; i + 2 < lines.size(); ++i) text += lines[i].dump() + "\n";
  text += lines[lines.size() - 2].dump().substr(0, 30);  // killed mid-write
  WriteFileAtomically(TrialsPath(dirs_[1]), text);
  EXPECT_THAT(
      [&] { MergeShards(dirs_, root_); },
      ThrowsMessage<InputError>(AllOf(HasSubstr("shard 1/3 (" + dirs_[1] + "): 2 trials missing"),
                                      HasSubstr("its last line is torn"),
                                      HasSubstr(lines.back()["trial_id"].get<std::string>()),
                                      HasSubstr("Resume the shards named"))));
  EXPECT_FALSE(fs::exists(TrialsPath(root_)));
  // Resumed, the shard completes and the merge goes through.
  CampaignRunOptions options;
  options.shard = Shard{1, kShards};
  options.config = {{"trial", {{"timeout_base_s", 30}}}};
  options.git_rev = "rev";
  EXPECT_EQ(RunCampaign(spec_, dirs_[1], FakeTrial, options).ran, 2);
  EXPECT_EQ(MergeShards(dirs_, root_).trials, static_cast<int>(spec_.trials.size()));
}

TEST_F(Merge, RefusesDuplicatesErrorsStrangersAndOtherCampaigns) {
  // A trial twice (two writers before the lock), a trial in the wrong shard, and an error.
  const auto lines0 = ReadTrialsFile(TrialsPath(dirs_[0]), false);
  const auto lines1 = ReadTrialsFile(TrialsPath(dirs_[1]), false);
  AppendDurably(TrialsPath(dirs_[0]), lines0[2].dump() + "\n" + lines1[0].dump() + "\n");
  nlohmann::json error = lines1[3];
  error["outcome"] = "error";
  std::string text;
  for (std::size_t i = 0; i < lines1.size(); ++i)
    text += (i == 3 ? error : lines1[i]).dump() + "\n";
  WriteFileAtomically(TrialsPath(dirs_[1]), text);
  EXPECT_THAT([&] { MergeShards(dirs_, root_); },
              ThrowsMessage<InputError>(
                  AllOf(HasSubstr("1 trials have more than one record: " +
                                  lines0[2]["trial_id"].get<std::string>()),
                        HasSubstr("1 records are not trials of this shard: " +
                                  lines1[0]["trial_id"].get<std::string>()),
                        HasSubstr("shard 1/3 (" + dirs_[1] + "): 1 trials ended in error: " +
                                  lines1[3]["trial_id"].get<std::string>()))));
  EXPECT_FALSE(fs::exists(TrialsPath(root_)));

  // A shard of a campaign started with another configuration.
  const std::string other = root_ + "/other";
  CampaignRunOptions options;
  options.shard = Shard{2, kShards};
  options.config = {{"trial", {{"timeout_base_s", 10}}}};
  RunCampaign(spec_, other, FakeTrial, options);
  EXPECT_THAT(
      [&] {
        MergeShards({dirs_[0], dirs_[1], other}, root_ + "/m");
      },
      ThrowsMessage<InputError>(
          HasSubstr("not the same campaign: config.trial.timeout_base_s: 30 in")));
}

TEST_F(Merge, RefusesAShardStillBeingWrittenAndAnOccupiedOutput) {
  {
    const CampaignLock writer(dirs_[2]);  // as a running `arcnav campaign`
    EXPECT_THAT([&] { MergeShards(dirs_, root_); },
                ThrowsMessage<InputError>(HasSubstr("is being written by another")));
  }
  const std::string out = root_ + "/out";
  fs::create_directories(out);
  std::ofstream(TrialsPath(out)) << "{\"trial_id\": \"x\", \"outcome\": \"success\"}\n";
  EXPECT_THAT([&] { MergeShards(dirs_, out); },
              ThrowsMessage<InputError>(HasSubstr("already holds other results")));
  MergeOptions fresh;
  fresh.fresh = true;
  const MergeSummary s = MergeShards(dirs_, out, fresh);
  ASSERT_FALSE(s.superseded_dir.empty());
  EXPECT_EQ(ReadText(s.superseded_dir + "/trials.jsonl"),
            "{\"trial_id\": \"x\", \"outcome\": \"success\"}\n");
  EXPECT_EQ(ReadTrialsFile(TrialsPath(out), false).size(), spec_.trials.size());
}

}  // namespace
}  // namespace arcnav
