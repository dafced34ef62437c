#include "arcnav/experiments/campaign.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <thread>
#include <type_traits>

#include "arcnav/common/check.h"
#include "arcnav/experiments/campaign_dir.h"

namespace arcnav {
namespace {

void CheckKeys(const YAML::Node& node, const std::string& path,
               const std::set<std::string>& known) {
  ARCNAV_THROW_UNLESS(node.IsMap(), path << ": expected a map");
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    if (known.count(key) == 0) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw InputError(path + "." + key + ": unknown key (known keys: " + list + ")");
    }
  }
}

template <typename T>
T ReadScalar(const YAML::Node& node, const std::string& path) {
  ARCNAV_THROW_UNLESS(node.IsScalar(), path << ": expected a single value");
  // yaml-cpp reads "-1" into an unsigned as a huge number: refuse the sign instead.
  if constexpr (std::is_unsigned_v<T>) {
    ARCNAV_THROW_UNLESS(node.Scalar().empty() || node.Scalar()[0] != '-',
                        path << ": '" << node.Scalar() << "' must not be negative");
  }
  try {
    return node.as<T>();
  } catch (const YAML::Exception&) {
    throw InputError(path + ": cannot read '" + node.Scalar() + "' as " +
                     (std::is_same_v<T, std::string> ? "text"
                      : std::is_integral_v<T>        ? "an integer"
                                                     : "a number"));
  }
}

template <typename T>
std::vector<T> ReadList(const YAML::Node& node, const std::string& path) {
  std::vector<T> out;
  if (node.IsScalar()) {
    out.push_back(ReadScalar<T>(node, path));
  } else {
    ARCNAV_THROW_UNLESS(node.IsSequence(), path << ": expected a list");
    for (std::size_t i = 0; i < node.size(); ++i) {
      out.push_back(ReadScalar<T>(node[i], path + "[" + std::to_string(i) + "]"));
    }
  }
  ARCNAV_THROW_UNLESS(!out.empty(), path << ": must not be empty");
  return out;
}

std::string FormatNumber(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

}  // namespace

