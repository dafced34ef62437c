#pragma once
// Campaigns (DESIGN §8; docs/campaigns.md): a YAML spec expands into trials with stable ids;
// workers run them in parallel; each finished trial appends one JSON line to
// DIR/trials.jsonl, flushed at once, so a killed campaign loses only the trials in flight.
// `--shard i/N` runs every N-th trial (by expansion index), one directory per shard; MergeShards
// (merge.h) checks and joins them.
//
// A directory is written by one process at a time (campaign.lock) and remembers what it was
// started with (campaign.json: spec, configuration, shard). Run again on the same DIR, the
// campaign refuses a different spec, configuration or shard (naming what differs) unless told
// to start afresh (the old files are moved to DIR/superseded/, never deleted); refuses records
// whose config_hash is not what this binary resolves for their trial; repairs a torn last
// line; keeps every finished trial; and runs again the trials that ended in error (their
// records are moved to DIR/errors.jsonl).

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>

#include "arcnav/sim/flight_request.h"

namespace arcnav {

/// One trial of a campaign: everything needed to run it, nothing machine-dependent.
struct TrialSpec {
  std::string trial_id;  ///< stable: scene/density/branches/speed/planner/sensing/seed/pair/run
  /// The flight (sim/flight_request.h, the type `arcnav fly` and the ROS bridge use too):
  /// planner, scene, forest density (0 for other scenes), speed, seed, pair, run, and sources
  /// that name the spec's keys in messages. Its configuration document is left null: the
  /// campaign command assembles it (--config, the spec's overrides, --set).
  FlightRequest request;
  YAML::Node overrides;  ///< the spec's parameter overrides for this planner (may be null)
  std::string origin;    ///< the spec entry it came from ("SPEC.scenes[1]"), for messages
};

/// The spec file's contents:
///   name: density
///   planners: [forward_arc, rappids, florence]
///   scenes:                      # each: a name, forest densities (forests), seeds, pairs
///     - {name: forest, densities_per_m2: [0.05, 0.075, 0.10], seeds: [1, 2, 3, 4, 5], pairs: 10}
///   speeds_mps: [2, 3, 4, 5]
///   sensing: [ideal, realistic]  # optional: the sensor stage (sim/sensing.h), default ideal
///   runs: 1
///   overrides: {forward_arc: {collision_radius_m: 0.6}}   # per planner, trial, sensing
/// A forest scene needs densities_per_m2 (an empty forest is the scene "empty"); other scenes
/// must not have them. A forest may have branches_per_trunk: [0, 2, 4] (thin obstacles,
/// scene.forest.branches.per_trunk). Trial ids are scene[/dD][/bB]/vV/PLANNER[/SENSING]/sS/pP/rR,
/// the b segment only when the spec gives branches and SENSING only when not ideal (so the ids
/// of specs without these axes are what they were). At most kMaxCampaignTrials trials.
struct CampaignSpec {
  std::string name;
  std::vector<TrialSpec> trials;  ///< expanded, in a fixed order
  YAML::Node source;              ///< the spec as read (for the report's configuration)
};

/// The most trials a spec may expand to (100 x the paper's 3150 + 30 000 is far below).
constexpr double kMaxCampaignTrials = 1e6;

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
/// Must be safe to call from several threads at once. An exception becomes an error record
/// ("outcome": "error", "error": the message, "error_kind": "input" for InputError, else
/// "internal", and the trial's planner, scene, density_per_m2, speed_mps, seed, pair, run).
using TrialFunction = std::function<nlohmann::json(const TrialSpec&)>;

/// Resolves a trial without running it (names, overrides, pair index) and returns the
/// config_hash its record will carry. Throws InputError. Called from one thread.
using TrialResolver = std::function<std::string(const TrialSpec&)>;

struct CampaignProgress {
  int done = 0;       ///< finished in this campaign, including those found on resume
  int total = 0;      ///< trials of this shard
  int successes = 0;  ///< records whose "outcome" is "success"
  double elapsed_s = 0.0;
  double remaining_s = 0.0;  ///< estimate from this run's pace
};

struct CampaignRunOptions {
  int jobs = 1;  ///< worker threads, 1..1024
  Shard shard;
  /// What every trial is run with besides the spec (the --config file with --set applied),
  /// kept in the manifest and compared on resume.
  nlohmann::json config = nlohmann::json::object();
  std::string spec_file;  ///< where the spec was read from (for the manifest)
  std::string git_rev = "unknown";
  /// When set: every trial of the shard is resolved before any runs (one bad override or
  /// scene name fails the campaign at once, naming it), and on resume every finished
  /// record's config_hash must equal its trial's.
  TrialResolver resolve;
  /// Start afresh: whatever the directory holds is moved to DIR/superseded/<time>/ first.
  bool fresh = false;
  /// Called after each finished trial (from the writer, serialized).
  std::function<void(const CampaignProgress&)> on_progress;
};

struct CampaignSummary {
  int total = 0;         ///< trials of this shard
  int skipped = 0;       ///< finished before (kept)
  int ran = 0;           ///< run now
  int failed = 0;        ///< of those, trials whose function threw ("outcome": "error")
  int rerun_errors = 0;  ///< trials that had ended in error before and were run again
  bool repaired_torn_line = false;
  std::string superseded_dir;       ///< with fresh: where the old files went ("" if none)
  std::vector<std::string> errors;  ///< "trial_id: message" of this run's error records
  std::vector<std::string> notes;   ///< things the user should know (changed revision, ...)
};

/// Resolves every trial of `shard` and returns their config_hashes in expansion order; one
/// InputError groups all the failures by message (the number of trials, the first's id and
/// the spec entry it came from).
std::vector<std::string> ResolveShard(const CampaignSpec& spec, const Shard& shard,
                                      const TrialResolver& resolve);

/// Reads DIR/trials.jsonl: the ids of complete lines. A torn last line (no newline, or not
/// valid JSON) is cut off the file; a torn line elsewhere throws (the file is not ours).
std::vector<nlohmann::json> ReadTrialsFile(const std::string& path, bool repair,
                                           bool* repaired = nullptr);

/// Runs the shard's trials not yet finished in out_dir/trials.jsonl with `jobs` workers.
/// Throws InputError (before any trial runs) when another process holds the directory, when
/// it was started with another spec, configuration or shard (unless options.fresh), when a
/// trial does not resolve, or when a record is not one of this shard's trials or carries
/// another config_hash.
CampaignSummary RunCampaign(const CampaignSpec& spec, const std::string& out_dir,
                            const TrialFunction& run_trial, const CampaignRunOptions& options);

/// The manifest of a campaign directory for `spec` run with `options` (campaign.json).
nlohmann::json MakeManifest(const CampaignSpec& spec, const CampaignRunOptions& options);

/// What differs between two manifests' spec, configuration and shard, one line each;
/// empty when they describe the same campaign.
std::vector<std::string> ManifestDifferences(const nlohmann::json& then, const nlohmann::json& now,
                                             const std::string& then_name,
                                             const std::string& now_name);

}  // namespace arcnav
