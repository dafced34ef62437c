#include "arcnav/experiments/campaign_dir.h"

#include <filesystem>
#include <fstream>
#include <sstream>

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
using ::testing::HasSubstr;

TEST(CampaignDir, YamlToJsonReadsScalarsAsTheConfigurationDoes) {
  const nlohmann::json j = YamlToJson(
      ParseYaml("a: 0.60\nb: [1, 2.5e1, -3]\nc: 'quoted 1'\nd: \"2\"\ne: true\nf: ~\ng: text\n"
                "seed: 18446744073709551615\nnested: {x: {y: 1}}\n",
                "t"));
  EXPECT_EQ(j["a"], 0.6);
  EXPECT_EQ(j["b"], nlohmann::json::parse("[1, 25.0, -3]"));
  EXPECT_EQ(j["c"], "quoted 1");
  EXPECT_EQ(j["d"], "2");  // quoted: a string
  EXPECT_EQ(j["e"], true);
  EXPECT_TRUE(j["f"].is_null());
  EXPECT_EQ(j["g"], "text");
  EXPECT_EQ(j["seed"].get<std::uint64_t>(), 18446744073709551615ull);  // not rounded
  EXPECT_EQ(j["nested"]["x"]["y"], 1);
}

TEST(CampaignDir, DifferencesAreNamedByTheirKeyPath) {
  const auto then = nlohmann::json::parse(R"({"a": 1, "b": {"c": [1, 2], "d": "x"}, "e": 2})");
  const auto now = nlohmann::json::parse(R"({"a": 1.0, "b": {"c": [1, 2, 3], "f": true}, "e": 2})");
  const auto diff = JsonDifferences(then, now, "spec", "then", "now");
  ASSERT_EQ(diff.size(), 3u);
  EXPECT_EQ(diff[0], "spec.b.c: [1,2] then, [1,2,3] now");
  EXPECT_EQ(diff[1], "spec.b.d: \"x\" then, (absent) now");
  EXPECT_EQ(diff[2], "spec.b.f: (absent) then, true now");
  EXPECT_TRUE(JsonDifferences(then, then, "spec", "then", "now").empty());
  // A section present on one side only is named key by key.
  const auto added = JsonDifferences(nlohmann::json::parse(R"({"x": 1})"),
                                     nlohmann::json::parse(R"({"x": 1, "trial": {"t": 2}})"),
                                     "config", "then", "now");
  ASSERT_EQ(added.size(), 1u);
  EXPECT_EQ(added[0], "config.trial.t: (absent) then, 2 now");
}

TEST(CampaignDir, LocksConflictAndNameTheirHolder) {
  const std::string dir = TempDir("lock");
  {
    const CampaignLock a(dir);
    EXPECT_THAT([&] { const CampaignLock b(dir); },
                ::testing::ThrowsMessage<InputError>(
                    HasSubstr("(pid " + std::to_string(::getpid()) + " on " + HostName())));
    EXPECT_THROW(CampaignLock(dir, CampaignLock::Mode::kShared), InputError);
  }
  {
    // Readers share; a writer waits for none of them but is refused while they read.
    const CampaignLock r1(dir, CampaignLock::Mode::kShared);
    const CampaignLock r2(dir, CampaignLock::Mode::kShared);
    EXPECT_THROW(CampaignLock{dir}, InputError);
  }
  EXPECT_NO_THROW(CampaignLock{dir});  // released with its holders
}

TEST(CampaignDir, WritesReplaceWholeFilesAndMoveAsideKeepsEverything) {
  const std::string dir = TempDir("files");
  WriteFileAtomically(TrialsPath(dir), "one\n");
  WriteFileAtomically(TrialsPath(dir), "two\n");
  EXPECT_EQ(ReadText(TrialsPath(dir)), "two\n");
  EXPECT_FALSE(fs::exists(TrialsPath(dir) + ".tmp"));
  AppendDurably(ErrorsPath(dir), "e1\n");
  AppendDurably(ErrorsPath(dir), "e2\n");
  EXPECT_EQ(ReadText(ErrorsPath(dir)), "e1\ne2\n");
  const std::string aside = MoveAside(dir);
  ASSERT_FALSE(aside.empty());
  EXPECT_EQ(ReadText(aside + "/trials.jsonl"), "two\n");
  EXPECT_EQ(ReadText(aside + "/errors.jsonl"), "e1\ne2\n");
  EXPECT_FALSE(fs::exists(TrialsPath(dir)));
  EXPECT_EQ(MoveAside(dir), "");  // nothing left to move
  WriteFileAtomically(TrialsPath(dir), "three\n");
  const std::string again = MoveAside(dir);  // same second: a new folder all the same
  EXPECT_NE(again, aside);
  EXPECT_EQ(ReadText(again + "/trials.jsonl"), "three\n");
}

TEST(CampaignDir, ManifestsAreReadOrRefused) {
  const std::string dir = TempDir("manifest");
  EXPECT_TRUE(ReadManifest(dir).is_null());
  std::ofstream(ManifestPath(dir)) << "{\"something\": 1}\n";
  EXPECT_THAT([&] { ReadManifest(dir); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("not an arcnav campaign manifest")));
}

}  // namespace
}  // namespace arcnav
