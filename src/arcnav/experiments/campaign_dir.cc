#include "arcnav/experiments/campaign_dir.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "arcnav/common/check.h"

namespace arcnav {
namespace fs = std::filesystem;
namespace {

std::string LockPath(const std::string& dir) { return (fs::path(dir) / "campaign.lock").string(); }

void WriteAll(int fd, const std::string& text, const std::string& path) {
  std::size_t written = 0;
  while (written < text.size()) {
    const ssize_t n = ::write(fd, text.data() + written, text.size() - written);
    if (n < 0 && errno == EINTR) continue;
    ARCNAV_THROW_UNLESS(n > 0, path << ": write failed (" << std::strerror(errno) << ")");
    written += static_cast<std::size_t>(n);
  }
}

void SyncDirectory(const fs::path& dir) {
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

std::string Compact(const nlohmann::json& j) {
  if (j.is_null()) return "(absent)";
  std::string s = j.dump();
  if (s.size() > 120) s = s.substr(0, 117) + "...";
  return s;
}

}  // namespace

CampaignLock::CampaignLock(const std::string& dir, Mode mode) {
  const std::string path = LockPath(dir);
  // O_CLOEXEC: a child (git, python) must not inherit, and so extend, the lock.
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  ARCNAV_THROW_UNLESS(fd_ >= 0,
                      path << ": cannot open the lock file (" << std::strerror(errno) << ")");
  const int op = (mode == Mode::kExclusive ? LOCK_EX : LOCK_SH) | LOCK_NB;
  if (::flock(fd_, op) != 0) {
    const int err = errno;
    std::string holder;
    {
      std::ifstream in(path);
      std::getline(in, holder);
    }
    ::close(fd_);
    fd_ = -1;
    ARCNAV_THROW_UNLESS(err != EWOULDBLOCK,
                        dir << " is being written by another arcnav campaign ("
                            << (holder.empty() ? "holder unknown" : holder)
                            << "): one process writes a campaign directory at a time; wait for "
                               "it to finish, or give this run its own --out (shards: one "
                               "directory each)");
    throw InputError(path + ": cannot lock (" + std::strerror(err) + ")");
  }
  if (mode == Mode::kExclusive) {
    std::ostringstream who;
    who << "pid " << ::getpid() << " on " << HostName() << " since " << UtcNow() << "\n";
    if (::ftruncate(fd_, 0) == 0) WriteAll(fd_, who.str(), path);
  }
}

CampaignLock::~CampaignLock() {
  if (fd_ >= 0) ::close(fd_);  // closing the last descriptor releases the flock
}

std::string TrialsPath(const std::string& dir) { return (fs::path(dir) / "trials.jsonl").string(); }
std::string ManifestPath(const std::string& dir) {
  return (fs::path(dir) / "campaign.json").string();
}
std::string ErrorsPath(const std::string& dir) { return (fs::path(dir) / "errors.jsonl").string(); }

void WriteFileAtomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  ARCNAV_THROW_UNLESS(fd >= 0, tmp << ": cannot write (" << std::strerror(errno) << ")");
  WriteAll(fd, text, tmp);
  ::fsync(fd);
  ::close(fd);
  fs::rename(tmp, path);
  SyncDirectory(fs::path(path).parent_path());
}

void AppendDurably(const std::string& path, const std::string& text) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  ARCNAV_THROW_UNLESS(fd >= 0,
                      path << ": cannot open for appending (" << std::strerror(errno) << ")");
  WriteAll(fd, text, path);
  ::fsync(fd);
  ::close(fd);
}

std::string MoveAside(const std::string& dir) {
  std::vector<fs::path> present;
  for (const std::string& p : {TrialsPath(dir), ErrorsPath(dir), ManifestPath(dir)}) {
    if (fs::exists(p)) present.emplace_back(p);
  }
  if (present.empty()) return "";
  std::string stamp = UtcNow();
  for (char& c : stamp) {
    if (c == ':') c = '-';
  }
  fs::path target = fs::path(dir) / "superseded" / stamp;
  for (int k = 1; fs::exists(target); ++k) {
    target = fs::path(dir) / "superseded" / (stamp + "-" + std::to_string(k));
  }
  fs::create_directories(target);
  for (const fs::path& p : present) fs::rename(p, target / p.filename());
  SyncDirectory(dir);
  return target.string();
}

nlohmann::json YamlToJson(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return nullptr;
  if (node.IsSequence()) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& item : node) a.push_back(YamlToJson(item));
    return a;
  }
  if (node.IsMap()) {
    nlohmann::json o = nlohmann::json::object();
    for (const auto& kv : node) o[kv.first.as<std::string>()] = YamlToJson(kv.second);
    return o;
  }
  const std::string text = node.Scalar();
  if (node.Tag() == "!") return text;  // quoted: a string whatever it reads as
  if (text == "true" || text == "false") return text == "true";
  if (text == "~" || text == "null") return nullptr;
  if (!text.empty()) {
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (end == text.c_str() + text.size() && std::isfinite(v)) {
      // Integers stay integers (seeds are 64-bit; a double would round them).
      if (text.find_first_of(".eE") == std::string::npos) {
        try {
          return text[0] == '-' ? nlohmann::json(std::stoll(text))
                                : nlohmann::json(std::stoull(text));
        } catch (const std::exception&) {
        }
      }
      return v;
    }
  }
  return text;
}

std::vector<std::string> JsonDifferences(const nlohmann::json& then, const nlohmann::json& now,
                                         const std::string& path, const std::string& then_name,
                                         const std::string& now_name) {
  std::vector<std::string> out;
  const bool numbers = then.is_number() && now.is_number();
  if (numbers ? then.get<double>() == now.get<double>() : then == now) return out;
  // An absent section against a present one: name the keys inside it.
  if ((then.is_object() && now.is_null()) || (then.is_null() && now.is_object())) {
    return JsonDifferences(then.is_null() ? nlohmann::json::object() : then,
                           now.is_null() ? nlohmann::json::object() : now, path, then_name,
                           now_name);
  }
  if (then.is_object() && now.is_object()) {
    std::set<std::string> keys;
    for (const auto& [k, v] : then.items()) keys.insert(k);
    for (const auto& [k, v] : now.items()) keys.insert(k);
    for (const auto& k : keys) {
      const nlohmann::json a = then.contains(k) ? then[k] : nlohmann::json();
      const nlohmann::json b = now.contains(k) ? now[k] : nlohmann::json();
      for (auto& line : JsonDifferences(a, b, path + "." + k, then_name, now_name)) {
        out.push_back(std::move(line));
      }
    }
    return out;
  }
  out.push_back(path + ": " + Compact(then) + " " + then_name + ", " + Compact(now) + " " +
                now_name);
  return out;
}

nlohmann::json ReadManifest(const std::string& dir) {
  const std::string path = ManifestPath(dir);
  if (!fs::exists(path)) return nullptr;
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  nlohmann::json m = nlohmann::json::parse(text.str(), nullptr, /*allow_exceptions=*/false);
  ARCNAV_THROW_UNLESS(!m.is_discarded() && m.is_object() && m.contains("format") &&
                          m.contains("spec") && m.contains("config") && m.contains("shard"),
                      path << ": not an arcnav campaign manifest");
  return m;
}

std::string UtcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string HostName() {
  char buf[256] = {0};
  if (::gethostname(buf, sizeof(buf) - 1) != 0) return "unknown";
  return buf;
}

}  // namespace arcnav