CampaignSpec LoadCampaignSpec(const YAML::Node& node, const std::string& what) {
  CheckKeys(node, what,
            {"name", "planners", "scenes", "speeds_mps", "runs", "overrides", "sensing"});
  CampaignSpec spec;
  spec.source = node;
  spec.name = node["name"] ? ReadScalar<std::string>(node["name"], what + ".name") : "campaign";
  ARCNAV_THROW_UNLESS(node["planners"], what << ".planners: required");
  ARCNAV_THROW_UNLESS(node["scenes"], what << ".scenes: required");
  ARCNAV_THROW_UNLESS(node["speeds_mps"], what << ".speeds_mps: required");
  const auto planners = ReadList<std::string>(node["planners"], what + ".planners");
  const auto speeds = ReadList<double>(node["speeds_mps"], what + ".speeds_mps");
  for (double v : speeds) {
    ARCNAV_THROW_UNLESS(v > 0.0 && v <= 20.0, what << ".speeds_mps: " << v << " not in (0, 20]");
  }
  // The sensor stage (sim/sensing.h): ideal unless the spec lists others.
  std::vector<std::string> sensings{"ideal"};
  if (node["sensing"]) {
    sensings = ReadList<std::string>(node["sensing"], what + ".sensing");
    std::set<std::string> seen;
    for (const auto& m : sensings) {
      ARCNAV_THROW_UNLESS(m == "ideal" || m == "realistic",
                          what << ".sensing: '" << m << "' is not one of {ideal, realistic}");
      ARCNAV_THROW_UNLESS(seen.insert(m).second, what << ".sensing: '" << m << "' twice");
    }
  }
  int runs = 1;
  if (node["runs"]) runs = ReadScalar<int>(node["runs"], what + ".runs");
  ARCNAV_THROW_UNLESS(runs >= 1, what << ".runs: must be >= 1, got " << runs);
  const YAML::Node overrides = node["overrides"];
  if (overrides) {
    CheckKeys(overrides, what + ".overrides",
              {"forward_arc", "rappids", "florence", "trial", "sensing"});
  }
  const YAML::Node scenes = node["scenes"];
  ARCNAV_THROW_UNLESS(scenes.IsSequence() && scenes.size() > 0,
                      what << ".scenes: expected a non-empty list");
  std::set<std::string> ids;
  double expanded = 0.0;
  for (std::size_t s = 0; s < scenes.size(); ++s) {
    const std::string path = what + ".scenes[" + std::to_string(s) + "]";
    const YAML::Node sc = scenes[s];
    CheckKeys(sc, path, {"name", "densities_per_m2", "branches_per_trunk", "seeds", "pairs"});
    ARCNAV_THROW_UNLESS(sc["name"], path << ".name: required");
    const std::string scene = ReadScalar<std::string>(sc["name"], path + ".name");
    std::vector<double> densities{0.0};
    if (scene == "forest") {
      // Without densities a forest used to be flown with no trunks at all.
      ARCNAV_THROW_UNLESS(sc["densities_per_m2"],
                          path << ".densities_per_m2: required for a forest (the paper's: [0.05, "
                                  "0.075, 0.10]; a forest without trunks is the scene 'empty')");
      densities = ReadList<double>(sc["densities_per_m2"], path + ".densities_per_m2");
      for (double d : densities) {
        ARCNAV_THROW_UNLESS(d > 0.0 && std::isfinite(d),
                            path << ".densities_per_m2: " << d << " must be > 0");
      }
    } else {
      ARCNAV_THROW_UNLESS(
          !sc["densities_per_m2"],
          path << ".densities_per_m2: only a forest has densities (scene '" << scene << "')");
    }
    // Branches (thin obstacles) per trunk: a forest axis; absent, the configuration's value.
    std::vector<std::optional<double>> branch_counts{std::nullopt};
    if (sc["branches_per_trunk"]) {
      ARCNAV_THROW_UNLESS(scene == "forest", path << ".branches_per_trunk: only a forest has "
                                                     "branches (scene '"
                                                  << scene << "')");
      branch_counts.clear();
      for (double b : ReadList<double>(sc["branches_per_trunk"], path + ".branches_per_trunk")) {
        ARCNAV_THROW_UNLESS(b >= 0.0 && b <= 100.0,
                            path << ".branches_per_trunk: " << b << " not in [0, 100]");
        branch_counts.push_back(b);
      }
    }
    std::vector<std::uint64_t> seeds{1};
    if (sc["seeds"]) seeds = ReadList<std::uint64_t>(sc["seeds"], path + ".seeds");
    std::vector<int> pairs;
    if (!sc["pairs"]) {
      pairs = {0};
    } else if (sc["pairs"].IsScalar()) {
      const int n = ReadScalar<int>(sc["pairs"], path + ".pairs");
      ARCNAV_THROW_UNLESS(n >= 1 && n <= 100000,
                          path << ".pairs: a count must be in [1, 100000], got " << n);
      for (int i = 0; i < n; ++i) pairs.push_back(i);
    } else {
      pairs = ReadList<int>(sc["pairs"], path + ".pairs");
      for (int p : pairs) ARCNAV_THROW_UNLESS(p >= 0, path << ".pairs: " << p << " is negative");
    }
    expanded += static_cast<double>(densities.size()) * branch_counts.size() * speeds.size() *
                planners.size() * sensings.size() * seeds.size() * pairs.size() * runs;
    ARCNAV_THROW_UNLESS(expanded <= kMaxCampaignTrials,
                        what << ": expands to " << expanded << " trials or more, above the limit "
                             << kMaxCampaignTrials << " (split it into several campaigns)");
    for (double d : densities) {
      for (const std::optional<double>& branches : branch_counts) {
        for (double v : speeds) {
          for (const auto& planner : planners) {
            for (const std::string& sensing : sensings) {
              for (std::uint64_t seed : seeds) {
                for (int pair : pairs) {
                  for (int run = 0; run < runs; ++run) {
                    TrialSpec t;
                    t.request.planner = planner;
                    t.request.scene = scene;
                    t.request.density_per_m2 = d;
                    t.request.branches_per_trunk = branches;
                    t.request.speed_mps = v;
                    t.request.seed = seed;
                    t.request.sensing = sensing;
                    t.request.sources = {"the campaign's speeds_mps",
                                         "the campaign's densities_per_m2", "the campaign's seeds",
                                         "the campaign's sensing",
                                         "the campaign's branches_per_trunk"};
                    t.request.pair = pair;
                    t.request.run = run;
                    t.origin = path;
                    if (overrides && overrides[planner]) t.overrides = overrides[planner];
                    // scene[/dD][/bB]/vV/PLANNER[/SENSING]/sS/pP/rR: the segments of the axes a
                    // spec may leave out (branches, non-ideal sensing) only when present, so the
                    // ids of older specs are unchanged.
                    std::ostringstream id;
                    id << scene;
                    if (d > 0.0) id << "/d" << FormatNumber(d);
                    if (branches) id << "/b" << FormatNumber(*branches);
                    id << "/v" << FormatNumber(v) << "/" << planner;
                    if (sensing != "ideal") id << "/" << sensing;
                    id << "/s" << seed << "/p" << pair << "/r" << run;
                    t.trial_id = id.str();
                    ARCNAV_THROW_UNLESS(ids.insert(t.trial_id).second,
                                        what << ": duplicate trial " << t.trial_id);
                    spec.trials.push_back(std::move(t));
                  }
                }
              }
            }
          }
        }
      }
    }
  }
  return spec;
}

