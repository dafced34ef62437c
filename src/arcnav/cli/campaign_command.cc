// arcnav campaign: runs a campaign spec (DESIGN §8), resumable and shardable.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "arcnav/cli/commands.h"
#include "arcnav/cli/replay.h"
#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/experiments/campaign.h"
#include "arcnav/experiments/campaign_dir.h"
#include "arcnav/experiments/merge.h"
#include "arcnav/scene/scene_registry.h"
#include "arcnav/sim/flight.h"
#include "arcnav_git_revision.h"

namespace arcnav::cli {
namespace {

struct CampaignArgs {
  std::string spec;
  std::string out;
  int jobs = 1;
  std::string shard = "0/1";
  std::string config_file;
  std::vector<std::string> sets;
  bool fresh = false;
  bool check = false;
  bool replays = false;
};

std::string FormatDuration(double s) {
  char buf[32];
  const int total = static_cast<int>(s + 0.5);
  std::snprintf(buf, sizeof(buf), "%d:%02d:%02d", total / 3600, (total / 60) % 60, total % 60);
  return buf;
}

// Merges `src` into `dst` key by key (maps recursively; anything else replaces).
void MergeInto(YAML::Node dst, const YAML::Node& src, const std::string& path) {
  ARCNAV_THROW_UNLESS(src.IsMap(), path << ": expected a map of keys");
  for (const auto& kv : src) {
    const std::string key = kv.first.as<std::string>();
    if (kv.second.IsMap() && dst[key] && dst[key].IsMap()) {
      MergeInto(dst[key], kv.second, path + "." + key);
    } else {
      dst[key] = YAML::Clone(kv.second);
    }
  }
}

// The configuration document of one planner's trials. Precedence, lowest first: the
// defaults, the --config file, the spec's overrides (`trial`, `sensing` and the planner's
// section), the --set assignments (the command line has the last word).
YAML::Node PlannerDocument(const YAML::Node& file, const CampaignSpec& spec,
                           const std::string& planner, const std::vector<std::string>& sets) {
  YAML::Node doc = YAML::Clone(file);
  const YAML::Node overrides = spec.source["overrides"];
  for (const std::string& section : {std::string("trial"), std::string("sensing"), planner}) {
    if (!overrides || !overrides[section] || overrides[section].IsNull()) continue;
    if (!doc[section] || !doc[section].IsMap()) doc[section] = YAML::Node(YAML::NodeType::Map);
    MergeInto(doc[section], overrides[section], "overrides." + section);
  }
  for (const auto& a : sets) ApplyOverride(&doc, a);
  return doc;
}

FlightRequest RequestOf(const TrialSpec& t, const YAML::Node& config) {
  FlightRequest request = t.request;
  request.config = config;
  return request;
}

void Run(const CampaignArgs& args) {
  const CampaignSpec spec = LoadCampaignSpec(LoadYamlFile(args.spec), args.spec);
  const YAML::Node file =
      args.config_file.empty() ? YAML::Node(YAML::NodeType::Map) : LoadYamlFile(args.config_file);
  ARCNAV_THROW_UNLESS(file.IsMap(), args.config_file << ": expected a map of sections");
  // What every trial runs with besides the spec: the file with the --set assignments, kept
  // in the directory's manifest (the spec is kept beside it).
  YAML::Node base = YAML::Clone(file);
  for (const auto& a : args.sets) ApplyOverride(&base, a);
  std::map<std::string, YAML::Node> documents;
  for (const TrialSpec& t : spec.trials) {
    if (documents.count(t.request.planner) == 0) {
      documents[t.request.planner] = PlannerDocument(file, spec, t.request.planner, args.sets);
    }
  }
  // The revision this binary was built from (cmake/git_revision.cmake): 12 hex digits, with
  // "-dirty" if tracked files differed from it, or "unknown".
  const std::string git_rev = ARCNAV_GIT_REVISION;
  const CampaignReplays replays(args.replays && !args.check, args.out);
  CampaignRunOptions options;
  options.jobs = args.jobs;
  options.shard = ParseShard(args.shard);
  options.config = YamlToJson(base);
  options.spec_file = args.spec;
  options.git_rev = git_rev;
  options.fresh = args.fresh;
  // Every trial is resolved before any flies (one ResolveFlight per distinct configuration):
  // a misspelt override, planner or scene, or a pair the scene does not have, stops the
  // campaign at once instead of filling trials.jsonl with errors.
  std::map<std::string, std::string> hashes;
  std::map<std::string, int> pair_counts;
  options.resolve = [&](const TrialSpec& t) {
    std::ostringstream key;
    key << t.request.planner << '|' << t.request.scene << '|'
        << ExactNumber(t.request.density_per_m2) << '|' << ExactNumber(t.request.speed_mps) << '|'
        << t.request.seed << '|' << t.request.sensing << '|'
        << (t.request.branches_per_trunk ? ExactNumber(*t.request.branches_per_trunk) : "-");
    auto it = hashes.find(key.str());
    if (it == hashes.end()) {
      const ResolvedFlight r = ResolveFlight(RequestOf(t, documents.at(t.request.planner)));
      const std::string scene_key = t.request.scene + '|' + ExactNumber(t.request.density_per_m2);
      if (pair_counts.count(scene_key) == 0) {
        pair_counts[scene_key] = ScenePairCount(t.request.scene, r.scene);
      }
      it = hashes.emplace(key.str(), r.config_hash).first;
    }
    const int count = pair_counts.at(t.request.scene + '|' + ExactNumber(t.request.density_per_m2));
    ARCNAV_THROW_UNLESS(count < 0 || t.request.pair < count,
                        "pairs: scene '" << t.request.scene << "' has " << count << " pairs (0.."
                                         << count - 1 << "), the spec asks for more");
    return it->second;
  };
  const bool tty = isatty(STDERR_FILENO) != 0;
  options.on_progress = [tty](const CampaignProgress& p) {
    const int width = 30;
    const int filled = p.total > 0 ? width * p.done / p.total : width;
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.resize(width, '.');
    std::fprintf(stderr, "%s[%s] %d/%d trials, %d successes (%.0f%%), elapsed %s, left %s%s",
                 tty ? "\r" : "", bar.c_str(), p.done, p.total, p.successes,
                 p.done > 0 ? 100.0 * p.successes / p.done : 0.0,
                 FormatDuration(p.elapsed_s).c_str(), FormatDuration(p.remaining_s).c_str(),
                 tty ? "" : "\n");
    std::fflush(stderr);
  };
  auto run_trial = [&](const TrialSpec& t) {
    const FlightRequest request = RequestOf(t, documents.at(t.request.planner));
    ReplayRecorder recorder;
    TrialObservers observers;
    if (replays.enabled()) recorder.Attach(&observers);
    const FlightOutput out = Fly(request, observers, /*keep_round_details=*/replays.enabled());
    nlohmann::json record = ResultJson(request, out);
    replays.Write(t.trial_id, request, out, recorder, &record);
    record["git_rev"] = git_rev;
    // A light trajectory for the report's overlays: 2 Hz samples of x, y.
    nlohmann::json path = nlohmann::json::array();
    for (std::size_t i = 0; i < out.trial.trajectory.size(); i += 50) {
      const auto& s = out.trial.trajectory[i];
      path.push_back({std::round(s.p_WB.x() * 100) / 100, std::round(s.p_WB.y() * 100) / 100});
    }
    record["path_xy"] = path;
    return record;
  };
  if (args.check) {
    // Resolve the shard's trials and stop: nothing is read or written in --out (a batch
    // submission checks its spec this way before any task starts).
    const int total = static_cast<int>(ResolveShard(spec, options.shard, options.resolve).size());
    std::printf(
        "campaign %s: %d trials resolve (spec, configuration, scenes, pairs); nothing run\n",
        spec.name.c_str(), total);
    return;
  }
  const CampaignSummary summary = RunCampaign(spec, args.out, run_trial, options);
  if (tty && summary.ran > 0) std::fprintf(stderr, "\n");
  if (!summary.superseded_dir.empty()) {
    std::printf("campaign %s: started afresh; the earlier results are in %s\n", spec.name.c_str(),
                summary.superseded_dir.c_str());
  }
  std::printf("campaign %s: ran %d, skipped %d (already done), errors %d%s -> %s/trials.jsonl\n",
              spec.name.c_str(), summary.ran, summary.skipped, summary.failed,
              summary.repaired_torn_line ? ", repaired a torn last line" : "", args.out.c_str());
  if (summary.rerun_errors > 0) {
    std::printf(
        "campaign %s: %d of them had ended in error before and were run again (their "
        "old records: %s/errors.jsonl)\n",
        spec.name.c_str(), summary.rerun_errors, args.out.c_str());
  }
  for (const auto& note : summary.notes)
    std::printf("campaign %s: note: %s\n", spec.name.c_str(), note.c_str());
  std::fflush(stdout);
  if (summary.failed > 0) {
    // Not a success: the directory is incomplete. The errors are recorded (the report counts
    // them) and run again when the same command is repeated.
    std::map<std::string, int> count;
    std::vector<std::string> order;
    for (const auto& e : summary.errors) {
      const std::string message = e.substr(e.find(": ") + 2);
      if (count[message]++ == 0) order.push_back(e);
    }
    std::string text;
    for (std::size_t k = 0; k < order.size() && k < 6; ++k) {
      const std::string message = order[k].substr(order[k].find(": ") + 2);
      text += "\n  " + std::to_string(count[message]) + " x " + order[k];
    }
    if (order.size() > 6) text += "\n  ...";
    throw std::runtime_error(
        std::to_string(summary.failed) + " of " + std::to_string(summary.total) +
        " trials ended in error (recorded with \"outcome\": \"error\" in " + args.out +
        "/trials.jsonl):" + text +
        "\nRun the same command again to run them again (after fixing their cause: a pairs "
        "file, a mesh, the machine; a changed spec or --set needs --fresh).");
  }
}

void Merge(const std::vector<std::string>& dirs, const std::string& out, bool fresh) {
  MergeOptions options;
  options.fresh = fresh;
  const MergeSummary s = MergeShards(dirs, out, options);
  if (!s.superseded_dir.empty()) {
    std::printf("merge: the earlier results in %s were moved to %s\n", out.c_str(),
                s.superseded_dir.c_str());
  }
  std::printf("merge: %d shards, %d trials, each once and finished%s -> %s/trials.jsonl\n",
              s.shards, s.trials, s.unchanged ? " (already merged, unchanged)" : "", out.c_str());
  for (const auto& note : s.notes) std::printf("merge: note: %s\n", note.c_str());
}

}  // namespace

void AddCampaignCommand(CLI::App* app) {
  auto args = std::make_shared<CampaignArgs>();
  auto* cmd = app->add_subcommand("campaign", "Run a campaign of trials (resumable, shardable)");
  cmd->add_option("spec", args->spec, "Campaign spec (YAML)")->required();
  cmd->add_option("--out", args->out, "Output directory (trials.jsonl)")->required();
  cmd->add_option("--jobs", args->jobs, "Parallel workers")->capture_default_str();
  cmd->add_option("--shard", args->shard, "Run shard i of N (0-based): i/N")->capture_default_str();
  cmd->add_option("--config", args->config_file, "YAML configuration applied to every trial");
  cmd->add_option("--set", args->sets, "Override: section.key=value (repeatable)");
  cmd->add_flag("--fresh", args->fresh,
                "Start afresh: move what --out holds to --out/superseded/<time>/ first (needed "
                "to reuse a directory with another spec, configuration or shard)");
  cmd->add_flag("--check", args->check,
                "Only resolve the trials (spec, configuration, scene names, pairs) and exit; "
                "--out is not touched");
  cmd->add_flag("--replays", args->replays,
                "Write each trial's replay page to DIR/replays/ (arcnav report links them)");
  cmd->callback([args] { Run(*args); });

  // `arcnav merge`: registered here because it is the campaign's other half.
  struct MergeArgs {
    std::vector<std::string> dirs;
    std::string out;
    bool fresh = false;
  };
  auto margs = std::make_shared<MergeArgs>();
  auto* merge = app->add_subcommand(
      "merge", "Check that shard directories make one whole campaign and join them");
  merge->add_option("dirs", margs->dirs, "Shard directories (each from arcnav campaign --shard)")
      ->required();
  merge->add_option("--out", margs->out, "Output campaign directory (trials.jsonl)")->required();
  merge->add_flag("--fresh", margs->fresh,
                  "Move results already in --out to --out/superseded/<time>/ instead of refusing");
  merge->callback([margs] { Merge(margs->dirs, margs->out, margs->fresh); });
}

}  // namespace arcnav::cli
