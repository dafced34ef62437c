#include "arcnav/experiments/campaign.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "arcnav/common/check.h"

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
std::vector<T> ReadList(const YAML::Node& node, const std::string& path) {
  std::vector<T> out;
  try {
    if (node.IsScalar()) {
      out.push_back(node.as<T>());
    } else {
      ARCNAV_THROW_UNLESS(node.IsSequence(), path << ": expected a list");
      for (const auto& item : node) out.push_back(item.as<T>());
    }
  } catch (const YAML::Exception&) {
    throw InputError(path + ": cannot read the list's values");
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
  CheckKeys(node, what, {"name", "planners", "scenes", "speeds_mps", "runs", "overrides"});
  CampaignSpec spec;
  spec.source = node;
  spec.name = node["name"] ? node["name"].as<std::string>() : "campaign";
  ARCNAV_THROW_UNLESS(node["planners"], what << ".planners: required");
  ARCNAV_THROW_UNLESS(node["scenes"], what << ".scenes: required");
  ARCNAV_THROW_UNLESS(node["speeds_mps"], what << ".speeds_mps: required");
  const auto planners = ReadList<std::string>(node["planners"], what + ".planners");
  const auto speeds = ReadList<double>(node["speeds_mps"], what + ".speeds_mps");
  for (double v : speeds) {
    ARCNAV_THROW_UNLESS(v > 0.0 && v <= 20.0, what << ".speeds_mps: " << v << " not in (0, 20]");
  }
  int runs = 1;
  if (node["runs"]) runs = node["runs"].as<int>();
  ARCNAV_THROW_UNLESS(runs >= 1, what << ".runs: must be >= 1, got " << runs);
  const YAML::Node overrides = node["overrides"];
  if (overrides) {
    CheckKeys(overrides, what + ".overrides", {"forward_arc", "rappids", "florence", "trial"});
  }
  const YAML::Node scenes = node["scenes"];
  ARCNAV_THROW_UNLESS(scenes.IsSequence() && scenes.size() > 0,
                      what << ".scenes: expected a non-empty list");
  std::set<std::string> ids;
  for (std::size_t s = 0; s < scenes.size(); ++s) {
    const std::string path = what + ".scenes[" + std::to_string(s) + "]";
    const YAML::Node sc = scenes[s];
    CheckKeys(sc, path, {"name", "densities_per_m2", "seeds", "pairs"});
    ARCNAV_THROW_UNLESS(sc["name"], path << ".name: required");
    const std::string scene = sc["name"].as<std::string>();
    std::vector<double> densities{0.0};
    if (sc["densities_per_m2"])
      densities = ReadList<double>(sc["densities_per_m2"], path + ".densities_per_m2");
    std::vector<std::uint64_t> seeds{1};
    if (sc["seeds"]) seeds = ReadList<std::uint64_t>(sc["seeds"], path + ".seeds");
    std::vector<int> pairs;
    if (!sc["pairs"]) {
      pairs = {0};
    } else if (sc["pairs"].IsScalar()) {
      const int n = sc["pairs"].as<int>();
      ARCNAV_THROW_UNLESS(n >= 1, path << ".pairs: a count must be >= 1");
      for (int i = 0; i < n; ++i) pairs.push_back(i);
    } else {
      pairs = ReadList<int>(sc["pairs"], path + ".pairs");
    }
    for (double d : densities) {
      for (double v : speeds) {
        for (const auto& planner : planners) {
          for (std::uint64_t seed : seeds) {
            for (int pair : pairs) {
              for (int run = 0; run < runs; ++run) {
                TrialSpec t;
                t.planner = planner;
                t.scene = scene;
                t.density_per_m2 = d;
                t.speed_mps = v;
                t.seed = seed;
                t.pair = pair;
                t.run = run;
                if (overrides && overrides[planner]) t.overrides = overrides[planner];
                std::ostringstream id;
                id << scene;
                if (d > 0.0) id << "/d" << FormatNumber(d);
                id << "/v" << FormatNumber(v) << "/" << planner << "/s" << seed << "/p" << pair
                   << "/r" << run;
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

CampaignSummary RunCampaign(const CampaignSpec& spec, const std::string& out_dir,
                            const TrialFunction& run_trial, const CampaignRunOptions& options) {
  ARCNAV_THROW_UNLESS(options.jobs >= 1, "--jobs: must be >= 1, got " << options.jobs);
  std::filesystem::create_directories(out_dir);
  const std::string path = out_dir + "/trials.jsonl";
  CampaignSummary summary;
  const auto existing = ReadTrialsFile(path, /*repair=*/true, &summary.repaired_torn_line);
  std::set<std::string> done_ids;
  int successes = 0;
  for (const auto& r : existing) {
    done_ids.insert(r["trial_id"].get<std::string>());
  }

  std::vector<const TrialSpec*> todo;
  int total = 0;
  for (std::size_t i = 0; i < spec.trials.size(); ++i) {
    if (static_cast<int>(i % options.shard.count) != options.shard.index) continue;
    ++total;
    if (done_ids.count(spec.trials[i].trial_id) != 0) {
      ++summary.skipped;
      continue;
    }
    todo.push_back(&spec.trials[i]);
  }
  for (const auto& r : existing) {
    if (r.value("outcome", "") == "success") ++successes;
  }

  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  ARCNAV_THROW_UNLESS(fd >= 0, path << ": cannot open for appending");
  std::mutex mutex;
  std::atomic<std::size_t> next{0};
  CampaignProgress progress;
  progress.done = summary.skipped;
  progress.total = total;
  progress.successes = successes;
  const auto start = std::chrono::steady_clock::now();
  int ran_here = 0;

  auto worker = [&]() {
    for (;;) {
      const std::size_t k = next.fetch_add(1);
      if (k >= todo.size()) return;
      const TrialSpec& t = *todo[k];
      nlohmann::json record;
      bool failed = false;
      try {
        record = run_trial(t);
      } catch (const std::exception& e) {
        record = nlohmann::json::object();
        record["outcome"] = "error";
        record["error"] = e.what();
        failed = true;
      }
      record["trial_id"] = t.trial_id;
      const std::string line = record.dump() + "\n";
      std::lock_guard<std::mutex> lock(mutex);
      // One write() of the whole line with O_APPEND: a kill leaves whole lines, or a torn
      // last line that the next run repairs.
      std::size_t written = 0;
      while (written < line.size()) {
        const ssize_t n = ::write(fd, line.data() + written, line.size() - written);
        if (n <= 0) break;
        written += static_cast<std::size_t>(n);
      }
      ::fsync(fd);
      ++ran_here;
      ++summary.ran;
      if (failed) ++summary.failed;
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
  return summary;
}

}  // namespace arcnav
