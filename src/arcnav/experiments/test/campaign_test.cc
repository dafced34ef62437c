#include "arcnav/experiments/campaign.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "arcnav/common/check.h"
#include "arcnav/common/test/scratch_files.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {
namespace {

using test::ReadText;
using test::TempDir;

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

// A deterministic stand-in for a flight: the outcome depends only on the spec.
nlohmann::json FakeTrial(const TrialSpec& t) {
  nlohmann::json r;
  r["outcome"] = (t.request.pair + t.request.run) % 3 == 0 ? "collision" : "success";
  r["speed_mps"] = t.request.speed_mps;
  r["seed"] = t.request.seed;
  return r;
}

// Runs the campaign in a child process (2 workers, each trial taking `trial_ms`); returns its
// pid (< 0 if fork failed).
pid_t ForkCampaign(const CampaignSpec& spec, const std::string& dir, int trial_ms) {
  const pid_t child = fork();
  if (child == 0) {
    CampaignRunOptions options;
    options.jobs = 2;
    RunCampaign(
        spec, dir,
        [trial_ms](const TrialSpec& t) {
          std::this_thread::sleep_for(std::chrono::milliseconds(trial_ms));
          return FakeTrial(t);
        },
        options);
    _exit(0);
  }
  return child;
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
  EXPECT_FALSE(a.trials[2 * 3 * 2].overrides.IsDefined() &&
               a.trials[12].request.planner == "rappids" && a.trials[12].overrides.IsMap());
}

TEST(Campaign, SensingAndBranchAxesExpandIntoTheirOwnTrials) {
  const auto spec = LoadCampaignSpec(ParseYaml(R"(
planners: [forward_arc]
scenes:
  - {name: forest, densities_per_m2: [0.1], branches_per_trunk: [0, 3], pairs: 2}
  - {name: cave1, pairs: 1}
speeds_mps: [3]
sensing: [ideal, realistic]
overrides: {sensing: {odometry: {enabled: false}}}
)",
                                               "spec"),
                                     "spec");
  // forest: 2 branch counts x 2 sensings x 2 pairs = 8; cave1: 2 sensings.
  ASSERT_EQ(spec.trials.size(), 10u);
  std::set<std::string> ids;
  for (const TrialSpec& t : spec.trials) ids.insert(t.trial_id);
  EXPECT_EQ(ids.size(), spec.trials.size());
  // The new segments appear only for the axes a spec gives: ideal trials keep the old form.
  EXPECT_TRUE(ids.count("forest/d0.1/b0/v3/forward_arc/s1/p0/r0"));
  EXPECT_TRUE(ids.count("forest/d0.1/b3/v3/forward_arc/realistic/s1/p1/r0"));
  EXPECT_TRUE(ids.count("cave1/v3/forward_arc/s1/p0/r0"));
  EXPECT_TRUE(ids.count("cave1/v3/forward_arc/realistic/s1/p0/r0"));
  for (const TrialSpec& t : spec.trials) {
    EXPECT_EQ(t.request.sensing,
              t.trial_id.find("/realistic/") != std::string::npos ? "realistic" : "ideal");
    EXPECT_EQ(t.request.sources.sensing, "the campaign's sensing");
    if (t.request.scene == "forest") {
      ASSERT_TRUE(t.request.branches_per_trunk);
      EXPECT_EQ(*t.request.branches_per_trunk,
                t.trial_id.find("/b3/") != std::string::npos ? 3.0 : 0.0);
    } else {
      EXPECT_FALSE(t.request.branches_per_trunk);
    }
  }
  // Without the axes nothing changes: the ids of kSpec are those it always had.
  const auto plain = LoadCampaignSpec(ParseYaml(kSpec, "spec"), "spec");
  for (const TrialSpec& t : plain.trials) {
    EXPECT_EQ(t.request.sensing, "ideal");
    EXPECT_FALSE(t.request.branches_per_trunk);
  }
  // Errors name the key.
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"scenes: [{name: cave1}]\nsensing: [perfect]", "s.sensing: 'perfect' is not one of"},
      {"scenes: [{name: cave1}]\nsensing: [ideal, ideal]", "s.sensing: 'ideal' twice"},
      {"scenes: [{name: cave1, branches_per_trunk: [2]}]",
       "s.scenes[0].branches_per_trunk: only a forest"},
      {"scenes: [{name: forest, densities_per_m2: [0.1], branches_per_trunk: [-1]}]",
       "s.scenes[0].branches_per_trunk: -1 not in [0, 100]"},
      {"scenes: [{name: cave1}]\noverrides: {camera: {}}", "s.overrides.camera: unknown key"},
  };
  for (const auto& [text, expect] : cases) {
    EXPECT_THAT(
        [&] { LoadCampaignSpec(ParseYaml("planners: [a]\nspeeds_mps: [1]\n" + text, "s"), "s"); },
        ::testing::ThrowsMessage<InputError>(::testing::HasSubstr(expect)))
        << text;
  }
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
  // A forest without densities used to be flown with no trunks; densities elsewhere mean
  // nothing; values that are not numbers, negative seeds and giant expansions are named.
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"scenes: [{name: forest, seeds: [1]}]",
       "s.scenes[0].densities_per_m2: required for a forest"},
      {"scenes: [{name: cave1, densities_per_m2: [0.1]}]",
       "s.scenes[0].densities_per_m2: only a forest"},
      {"scenes: [{name: forest, densities_per_m2: [0.0]}]", "must be > 0"},
      {"scenes: [{name: cave1, seeds: [-1]}]", "s.scenes[0].seeds[0]: '-1' must not be negative"},
      {"scenes: [{name: cave1, pairs: [0, -2]}]", "s.scenes[0].pairs: -2 is negative"},
      {"scenes: [{name: cave1, pairs: lots}]", "s.scenes[0].pairs: cannot read 'lots'"},
      {"scenes: [{name: cave1}]\nruns: often", "s.runs: cannot read 'often' as an integer"},
      {"scenes: [{name: [cave1]}]", "s.scenes[0].name: expected a single value"},
      {"scenes: [{name: cave1, pairs: 100000, seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11]}]",
       "above the limit"},
  };
  for (const auto& [text, expect] : cases) {
    EXPECT_THAT(
        [&] { LoadCampaignSpec(ParseYaml("planners: [a]\nspeeds_mps: [1]\n" + text, "s"), "s"); },
        ::testing::ThrowsMessage<InputError>(::testing::HasSubstr(expect)))
        << text;
  }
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
  const pid_t child = ForkCampaign(spec, dir, 20);
  ASSERT_GE(child, 0);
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

