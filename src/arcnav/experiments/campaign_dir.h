#pragma once
// The files of a campaign directory besides trials.jsonl, and the safety rules around them:
//   campaign.lock   flock()ed by the one process writing the directory; holds its pid, host
//                   and start time, so a second writer is told who holds it;
//   campaign.json   the manifest: the spec, the configuration and the shard the directory was
//                   started with, compared on every resume;
//   errors.jsonl    error records moved out of trials.jsonl when their trials are run again;
//   superseded/     earlier results moved aside by --fresh (never deleted).
// Writes that replace a file go through a temporary file, fsync and rename, so a kill leaves
// the old file or the new one.

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>

namespace arcnav {

/// An exclusive (or shared) flock on DIR/campaign.lock, held for the object's life and
/// released by the kernel if the process dies. Throws InputError at once, naming the holder,
/// when another process holds a conflicting lock. Locks are per open file, so two objects
/// conflict even within one process. (flock works across NFS clients on Linux, which emulate
/// it with POSIX locks.)
class CampaignLock {
 public:
  enum class Mode { kExclusive, kShared };
  CampaignLock(const std::string& dir, Mode mode = Mode::kExclusive);
  ~CampaignLock();
  CampaignLock(const CampaignLock&) = delete;
  CampaignLock& operator=(const CampaignLock&) = delete;

 private:
  int fd_ = -1;
};

/// Paths of the files above.
std::string TrialsPath(const std::string& dir);
std::string ManifestPath(const std::string& dir);
std::string ErrorsPath(const std::string& dir);

/// Replaces `path` with `text` atomically (temporary file, fsync, rename, fsync of the folder).
void WriteFileAtomically(const std::string& path, const std::string& text);

/// Appends `text` to `path` (created if absent) and fsyncs it.
void AppendDurably(const std::string& path, const std::string& text);

/// Moves the campaign files that exist in `dir` (trials.jsonl, errors.jsonl, campaign.json)
/// into a new folder dir/superseded/<UTC time>/ and returns its path; "" when there was
/// nothing to move.
std::string MoveAside(const std::string& dir);

/// A YAML document as JSON: maps and sequences as such; plain scalars that read as numbers
/// become numbers, true/false booleans, null/~ null; quoted scalars and all others strings.
/// (So "0.60" and "0.6" compare equal, as the configuration reads them.)
nlohmann::json YamlToJson(const YAML::Node& node);

/// The differences between two JSON values, one line each, named by their key path below
/// `path`: "spec.speeds_mps: [2,3] in DIR, [2,3,4] now". `then`/`now` name the two sides.
std::vector<std::string> JsonDifferences(const nlohmann::json& then, const nlohmann::json& now,
                                         const std::string& path, const std::string& then_name,
                                         const std::string& now_name);

/// Reads DIR/campaign.json; null when absent. Throws InputError when it is not a manifest.
nlohmann::json ReadManifest(const std::string& dir);

/// The current UTC time as 2026-12-17T04:39:12Z.
std::string UtcNow();

/// This machine's host name.
std::string HostName();

}  // namespace arcnav