Shard ParseShard(const std::string& text) {
  Shard s;
  const auto slash = text.find('/');
  try {
    ARCNAV_THROW_UNLESS(slash != std::string::npos, "");
    std::size_t used = 0;
    s.index = std::stoi(text.substr(0, slash), &used);
    ARCNAV_THROW_UNLESS(used == slash, "");
    const std::string n = text.substr(slash + 1);
    s.count = std::stoi(n, &used);
    ARCNAV_THROW_UNLESS(used == n.size(), "");
  } catch (const std::exception&) {
    throw InputError("--shard '" + text + "': expected i/N with 0 <= i < N");
  }
  ARCNAV_THROW_UNLESS(s.count >= 1 && s.index >= 0 && s.index < s.count,
                      "--shard '" << text << "': expected i/N with 0 <= i < N");
  return s;
}

std::vector<nlohmann::json> ReadTrialsFile(const std::string& path, bool repair, bool* repaired) {
  if (repaired != nullptr) *repaired = false;
  std::vector<nlohmann::json> records;
  std::ifstream in(path, std::ios::binary);
  if (!in) return records;
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  std::size_t pos = 0;
  std::size_t good_end = 0;
  while (pos < text.size()) {
    const std::size_t nl = text.find('\n', pos);
    const bool complete = nl != std::string::npos;
    const std::string line = text.substr(pos, complete ? nl - pos : std::string::npos);
    nlohmann::json record = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
    const bool valid = complete && !record.is_discarded() && record.contains("trial_id");
    if (!valid) {
      const bool last = !complete || nl + 1 == text.size();
      ARCNAV_THROW_UNLESS(last, path << ": line " << records.size() + 1
                                     << " is not a trial record (not a campaign file?)");
      break;
    }
    records.push_back(std::move(record));
    pos = nl + 1;
    good_end = pos;
  }
  if (good_end < text.size()) {
    if (repaired != nullptr) *repaired = true;
    if (repair) std::filesystem::resize_file(path, good_end);
  }
  return records;
}

nlohmann::json MakeManifest(const CampaignSpec& spec, const CampaignRunOptions& options) {
  nlohmann::json m;
  m["format"] = "arcnav-campaign/1";
  m["name"] = spec.name;
  m["spec"] = YamlToJson(spec.source);
  YAML::Emitter out;
  out << spec.source;
  m["spec_yaml"] = std::string(out.c_str());  // what MergeShards expands again
  m["spec_file"] = options.spec_file;
  m["config"] = options.config;
  m["shard"] = std::to_string(options.shard.index) + "/" + std::to_string(options.shard.count);
  int in_shard = 0;
  for (std::size_t i = 0; i < spec.trials.size(); ++i) {
    in_shard += static_cast<int>(i % options.shard.count) == options.shard.index;
  }
  m["shard_trials"] = in_shard;
  m["campaign_trials"] = spec.trials.size();
  m["sessions"] = nlohmann::json::array();
  return m;
}

