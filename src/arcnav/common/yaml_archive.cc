#include "arcnav/common/yaml_archive.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <type_traits>

namespace arcnav {
namespace {

std::string FormatValue(double value) {
  std::ostringstream s;
  s << value;
  return s.str();
}

void EmitCanonical(const YAML::Node& node, YAML::Emitter* out) {
  switch (node.Type()) {
    case YAML::NodeType::Map: {
      // Sort indices, never the nodes: assigning a YAML::Node writes through to the node it
      // refers to, so std::sort on nodes would scramble the document.
      std::vector<std::string> keys;
      std::vector<YAML::Node> values;
      for (const auto& kv : node) {
        keys.push_back(kv.first.as<std::string>());
        values.push_back(kv.second);
      }
      std::vector<std::size_t> order(keys.size());
      for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
      std::sort(order.begin(), order.end(),
                [&](std::size_t a, std::size_t b) { return keys[a] < keys[b]; });
      *out << YAML::BeginMap;
      for (std::size_t i : order) {
        *out << YAML::Key << keys[i] << YAML::Value;
        EmitCanonical(values[i], out);
      }
      *out << YAML::EndMap;
      break;
    }
    case YAML::NodeType::Sequence:
      *out << YAML::Flow << YAML::BeginSeq;
      for (const auto& v : node) EmitCanonical(v, out);
      *out << YAML::EndSeq;
      break;
    case YAML::NodeType::Scalar:
      *out << node.Scalar();
      break;
    default:
      *out << YAML::Null;
  }
}

}  // namespace

YamlReadArchive::YamlReadArchive(const YAML::Node& node, std::string path)
    : node_(node), path_(std::move(path)) {
  if (node_.IsDefined() && !node_.IsNull() && !node_.IsMap()) {
    throw InputError((path_.empty() ? std::string("configuration") : path_) +
                     ": expected a map of key: value");
  }
}

std::optional<YAML::Node> YamlReadArchive::Find(const std::string& key) {
  used_.insert(key);
  if (!node_.IsDefined() || !node_.IsMap()) return std::nullopt;
  const YAML::Node& map = node_;
  const YAML::Node child = map[key];
  if (!child.IsDefined() || child.IsNull()) return std::nullopt;
  return child;
}

void YamlReadArchive::CheckAllKeysUsed() const {
  if (!node_.IsDefined() || !node_.IsMap()) return;
  for (const auto& kv : node_) {
    const std::string key = kv.first.as<std::string>();
    if (used_.count(key) == 0) {
      std::string known;
      for (const auto& k : used_) known += (known.empty() ? "" : ", ") + k;
      throw InputError(KeyPath(key) + ": unknown key (known keys: " + known + ")");
    }
  }
}

void YamlReadArchive::ReadValue(const YAML::Node& node, const std::string& path, double* value) {
  const std::string text = node.IsScalar() ? node.Scalar() : "";
  if (text == "nan" || text == "NaN" || text == ".nan" || text == ".NaN") {
    throw InputError(path + ": NaN is not allowed");
  }
  *value = ReadScalar<double>(node, path);
  if (std::isnan(*value)) throw InputError(path + ": NaN is not allowed");
}
void YamlReadArchive::ReadValue(const YAML::Node& node, const std::string& path, int* value) {
  *value = ReadScalar<int>(node, path);
}
void YamlReadArchive::ReadValue(const YAML::Node& node, const std::string& path, bool* value) {
  *value = ReadScalar<bool>(node, path);
}
void YamlReadArchive::ReadValue(const YAML::Node& node, const std::string& path,
                                std::string* value) {
  *value = ReadScalar<std::string>(node, path);
}
void YamlReadArchive::ReadValue(const YAML::Node& node, const std::string& path,
                                std::uint64_t* value) {
  *value = ReadScalar<std::uint64_t>(node, path);
}
void YamlReadArchive::ReadValue(const YAML::Node& node, const std::string& path,
                                std::vector<double>* value) {
  if (!node.IsSequence()) throw InputError(path + ": expected a list of numbers");
  value->clear();
  for (std::size_t i = 0; i < node.size(); ++i) {
    double x = 0.0;
    ReadValue(node[i], path + "[" + std::to_string(i) + "]", &x);
    value->push_back(x);
  }
}
void YamlReadArchive::ReadValue(const YAML::Node& node, const std::string& path,
                                Eigen::Vector3d* value) {
  std::vector<double> v;
  ReadValue(node, path, &v);
  if (v.size() != 3)
    throw InputError(path + ": expected 3 numbers, got " + std::to_string(v.size()));
  *value = Eigen::Vector3d(v[0], v[1], v[2]);
}

YAML::Node LoadYamlFile(const std::string& filename) {
  std::ifstream in(filename);
  if (!in) throw InputError(filename + ": cannot open the file");
  std::stringstream text;
  text << in.rdbuf();
  return ParseYaml(text.str(), filename);
}

YAML::Node ParseYaml(const std::string& text, const std::string& what) {
  try {
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw InputError(what + ":" + std::to_string(e.mark.line + 1) + ": malformed YAML (" + e.msg +
                     ")");
  }
}

void ApplyOverride(YAML::Node* root, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw InputError("--set '" + assignment + "': expected key=value (key may be dotted: a.b=1)");
  }
  const std::string key = assignment.substr(0, eq);
  const YAML::Node value = ParseYaml(assignment.substr(eq + 1), "--set " + key);
  std::vector<std::string> parts;
  std::stringstream ss(key);
  for (std::string part; std::getline(ss, part, '.');) {
    if (part.empty()) throw InputError("--set '" + assignment + "': empty key component");
    parts.push_back(part);
  }
  if (!root->IsDefined() || root->IsNull()) *root = YAML::Node(YAML::NodeType::Map);
  ARCNAV_THROW_UNLESS(root->IsMap(),
                      "--set '" << assignment << "': the configuration is not a map of sections");
  // yaml-cpp nodes are handles: walk down, creating maps as needed, then assign.
  std::vector<YAML::Node> chain{*root};
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node next = chain.back()[parts[i]];
    if (!next.IsDefined() || next.IsNull()) {
      chain.back()[parts[i]] = YAML::Node(YAML::NodeType::Map);
      next = chain.back()[parts[i]];
    } else if (!next.IsMap()) {
      throw InputError("--set '" + assignment + "': '" + parts[i] + "' is not a map");
    }
    chain.push_back(next);
  }
  chain.back()[parts.back()] = value;
}

