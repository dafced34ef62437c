#pragma once
// Joining the shards of one campaign (docs/campaigns.md): each `--shard i/N` run writes its own
// directory (a Slurm array task, or any machine); MergeShards checks that together they are the
// whole campaign, each trial exactly once and finished, and writes them as one campaign
// directory that `arcnav report` reads and `arcnav campaign` resumes (with nothing left to do).

#include <string>
#include <vector>

namespace arcnav {

struct MergeOptions {
  /// Replace an out_dir that already holds other results (they are moved to
  /// out_dir/superseded/, not deleted). Without it such an out_dir is refused.
  bool fresh = false;
};

struct MergeSummary {
  int shards = 0;
  int trials = 0;                  ///< records written, one per trial
  bool unchanged = false;          ///< out_dir already held exactly this merge
  std::string superseded_dir;      ///< with fresh: where the old files went ("" if none)
  std::vector<std::string> notes;  ///< e.g. records from more than one git revision
};

/// Merges `shard_dirs` (campaign directories, each with its campaign.json) into `out_dir`:
/// out_dir/trials.jsonl holds every trial's record in the spec's expansion order, and
/// out_dir/campaign.json the spec and configuration with shard 0/1. Refuses, with an
/// InputError listing every problem and writing nothing, when: a directory is still being
/// written (its lock is held) or has no manifest; the shards were started with different
/// specs or configurations (naming what differs) or shard counts; a shard index is missing or
/// given twice; a record is not a trial of its shard; a trial is missing, has more than one
/// record, or ended in error (resume that shard: its error trials run again).
MergeSummary MergeShards(const std::vector<std::string>& shard_dirs, const std::string& out_dir,
                         const MergeOptions& options = {});

}  // namespace arcnav