std::vector<std::string> ManifestDifferences(const nlohmann::json& then, const nlohmann::json& now,
                                             const std::string& then_name,
                                             const std::string& now_name) {
  std::vector<std::string> out;
  for (const char* key : {"spec", "config", "shard"}) {
    const nlohmann::json a = then.contains(key) ? then[key] : nlohmann::json();
    const nlohmann::json b = now.contains(key) ? now[key] : nlohmann::json();
    for (auto& line : JsonDifferences(a, b, key, then_name, now_name)) out.push_back(line);
  }
  return out;
}

namespace {

// Groups messages that repeat: "40 trials: MESSAGE (first: ID)".
std::string Grouped(const std::vector<std::pair<std::string, std::string>>& id_and_message,
                    std::size_t max_groups) {
  std::vector<std::string> order;
  std::map<std::string, std::pair<int, std::string>> groups;
  for (const auto& [id, message] : id_and_message) {
    auto [it, inserted] = groups.try_emplace(message, 0, id);
    if (inserted) order.push_back(message);
    ++it->second.first;
  }
  std::string out;
  for (std::size_t k = 0; k < order.size() && k < max_groups; ++k) {
    const auto& [n, first] = groups[order[k]];
    out += "\n  " + std::to_string(n) + (n == 1 ? " trial (" : " trials (first: ") + first +
           "): " + order[k];
  }
  if (order.size() > max_groups) {
    out += "\n  ... and " + std::to_string(order.size() - max_groups) + " other messages";
  }
  return out;
}

nlohmann::json ErrorRecord(const TrialSpec& t, const std::string& message, bool input,
                           const std::string& git_rev) {
  nlohmann::json r = nlohmann::json::object();
  r["outcome"] = "error";
  r["error"] = message;
  r["error_kind"] = input ? "input" : "internal";
  // The fields the report groups by, so that an error is counted where the trial belongs.
  r["planner"] = t.request.planner;
  r["scene"] = t.request.scene;
  r["density_per_m2"] = t.request.density_per_m2;
  r["speed_mps"] = t.request.speed_mps;
  r["seed"] = t.request.seed;
  r["pair"] = t.request.pair;
  r["run"] = t.request.run;
  r["sensing"] = t.request.sensing;
  r["branches_per_trunk"] = t.request.branches_per_trunk.value_or(0.0);
  r["git_rev"] = git_rev;
  return r;
}

}  // namespace

std::vector<std::string> ResolveShard(const CampaignSpec& spec, const Shard& shard,
                                      const TrialResolver& resolve) {
  std::vector<std::string> hashes;
  std::vector<std::pair<std::string, std::string>> bad;
  for (std::size_t i = 0; i < spec.trials.size(); ++i) {
    if (static_cast<int>(i % shard.count) != shard.index) continue;
    const TrialSpec& t = spec.trials[i];
    try {
      hashes.push_back(resolve(t));
    } catch (const InputError& e) {
      hashes.emplace_back();
      bad.emplace_back(t.trial_id + ", from " + t.origin, e.what());
    }
  }
  if (!bad.empty()) {
    throw InputError(std::to_string(bad.size()) + " of " + std::to_string(hashes.size()) +
                     " trials cannot run (nothing was run):" + Grouped(bad, 8));
  }
  return hashes;
}