void CheckSections(const YAML::Node& document, const std::set<std::string>& known,
                   const std::string& what) {
  const std::string prefix = what.empty() ? "" : what + ": ";
  if (!document.IsDefined() || document.IsNull()) return;
  ARCNAV_THROW_UNLESS(document.IsMap(), (what.empty() ? "configuration" : what)
                                            << ": expected a map of sections");
  for (const auto& kv : document) {
    const std::string key = kv.first.as<std::string>();
    if (known.count(key) == 0) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw InputError(prefix + key + ": unknown configuration section (known: " + list + ")");
    }
    const YAML::Node& value = kv.second;
    ARCNAV_THROW_UNLESS(value.IsNull() || value.IsMap(),
                        prefix << key << ": expected a map of key: value, got "
                               << (value.IsScalar() ? "'" + value.Scalar() + "'" : "a list"));
  }
}

YAML::Node SectionOf(const YAML::Node& document, const std::string& key) {
  if (!document.IsDefined() || document.IsNull() || !document.IsMap()) return YAML::Node();
  const YAML::Node& doc = document;
  const YAML::Node child = doc[key];
  // A missing key gives an invalid node that cannot be assigned to: return a fresh null.
  if (!child.IsDefined()) return YAML::Node();
  return child;
}

std::optional<YAML::Node> FindDottedKey(const YAML::Node& section, const std::string& key) {
  YAML::Node node = section;
  std::size_t start = 0;
  for (;;) {
    const std::size_t dot = key.find('.', start);
    const std::string part = key.substr(start, dot == std::string::npos ? dot : dot - start);
    if (!node.IsDefined() || !node.IsMap()) return std::nullopt;
    const YAML::Node child = static_cast<const YAML::Node&>(node)[part];
    if (!child.IsDefined() || child.IsNull()) return std::nullopt;
    if (dot == std::string::npos) return child;
    node.reset(child);
    start = dot + 1;
  }
}