std::vector<nlohmann::json> Lines(const std::string& dir) {
  return ReadTrialsFile(dir + "/trials.jsonl", false);
}

TEST(Campaign, ErrorTrialsAreRecordedInFullAndRunAgainOnResume) {
  const auto spec = LoadCampaignSpec(ParseYaml(kSpec, "spec"), "spec");
  const std::string dir = TempDir("errors");
  CampaignRunOptions options;
  options.jobs = 2;
  // rappids "fails" (a bad override, say), with an InputError; pair 2 of the empty scene
  // with an internal error.
  auto failing = [](const TrialSpec& t) -> nlohmann::json {
    if (t.request.planner == "rappids") throw InputError("rappids.foo: unknown key");
    if (t.request.scene == "empty" && t.request.run == 1) throw std::runtime_error("out of memory");
    return FakeTrial(t);
  };
  const CampaignSummary first = RunCampaign(spec, dir, failing, options);
  int expected_errors = 0;
  for (const auto& t : spec.trials)
    expected_errors +=
        t.request.planner == "rappids" || (t.request.scene == "empty" && t.request.run == 1);
  EXPECT_EQ(first.failed, expected_errors);
  EXPECT_EQ(first.errors.size(), static_cast<std::size_t>(expected_errors));
  int input = 0, internal = 0;
  for (const auto& r : Lines(dir)) {
    if (r["outcome"] != "error") continue;
    // Everything the report groups by is there (it used to be only trial_id and the message).
    for (const char* key : {"planner", "scene", "density_per_m2", "speed_mps", "seed", "pair",
                            "run", "error", "error_kind", "git_rev"}) {
      EXPECT_TRUE(r.contains(key)) << key << " in " << r.dump();
    }
    input += r["error_kind"] == "input";
    internal += r["error_kind"] == "internal";
    EXPECT_EQ(r["error_kind"] == "input", r["planner"] == "rappids") << r.dump();
  }
  EXPECT_EQ(input + internal, expected_errors);
  EXPECT_GT(internal, 0);

  // Fixed, resumed: the error trials run again (they used to count as done), the rest are kept.
  const auto before = Lines(dir);
  const CampaignSummary second = RunCampaign(spec, dir, FakeTrial, options);
  EXPECT_EQ(second.rerun_errors, expected_errors);
  EXPECT_EQ(second.ran, expected_errors);
  EXPECT_EQ(second.failed, 0);
  EXPECT_EQ(second.skipped, static_cast<int>(spec.trials.size()) - expected_errors);
  const auto after = Lines(dir);
  ASSERT_EQ(after.size(), spec.trials.size());
  std::set<std::string> ids;
  for (const auto& r : after) {
    EXPECT_NE(r["outcome"], "error");
    EXPECT_TRUE(ids.insert(r["trial_id"]).second);
  }
  // Finished records are kept as they were, in their order; the errors went to errors.jsonl.
  std::vector<nlohmann::json> finished_before;
  for (const auto& r : before) {
    if (r["outcome"] != "error") finished_before.push_back(r);
  }
  for (std::size_t i = 0; i < finished_before.size(); ++i) EXPECT_EQ(after[i], finished_before[i]);
  EXPECT_EQ(ReadTrialsFile(dir + "/errors.jsonl", false).size(),
            static_cast<std::size_t>(expected_errors));
  // A third run has nothing to do.
  const CampaignSummary third = RunCampaign(spec, dir, FakeTrial, options);
  EXPECT_EQ(third.ran, 0);
  EXPECT_EQ(third.rerun_errors, 0);
}

