#include "arcnav/experiments/merge.h"

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>

#include "arcnav/common/check.h"
#include "arcnav/experiments/campaign.h"
#include "arcnav/experiments/campaign_dir.h"

namespace arcnav {
namespace fs = std::filesystem;
namespace {

constexpr std::size_t kIdsShown = 5;

std::string SomeIds(const std::vector<std::string>& ids) {
  std::string out;
  for (std::size_t k = 0; k < ids.size() && k < kIdsShown; ++k) out += (k ? ", " : "") + ids[k];
  if (ids.size() > kIdsShown) out += ", ...";
  return out;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

struct ShardDir {
  std::string dir;
  nlohmann::json manifest;
  Shard shard;
};

}  // namespace

MergeSummary MergeShards(const std::vector<std::string>& shard_dirs, const std::string& out_dir,
                         const MergeOptions& options) {
  ARCNAV_THROW_UNLESS(!shard_dirs.empty(), "merge: no shard directories given");
  std::error_code ec;
  const fs::path out_canonical = fs::weakly_canonical(out_dir, ec);
  std::vector<std::unique_ptr<CampaignLock>> locks;
  std::vector<ShardDir> shards;
  for (const std::string& d : shard_dirs) {
    ARCNAV_THROW_UNLESS(fs::is_directory(d), "merge: " << d << " is not a directory");
    ARCNAV_THROW_UNLESS(fs::weakly_canonical(d, ec) != out_canonical,
                        "merge: --out " << out_dir << " is also one of the shards");
    // Shared: several merges may read at once; a shard still being written stops the merge.
    locks.push_back(std::make_unique<CampaignLock>(d, CampaignLock::Mode::kShared));
    ShardDir s;
    s.dir = d;
    s.manifest = ReadManifest(d);
    ARCNAV_THROW_UNLESS(!s.manifest.is_null(),
                        "merge: " << d << " has no campaign.json (not a campaign directory, or one "
                                  << "made before arcnav kept a manifest)");
    s.shard = ParseShard(s.manifest["shard"].get<std::string>());
    shards.push_back(std::move(s));
  }

  std::vector<std::string> problems;
  // One campaign: the same spec and configuration, the same shard count, each index once.
  const ShardDir& ref = shards.front();
  const int n = ref.shard.count;
  std::map<int, std::string> by_index;
  for (const ShardDir& s : shards) {
    nlohmann::json a = ref.manifest, b = s.manifest;
    a["shard"] = b["shard"] = "";  // compared below
    for (const auto& line : ManifestDifferences(a, b, "in " + ref.dir, "in " + s.dir)) {
      problems.push_back("not the same campaign: " + line);
    }
    if (s.shard.count != n) {
      problems.push_back(s.dir + " is shard " + s.manifest["shard"].get<std::string>() + ", " +
                         ref.dir + " shard " + ref.manifest["shard"].get<std::string>() +
                         ": different shard counts");
      continue;
    }
    const auto [it, inserted] = by_index.emplace(s.shard.index, s.dir);
    if (!inserted) {
      problems.push_back("shard " + std::to_string(s.shard.index) + "/" + std::to_string(n) +
                         " given twice: " + it->second + " and " + s.dir);
    }
  }
  if (problems.empty()) {
    std::vector<std::string> missing;
    for (int i = 0; i < n; ++i) {
      if (by_index.count(i) == 0) missing.push_back(std::to_string(i));
    }
    if (!missing.empty()) {
      problems.push_back(std::to_string(missing.size()) + " of " + std::to_string(n) +
                         " shards not given: " + SomeIds(missing));
    }
  }
  if (!problems.empty()) {
    std::string text;
    for (const auto& p : problems) text += "\n  " + p;
    throw InputError("merge: nothing written:" + text);
  }

  const std::string spec_name = ref.manifest.value("spec_file", std::string("spec"));
  const CampaignSpec spec =
      LoadCampaignSpec(YAML::Load(ref.manifest["spec_yaml"].get<std::string>()),
                       spec_name.empty() ? "spec" : spec_name);
  std::map<std::string, std::size_t> index_of;
  for (std::size_t i = 0; i < spec.trials.size(); ++i) index_of[spec.trials[i].trial_id] = i;

  // Every record of every shard, placed by its trial's expansion index.
  std::vector<std::string> line_of(spec.trials.size());
  std::vector<std::string> where_of(spec.trials.size());
  std::map<std::string, int> git_revs;
  for (const ShardDir& s : shards) {
    const std::string path = TrialsPath(s.dir);
    bool torn = false;
    const auto records = ReadTrialsFile(path, /*repair=*/false, &torn);
    std::vector<std::string> errors, strangers, duplicated, missing;
    std::set<std::string> errored;
    for (std::size_t line = 0; line < records.size(); ++line) {
      const nlohmann::json& r = records[line];
      const std::string id = r["trial_id"].is_string() ? r["trial_id"].get<std::string>() : "?";
      const auto it = index_of.find(id);
      if (it == index_of.end() || static_cast<int>(it->second % n) != s.shard.index) {
        strangers.push_back(id + " (line " + std::to_string(line + 1) + ")");
        continue;
      }
      if (r.value("outcome", "") == "error") {
        errored.insert(id);
        continue;
      }
      const std::string where = path + ":" + std::to_string(line + 1);
      if (!line_of[it->second].empty()) {
        duplicated.push_back(id + " (" + where_of[it->second] + " and " + where + ")");
        continue;
      }
      line_of[it->second] = r.dump();
      where_of[it->second] = where;
      ++git_revs[r.value("git_rev", std::string("unknown"))];
    }
    for (std::size_t i = static_cast<std::size_t>(s.shard.index); i < spec.trials.size();
         i += static_cast<std::size_t>(n)) {
      if (!line_of[i].empty()) continue;
      (errored.count(spec.trials[i].trial_id) ? errors : missing)
          .push_back(spec.trials[i].trial_id);
    }
    const std::string name = "shard " + s.manifest["shard"].get<std::string>() + " (" + s.dir + ")";
    if (!missing.empty()) {
      problems.push_back(name + ": " + std::to_string(missing.size()) +
                         " trials missing (not finished" +
                         (torn ? "; its last line is torn: it was killed mid-write" : "") +
                         "): " + SomeIds(missing));
    }
    if (!errors.empty()) {
      problems.push_back(name + ": " + std::to_string(errors.size()) +
                         " trials ended in error: " + SomeIds(errors));
    }
    if (!strangers.empty()) {
      problems.push_back(name + ": " + std::to_string(strangers.size()) +
                         " records are not trials of this shard: " + SomeIds(strangers));
    }
    if (!duplicated.empty()) {
      problems.push_back(name + ": " + std::to_string(duplicated.size()) +
                         " trials have more than one record: " + SomeIds(duplicated));
    }
  }
  if (!problems.empty()) {
    std::string text;
    for (const auto& p : problems) text += "\n  " + p;
    throw InputError("merge: nothing written:" + text +
                     "\nResume the shards named (run `arcnav campaign` again with the same spec, "
                     "--out and --shard, or requeue their array tasks), then merge again.");
  }

  MergeSummary summary;
  summary.shards = static_cast<int>(shards.size());
  summary.trials = static_cast<int>(spec.trials.size());
  if (git_revs.size() > 1) {
    std::string revs;
    for (const auto& [rev, count] : git_revs) {
      revs += (revs.empty() ? "" : ", ") + rev + " (" + std::to_string(count) + ")";
    }
    summary.notes.push_back("the records come from " + std::to_string(git_revs.size()) +
                            " git revisions: " + revs);
  }
  std::string text;
  for (const std::string& l : line_of) text += l + "\n";

  fs::create_directories(out_dir);
  const CampaignLock out_lock(out_dir);
  const std::string out_trials = TrialsPath(out_dir);
  if (fs::exists(out_trials) || fs::exists(ManifestPath(out_dir))) {
    if (fs::exists(out_trials) && ReadText(out_trials) == text) {
      summary.unchanged = true;
      return summary;
    }
    ARCNAV_THROW_UNLESS(options.fresh, "merge: " << out_dir
                                                 << " already holds other results (trials.jsonl "
                                                    "or campaign.json): choose another --out, or "
                                                    "add --fresh to move them to "
                                                 << out_dir << "/superseded/");
    summary.superseded_dir = MoveAside(out_dir);
  }
  nlohmann::json manifest = ref.manifest;
  manifest["shard"] = "0/1";
  manifest["shard_trials"] = spec.trials.size();
  manifest["sessions"] = nlohmann::json::array();
  manifest["merged"] = {{"time", UtcNow()}, {"host", HostName()}};
  manifest["merged_from"] = nlohmann::json::array();
  for (const ShardDir& s : shards) {
    manifest["merged_from"].push_back(
        {{"dir", s.dir}, {"shard", s.manifest["shard"]}, {"sessions", s.manifest["sessions"]}});
  }
  // trials.jsonl before campaign.json: a kill in between leaves results without a manifest,
  // which `arcnav campaign` adopts after checking their config_hash.
  WriteFileAtomically(out_trials, text);
  WriteFileAtomically(ManifestPath(out_dir), manifest.dump(1) + "\n");
  return summary;
}

}  // namespace arcnav