namespace {

template <typename T>
YAML::Node WithFlagValueImpl(const YAML::Node& section, const std::string& path,
                             const std::string& key, T value, const std::string& text,
                             const std::string& source) {
  const auto full = [&](const std::string& k) { return path.empty() ? k : path + "." + k; };
  const auto describe = [](const YAML::Node& n) {
    return n.IsScalar() ? "'" + n.Scalar() + "'" : std::string(n.IsSequence() ? "a list" : "?");
  };
  ARCNAV_THROW_UNLESS(!section.IsDefined() || section.IsNull() || section.IsMap(),
                      (path.empty() ? "configuration" : path)
                          << ": expected a map of key: value, got " << describe(section));
  // Every map on the way to the key must be a map (or absent).
  for (std::size_t dot = key.find('.'); dot != std::string::npos; dot = key.find('.', dot + 1)) {
    const auto part = FindDottedKey(section, key.substr(0, dot));
    ARCNAV_THROW_UNLESS(!part || part->IsMap(), full(key.substr(0, dot))
                                                    << ": expected a map of key: value, got "
                                                    << describe(*part));
  }
  if (const auto set = FindDottedKey(section, key)) {
    constexpr const char* kind = std::is_same_v<T, std::string> ? "a value" : "a number";
    ARCNAV_THROW_UNLESS(set->IsScalar(),
                        full(key) << ": expected " << kind << ", got " << describe(*set));
    T given{};
    try {
      given = set->as<T>();
    } catch (const YAML::Exception&) {
      throw InputError(full(key) + ": cannot read '" + set->Scalar() + "' as " + kind);
    }
    std::ostringstream shown;
    shown << value;
    ARCNAV_THROW_UNLESS(given == value, full(key) << " (" << set->Scalar() << ") conflicts with "
                                                  << source << " (" << shown.str()
                                                  << "): give it once, with " << source);
  }
  YAML::Node copy = section.IsDefined() && !section.IsNull() ? YAML::Clone(section)
                                                             : YAML::Node(YAML::NodeType::Map);
  ApplyOverride(&copy, key + "=" + text);
  return copy;
}

}  // namespace

YAML::Node WithFlagValue(const YAML::Node& section, const std::string& path, const std::string& key,
                         double value, const std::string& source) {
  return WithFlagValueImpl(section, path, key, value, ExactNumber(value), source);
}

YAML::Node WithFlagValue(const YAML::Node& section, const std::string& path, const std::string& key,
                         std::uint64_t value, const std::string& source) {
  return WithFlagValueImpl(section, path, key, value, std::to_string(value), source);
}

YAML::Node WithFlagValue(const YAML::Node& section, const std::string& path, const std::string& key,
                         const std::string& value, const std::string& source) {
  return WithFlagValueImpl(section, path, key, value, value, source);
}

std::string ExactNumber(double value) {
  std::ostringstream s;
  s.precision(17);
  s << value;
  return s.str();
}

std::string CanonicalYaml(const YAML::Node& node) {
  YAML::Emitter out;
  EmitCanonical(node, &out);
  return out.c_str();
}

std::string HashHex(const std::string& text) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

void CheckFinite(const std::string& name, double value) {
  if (!std::isfinite(value)) throw InputError(name + ": must be finite, got " + FormatValue(value));
}
void CheckPositive(const std::string& name, double value) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw InputError(name + ": must be > 0, got " + FormatValue(value));
  }
}
void CheckNonNegative(const std::string& name, double value) {
  if (!(value >= 0.0) || !std::isfinite(value)) {
    throw InputError(name + ": must be >= 0, got " + FormatValue(value));
  }
}
void CheckInRange(const std::string& name, double value, double lo, double hi) {
  if (!(value >= lo && value <= hi)) {
    throw InputError(name + ": must be in [" + FormatValue(lo) + ", " + FormatValue(hi) +
                     "], got " + FormatValue(value));
  }
}
void CheckOddPositive(const std::string& name, int value) {
  if (value <= 0 || value % 2 == 0) {
    throw InputError(name + ": must be a positive odd count, got " + std::to_string(value));
  }
}
void CheckAtLeast(const std::string& name, int value, int minimum) {
  if (value < minimum) {
    throw InputError(name + ": must be >= " + std::to_string(minimum) + ", got " +
                     std::to_string(value));
  }
}

}  // namespace arcnav
