// arcnav campaign: runs a campaign spec (DESIGN §8), resumable and shardable.
#include <unistd.h>

#include <cstdio>
#include <memory>
#include <string>

#include "arcnav/cli/commands.h"
#include "arcnav/cli/replay.h"
#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/experiments/campaign.h"
#include "arcnav/sim/flight.h"

namespace arcnav::cli {
namespace {

struct CampaignArgs {
  std::string spec;
  std::string out;
  int jobs = 1;
  std::string shard = "0/1";
  std::string config_file;
  std::vector<std::string> sets;
  bool replays = false;
};

// The revision of the source tree this binary runs from, or "unknown".
std::string GitRevision() {
  std::string rev = "unknown";
  const std::string cmd =
      std::string("git -C '") + ARCNAV_SOURCE_DIR + "' rev-parse --short=12 HEAD 2>/dev/null";
  if (std::FILE* p = popen(cmd.c_str(), "r")) {
    char buf[64] = {0};
    if (std::fgets(buf, sizeof(buf), p) != nullptr) {
      rev = buf;
      while (!rev.empty() && (rev.back() == '\n' || rev.back() == '\r')) rev.pop_back();
    }
    pclose(p);
  }
  return rev;
}

std::string FormatDuration(double s) {
  char buf[32];
  const int total = static_cast<int>(s + 0.5);
  std::snprintf(buf, sizeof(buf), "%d:%02d:%02d", total / 3600, (total / 60) % 60, total % 60);
  return buf;
}

void Run(const CampaignArgs& args) {
  const CampaignSpec spec = LoadCampaignSpec(LoadYamlFile(args.spec), args.spec);
  YAML::Node base =
      args.config_file.empty() ? YAML::Node(YAML::NodeType::Map) : LoadYamlFile(args.config_file);
  for (const auto& s : args.sets) ApplyOverride(&base, s);
  // The spec's "overrides.trial" section applies to every trial.
  if (spec.source["overrides"] && spec.source["overrides"]["trial"]) {
    base["trial"] = spec.source["overrides"]["trial"];
  }
  const std::string git_rev = GitRevision();
  const CampaignReplays replays(args.replays, args.out);
  CampaignRunOptions options;
  options.jobs = args.jobs;
  options.shard = ParseShard(args.shard);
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
    FlightRequest request;
    request.scene = t.scene;
    request.density_per_m2 = t.density_per_m2;
    request.pair = t.pair;
    request.run = t.run;
    request.speed_mps = t.speed_mps;
    request.planner = t.planner;
    request.seed = t.seed;
    request.sources = {"the campaign's speeds_mps", "the campaign's densities_per_m2",
                       "the campaign's seeds"};
    YAML::Node config = YAML::Clone(base);
    if (t.overrides.IsDefined() && !t.overrides.IsNull()) config[t.planner] = t.overrides;
    request.config = config;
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
  const CampaignSummary summary = RunCampaign(spec, args.out, run_trial, options);
  if (tty) std::fprintf(stderr, "\n");
  std::printf("campaign %s: ran %d, skipped %d (already done), errors %d%s -> %s/trials.jsonl\n",
              spec.name.c_str(), summary.ran, summary.skipped, summary.failed,
              summary.repaired_torn_line ? ", repaired a torn last line" : "", args.out.c_str());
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
  cmd->add_flag("--replays", args->replays,
                "Write each trial's replay page to DIR/replays/ (arcnav report links them)");
  cmd->callback([args] { Run(*args); });
}

}  // namespace arcnav::cli
