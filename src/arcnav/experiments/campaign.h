#pragma once
// Campaigns (DESIGN §8): a YAML spec expands into trials with stable ids; workers run them in
// parallel; each finished trial appends one JSON line to DIR/trials.jsonl, flushed at once, so
// a killed campaign loses only the trials in flight. Run again on the same DIR it skips what
// is done and repairs a torn last line. `--shard i/N` runs every N-th trial (by expansion
// index), so shard files concatenate into the whole campaign.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>

namespace arcnav {

/// One trial of a campaign: everything needed to run it, nothing machine-dependent.
struct TrialSpec {
  std::string trial_id;         ///< stable: planner/scene/density/speed/seed/pair/run
  std::string planner;          ///< "forward_arc", "rappids", "florence"
  std::string scene;            ///< "forest", "empty", "cave1", ...
  double density_per_m2 = 0.0;  ///< forests only, else 0
  double speed_mps = 3.0;
  std::uint64_t seed = 1;  ///< scene seed (forest layout)
  int pair = 0;            ///< start–goal pair index within the scene
  int run = 0;             ///< repetition index (perturbs the start)
  YAML::Node overrides;    ///< the spec's parameter overrides for this planner (may be null)
};

/// The spec file's contents:
///   name: density
///   planners: [forward_arc, rappids, florence]
///   scenes:                      # each: a name, forest densities (forests), seeds, pairs
///     - {name: forest, densities_per_m2: [0.05, 0.075, 0.10], seeds: [1, 2, 3, 4, 5], pairs: 10}
///   speeds_mps: [2, 3, 4, 5]
///   runs: 1
///   overrides: {forward_arc: {collision_radius_m: 0.6}}   # per planner, optional
struct CampaignSpec {
  std::string name;
  std::vector<TrialSpec> trials;  ///< expanded, in a fixed order
  YAML::Node source;              ///< the spec as read (for the report's configuration)
};

/// Parses and expands a spec. Throws InputError naming the key on unknown keys or bad values.
CampaignSpec LoadCampaignSpec(const YAML::Node& node, const std::string& what);

/// Shard i of N (0-based i): the trials whose expansion index % N == i.
struct Shard {
  int index = 0;
  int count = 1;
};
/// Parses "i/N" (0 <= i < N); throws InputError otherwise.
Shard ParseShard(const std::string& text);

/// Runs a trial and returns its JSON record (without trial_id, which the runner adds).
/// Must be safe to call from several threads at once.
using TrialFunction = std::function<nlohmann::json(const TrialSpec&)>;

struct CampaignProgress {
  int done = 0;       ///< finished in this campaign, including those found on resume
  int total = 0;      ///< trials of this shard
  int successes = 0;  ///< records whose "outcome" is "success"
  double elapsed_s = 0.0;
  double remaining_s = 0.0;  ///< estimate from this run's pace
};

struct CampaignRunOptions {
  int jobs = 1;
  Shard shard;
  /// Called after each finished trial (from the writer, serialized).
  std::function<void(const CampaignProgress&)> on_progress;
};

struct CampaignSummary {
  int skipped = 0;  ///< already in trials.jsonl
  int ran = 0;
  int failed = 0;  ///< trials whose function threw (recorded with "outcome": "error")
  bool repaired_torn_line = false;
};

/// Reads DIR/trials.jsonl: the ids of complete lines. A torn last line (no newline, or not
/// valid JSON) is cut off the file; a torn line elsewhere throws (the file is not ours).
std::vector<nlohmann::json> ReadTrialsFile(const std::string& path, bool repair,
                                           bool* repaired = nullptr);

/// Runs the shard's trials not yet in out_dir/trials.jsonl with `jobs` workers.
CampaignSummary RunCampaign(const CampaignSpec& spec, const std::string& out_dir,
                            const TrialFunction& run_trial, const CampaignRunOptions& options);

}  // namespace arcnav