CampaignSummary RunCampaign(const CampaignSpec& spec, const std::string& out_dir,
                            const TrialFunction& run_trial, const CampaignRunOptions& options) {
  ARCNAV_THROW_UNLESS(options.jobs >= 1 && options.jobs <= 1024,
                      "--jobs: must be in [1, 1024], got " << options.jobs);
  ARCNAV_THROW_UNLESS(options.shard.count >= 1 && options.shard.index >= 0 &&
                          options.shard.index < options.shard.count,
                      "shard " << options.shard.index << "/" << options.shard.count
                               << ": expected i/N with 0 <= i < N");
  std::filesystem::create_directories(out_dir);
  // Held until the end: a second writer stops here, before it reads or writes anything.
  const CampaignLock lock(out_dir);
  CampaignSummary summary;
  const std::string path = TrialsPath(out_dir);

  // The directory's manifest against this run's.
  nlohmann::json manifest = MakeManifest(spec, options);
  nlohmann::json existing_manifest = ReadManifest(out_dir);
  if (options.fresh) {
    summary.superseded_dir = MoveAside(out_dir);
    existing_manifest = nullptr;
  } else if (!existing_manifest.is_null()) {
    const auto diff =
        ManifestDifferences(existing_manifest, manifest, "when " + out_dir + " was started", "now");
    if (!diff.empty()) {
      std::string lines;
      for (const auto& d : diff) lines += "\n  " + d;
      throw InputError(out_dir +
                       " holds a campaign started with another spec, configuration "
                       "or shard; its results would not be this campaign's:" +
                       lines +
                       "\nRun with the spec and options it was started with, use another "
                       "--out, or add --fresh to start afresh (the old results are moved to " +
                       out_dir + "/superseded/, not deleted).");
    }
    manifest = existing_manifest;
  } else if (std::filesystem::exists(path)) {
    summary.notes.push_back(out_dir +
                            " had results but no campaign.json (made before arcnav kept one): "
                            "adopted, its records checked by their config_hash");
  }

  // This shard's trials, each resolved before anything runs.
  std::vector<const TrialSpec*> shard_trials;
  std::map<std::string, std::size_t> index_of;  // trial id -> position in shard_trials
  for (std::size_t i = 0; i < spec.trials.size(); ++i) {
    if (static_cast<int>(i % options.shard.count) != options.shard.index) continue;
    index_of[spec.trials[i].trial_id] = shard_trials.size();
    shard_trials.push_back(&spec.trials[i]);
  }
  summary.total = static_cast<int>(shard_trials.size());
  std::vector<std::string> expected_hash(shard_trials.size());
  if (options.resolve) expected_hash = ResolveShard(spec, options.shard, options.resolve);

  // The records found: finished ones are kept, error ones run again.
  const auto records = ReadTrialsFile(path, /*repair=*/true, &summary.repaired_torn_line);
  std::set<std::string> done_ids;
  std::vector<std::string> kept_lines, error_lines;
  std::vector<std::pair<std::string, std::string>> mismatched;
  int duplicates = 0, successes = 0;
  for (std::size_t line = 0; line < records.size(); ++line) {
    const nlohmann::json& r = records[line];
    const std::string id = r["trial_id"].is_string() ? r["trial_id"].get<std::string>() : "";
    const auto it = index_of.find(id);
    ARCNAV_THROW_UNLESS(it != index_of.end(),
                        path << ":" << line + 1 << ": trial '" << id
                             << "' is not a trial of this spec's shard " << options.shard.index
                             << "/" << options.shard.count
                             << " (use another --out, or --fresh to start afresh)");
    if (r.value("outcome", "") == "error") {
      error_lines.push_back(r.dump());
      continue;
    }
    kept_lines.push_back(r.dump());
    if (!done_ids.insert(id).second) {
      ++duplicates;
      continue;
    }
    if (r.value("outcome", "") == "success") ++successes;
    if (options.resolve) {
      const std::string& want = expected_hash[it->second];
      const std::string have = r.contains("config_hash") && r["config_hash"].is_string()
                                   ? r["config_hash"].get<std::string>()
                                   : "(none)";
      if (have != want) {
        mismatched.emplace_back(id, "config_hash " + have + " in the directory, " + want +
                                        " now (its git_rev " + r.value("git_rev", "?") + ", now " +
                                        options.git_rev + ")");
      }
    }
  }
  if (!mismatched.empty()) {
    std::string lines;
    for (std::size_t k = 0; k < mismatched.size() && k < 5; ++k) {
      lines += "\n  " + mismatched[k].first + ": " + mismatched[k].second;
    }
    throw InputError(
        std::to_string(mismatched.size()) + " finished trials in " + path +
        " were run with another resolved configuration than this binary gives them (the "
        "defaults or the code changed since):" +
        lines + (mismatched.size() > 5 ? "\n  ..." : "") +
        "\nResume with the binary that started them, or add --fresh to start afresh (the old "
        "results are moved to " +
        out_dir + "/superseded/).");
  }
  if (duplicates > 0) {
    summary.notes.push_back(std::to_string(duplicates) +
                            " finished trials have more than one record in " + path +
                            " (written by two processes before arcnav locked directories); "
                            "the report keeps the first");
  }
  if (!error_lines.empty()) {
    // Errors are not results: keep them in errors.jsonl (first, so that a kill in between
    // loses nothing), then rewrite trials.jsonl without them.
    std::string errors_text, kept_text;
    for (const auto& l : error_lines) errors_text += l + "\n";
    for (const auto& l : kept_lines) kept_text += l + "\n";
    AppendDurably(ErrorsPath(out_dir), errors_text);
    WriteFileAtomically(path, kept_text);
    std::set<std::string> rerun;
    for (const auto& l : error_lines) {
      const std::string id = nlohmann::json::parse(l)["trial_id"];
      if (done_ids.count(id) == 0) rerun.insert(id);
    }
    summary.rerun_errors = static_cast<int>(rerun.size());
  }
  if (!existing_manifest.is_null() && !manifest["sessions"].empty()) {
    const std::string before = manifest["sessions"].back().value("git_rev", "unknown");
    if (before != options.git_rev) {
      summary.notes.push_back("the directory was last run at git revision " + before +
                              ", this binary is at " + options.git_rev +
                              ": records from both are kept (the report counts them by git_rev)");
    }
  }
  manifest["sessions"].push_back({{"time", UtcNow()},
                                  {"host", HostName()},
                                  {"pid", static_cast<long long>(::getpid())},
                                  {"git_rev", options.git_rev},
                                  {"jobs", options.jobs},
                                  {"fresh", options.fresh}});
  WriteFileAtomically(ManifestPath(out_dir), manifest.dump(1) + "\n");

  std::vector<const TrialSpec*> todo;
  for (const TrialSpec* t : shard_trials) {
    if (done_ids.count(t->trial_id) != 0) {
      ++summary.skipped;
    } else {
      todo.push_back(t);
    }
  }

  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  ARCNAV_THROW_UNLESS(fd >= 0, path << ": cannot open for appending");
  std::mutex mutex;
  std::atomic<std::size_t> next{0};
  CampaignProgress progress;
  progress.done = summary.skipped;
  progress.total = summary.total;
  progress.successes = successes;
  const auto start = std::chrono::steady_clock::now();
  int ran_here = 0;
  std::string write_error;

  auto worker = [&]() {
    for (;;) {
      const std::size_t k = next.fetch_add(1);
      if (k >= todo.size()) return;
      const TrialSpec& t = *todo[k];
      nlohmann::json record;
      std::string error;
      try {
        record = run_trial(t);
      } catch (const InputError& e) {
        error = e.what();
        record = ErrorRecord(t, error, /*input=*/true, options.git_rev);
      } catch (const std::exception& e) {
        error = e.what();
        record = ErrorRecord(t, error, /*input=*/false, options.git_rev);
      }
      record["trial_id"] = t.trial_id;
      const std::string line = record.dump() + "\n";
      std::lock_guard<std::mutex> guard(mutex);
      // One write() of the whole line with O_APPEND: a kill leaves whole lines, or a torn
      // last line that the next run repairs.
      std::size_t written = 0;
      while (written < line.size()) {
        const ssize_t n = ::write(fd, line.data() + written, line.size() - written);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
          write_error = path + ": write failed (" + std::strerror(errno) + ")";
          next = todo.size();  // stop: a result that cannot be kept must not be flown
          return;
        }
        written += static_cast<std::size_t>(n);
      }
      ::fsync(fd);
      ++ran_here;
      ++summary.ran;
      if (!error.empty()) {
        ++summary.failed;
        summary.errors.push_back(t.trial_id + ": " + error);
      }
      ++progress.done;
      if (record.value("outcome", "") == "success") ++progress.successes;
      progress.elapsed_s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const int left = progress.total - progress.done;
      progress.remaining_s = ran_here > 0 ? progress.elapsed_s / ran_here * left : 0.0;
      if (options.on_progress) options.on_progress(progress);
    }
  };
  std::vector<std::thread> threads;
  const int jobs = std::min<int>(options.jobs, std::max<int>(1, static_cast<int>(todo.size())));
  for (int j = 0; j < jobs; ++j) threads.emplace_back(worker);
  for (auto& th : threads) th.join();
  ::close(fd);
  if (!write_error.empty()) throw std::runtime_error(write_error);
  return summary;
}

}  // namespace arcnav