TEST(Campaign, ResumeRefusesAnotherSpecConfigurationOrShardNamingWhatDiffers) {
  const auto spec = LoadCampaignSpec(ParseYaml(kSpec, "spec"), "spec");
  const std::string dir = TempDir("changed");
  CampaignRunOptions options;
  options.config = {{"trial", {{"timeout_base_s", 20}}}};
  RunCampaign(spec, dir, FakeTrial, options);
  const std::string trials_before = ReadText(dir + "/trials.jsonl");

  std::string changed_text = kSpec;
  changed_text.replace(changed_text.find("collision_radius_m: 0.6"), 23, "collision_radius_m: 0.5");
  const auto changed = LoadCampaignSpec(ParseYaml(changed_text, "spec"), "spec");
  EXPECT_THAT([&] { RunCampaign(changed, dir, FakeTrial, options); },
              ::testing::ThrowsMessage<InputError>(::testing::AllOf(
                  ::testing::HasSubstr("spec.overrides.forward_arc.collision_radius_m: 0.6 when"),
                  ::testing::HasSubstr("0.5 now"), ::testing::HasSubstr("--fresh"))));
  CampaignRunOptions set = options;
  set.config["trial"]["timeout_base_s"] = 10;  // a --set
  EXPECT_THAT([&] { RunCampaign(spec, dir, FakeTrial, set); },
              ::testing::ThrowsMessage<InputError>(
                  ::testing::HasSubstr("config.trial.timeout_base_s: 20 when")));
  CampaignRunOptions shard = options;
  shard.shard = Shard{1, 2};
  EXPECT_THAT([&] { RunCampaign(spec, dir, FakeTrial, shard); },
              ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("shard: \"0/1\" when")));
  // Equal values written differently are the same spec: 0.60 reads as 0.6.
  std::string same_text = kSpec;
  same_text.replace(same_text.find("collision_radius_m: 0.6"), 23, "collision_radius_m: 0.60");
  EXPECT_EQ(
      RunCampaign(LoadCampaignSpec(ParseYaml(same_text, "spec"), "spec"), dir, FakeTrial, options)
          .ran,
      0);
  // Nothing was run or written by the refused runs.
  EXPECT_EQ(ReadText(dir + "/trials.jsonl"), trials_before);

  // --fresh starts afresh and keeps the old results aside.
  CampaignRunOptions fresh = set;
  fresh.fresh = true;
  const CampaignSummary s = RunCampaign(changed, dir, FakeTrial, fresh);
  EXPECT_EQ(s.ran, static_cast<int>(changed.trials.size()));
  ASSERT_FALSE(s.superseded_dir.empty());
  EXPECT_EQ(ReadText(s.superseded_dir + "/trials.jsonl"), trials_before);
  EXPECT_TRUE(fs::exists(s.superseded_dir + "/campaign.json"));
  // And the directory now belongs to the changed spec and configuration.
  EXPECT_EQ(RunCampaign(changed, dir, FakeTrial, set).ran, 0);
}

TEST(Campaign, ResumeRefusesRecordsOfAnotherResolvedConfiguration) {
  const auto spec = LoadCampaignSpec(ParseYaml(kSpec, "spec"), "spec");
  const std::string dir = TempDir("hash");
  std::string hash = "aaaa";
  CampaignRunOptions options;
  options.git_rev = "rev1";
  options.resolve = [&](const TrialSpec&) { return hash; };
  auto with_hash = [&](const TrialSpec& t) {
    nlohmann::json r = FakeTrial(t);
    r["config_hash"] = hash;
    r["git_rev"] = "rev1";
    return r;
  };
  RunCampaign(spec, dir, with_hash, options);
  EXPECT_EQ(RunCampaign(spec, dir, with_hash, options).ran, 0);
  // The same spec and options, but the binary now resolves the trials differently (changed
  // defaults): the old records are not this configuration's.
  hash = "bbbb";
  options.git_rev = "rev2";
  EXPECT_THAT([&] { RunCampaign(spec, dir, with_hash, options); },
              ::testing::ThrowsMessage<InputError>(::testing::AllOf(
                  ::testing::HasSubstr("config_hash aaaa in the directory, bbbb now"),
                  ::testing::HasSubstr("its git_rev rev1, now rev2"))));
}

TEST(Campaign, TrialsThatCannotResolveStopTheCampaignBeforeAnyRuns) {
  const auto spec = LoadCampaignSpec(ParseYaml(kSpec, "spec"), "spec");
  const std::string dir = TempDir("resolve");
  CampaignRunOptions options;
  options.resolve = [](const TrialSpec& t) -> std::string {
    if (t.request.planner == "rappids") throw InputError("rappids.foo: unknown key");
    return "h";
  };
  int calls = 0;
  auto counting = [&](const TrialSpec& t) {
    ++calls;
    return FakeTrial(t);
  };
  int rappids = 0;
  for (const auto& t : spec.trials) rappids += t.request.planner == "rappids";
  EXPECT_THAT([&] { RunCampaign(spec, dir, counting, options); },
              ::testing::ThrowsMessage<InputError>(::testing::AllOf(
                  ::testing::HasSubstr(std::to_string(rappids) + " of " +
                                       std::to_string(spec.trials.size()) + " trials cannot run"),
                  ::testing::HasSubstr("from spec.scenes[0]): rappids.foo: unknown key"))));
  EXPECT_EQ(calls, 0);
  EXPECT_TRUE(Lines(dir).empty());
}

TEST(Campaign, ASecondWriterStopsAtOnceAndNoTrialIsWrittenTwice) {
  const auto spec = LoadCampaignSpec(ParseYaml(kSpec, "spec"), "spec");
  const std::string dir = TempDir("two_writers");
  const std::string path = dir + "/trials.jsonl";
  // Two processes, as two careless `arcnav campaign` commands on one --out.
  const pid_t child = ForkCampaign(spec, dir, 5);
  ASSERT_GE(child, 0);
  // Wait until the child has started writing.
  for (int i = 0; i < 4000 && ReadTrialsFile(path, false).empty(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  CampaignRunOptions options;
  EXPECT_THAT([&] { RunCampaign(spec, dir, FakeTrial, options); },
              ::testing::ThrowsMessage<InputError>(::testing::AllOf(
                  ::testing::HasSubstr("is being written by another arcnav campaign (pid " +
                                       std::to_string(child) + " on "),
                  ::testing::HasSubstr("one process writes a campaign directory at a time"))));
  int status = 0;
  waitpid(child, &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  const auto lines = ReadTrialsFile(path, false);
  EXPECT_EQ(lines.size(), spec.trials.size());  // it used to be twice as many
  std::set<std::string> ids;
  for (const auto& r : lines) EXPECT_TRUE(ids.insert(r["trial_id"]).second) << r["trial_id"];
  // The lock went with the writer: the directory can be resumed (nothing left to do).
  EXPECT_EQ(RunCampaign(spec, dir, FakeTrial, options).ran, 0);
}

}  // namespace
}  // namespace arcnav
