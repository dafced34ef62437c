#pragma once
// Parameter structs read from and written to YAML through one `Serialize` function per struct
// (Drake's name-value pattern), so a field list is written once:
//
//   struct Options {
//     double speed_mps = 3.0;  ///< forward speed v_x [m/s]
//     template <typename Archive> void Serialize(Archive* a) {
//       a->Visit("speed_mps", &speed_mps);
//     }
//     void Validate() const;  // throws InputError naming the field
//   };
//   Options o = LoadOptions<Options>(node, "forward_arc");
//
// Keys absent from the YAML keep their defaults; unknown keys, wrong types and values that fail
// `Validate()` throw `InputError` with the full key path ("forward_arc.library.omega_count").

#include <concepts>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>
#include <Eigen/Core>

#include "arcnav/common/check.h"

namespace arcnav {

template <typename T, typename Archive>
concept Serializable = requires(T t, Archive* a) {
  t.Serialize(a);
};

/// Maps an enum to the strings that name it in YAML.
template <typename E>
using EnumNames = std::vector<std::pair<E, std::string>>;

/// Reads a struct from a YAML map; every key must be consumed by a Visit.
class YamlReadArchive {
 public:
  /// False: a Serialize that writes a key only in some cases (yaml_archive.h's kWrites) still
  /// reads it always.
  static constexpr bool kWrites = false;

  YamlReadArchive(const YAML::Node& node, std::string path);

  template <typename T>
  void Visit(const std::string& key, T* value) {
    const std::optional<YAML::Node> child = Find(key);
    if (child) ReadValue(*child, KeyPath(key), value);
  }

  template <typename E>
  void VisitEnum(const std::string& key, E* value, const EnumNames<E>& names) {
    const std::optional<YAML::Node> child = Find(key);
    if (!child) return;
    const std::string text = ReadScalar<std::string>(*child, KeyPath(key));
    std::string allowed;
    for (const auto& [e, name] : names) {
      if (name == text) {
        *value = e;
        return;
      }
      allowed += (allowed.empty() ? "" : ", ") + name;
    }
    throw InputError(KeyPath(key) + ": '" + text + "' is not one of {" + allowed + "}");
  }

  /// Throws on keys no Visit consumed.
  void CheckAllKeysUsed() const;

  const std::string& path() const { return path_; }

 private:
  /// The value at key, or nullopt when absent or null (the default stands).
  std::optional<YAML::Node> Find(const std::string& key);
  std::string KeyPath(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }

  template <typename T>
  static T ReadScalar(const YAML::Node& node, const std::string& path) {
    if (!node.IsScalar()) throw InputError(path + ": expected a scalar value");
    try {
      return node.as<T>();
    } catch (const YAML::Exception&) {
      throw InputError(path + ": cannot read '" + node.Scalar() + "' as the expected type");
    }
  }

  static void ReadValue(const YAML::Node& node, const std::string& path, double* value);
  static void ReadValue(const YAML::Node& node, const std::string& path, int* value);
  static void ReadValue(const YAML::Node& node, const std::string& path, bool* value);
  static void ReadValue(const YAML::Node& node, const std::string& path, std::string* value);
  static void ReadValue(const YAML::Node& node, const std::string& path, std::uint64_t* value);
  static void ReadValue(const YAML::Node& node, const std::string& path,
                        std::vector<double>* value);
  static void ReadValue(const YAML::Node& node, const std::string& path, Eigen::Vector3d* value);

  template <typename T>
  requires Serializable<T, YamlReadArchive>
  static void ReadValue(const YAML::Node& node, const std::string& path, T* value) {
    YamlReadArchive child(node, path);
    value->Serialize(&child);
    child.CheckAllKeysUsed();
  }

  YAML::Node node_;
  std::string path_;
  std::set<std::string> used_;
};

/// Writes a struct as a YAML map through an emitter (no yaml-cpp node assignment, whose
/// write-through semantics alias nodes that share a handle).
class YamlWriteArchive {
 public:
  /// True: a Serialize may leave out a key that holds the value reproducing the behaviour from
  /// before the key existed (so an old configuration's hash is kept); readers accept it always.
  static constexpr bool kWrites = true;

  explicit YamlWriteArchive(YAML::Emitter* out) : out_(out) {}

  template <typename T>
  void Visit(const std::string& key, T* value) {
    *out_ << YAML::Key << key << YAML::Value;
    Write(*value);
  }
  template <typename E>
  void VisitEnum(const std::string& key, E* value, const EnumNames<E>& names) {
    for (const auto& [e, name] : names) {
      if (e == *value) *out_ << YAML::Key << key << YAML::Value << name;
    }
  }

  template <typename T>
  void Write(const T& value) {
    if constexpr (Serializable<T, YamlWriteArchive>) {
      *out_ << YAML::BeginMap;
      const_cast<T&>(value).Serialize(this);
      *out_ << YAML::EndMap;
    } else if constexpr (std::is_same_v<T, Eigen::Vector3d>) {
      *out_ << YAML::Flow << YAML::BeginSeq << value[0] << value[1] << value[2] << YAML::EndSeq;
    } else if constexpr (std::is_same_v<T, std::vector<double>>) {
      *out_ << YAML::Flow << YAML::BeginSeq;
      for (double x : value) *out_ << x;
      *out_ << YAML::EndSeq;
    } else {
      *out_ << value;
    }
  }

 private:
  YAML::Emitter* out_;
};

/// Reads `T` from `node` (a map, or null for all defaults), then validates it with the key
/// path the user wrote: `T::Validate(path)` (or `T::Validate()` for a struct that names its
/// own keys), so an error names "camera.rate_hz", not the struct's default prefix.
template <typename T>
T LoadOptions(const YAML::Node& node, const std::string& path) {
  T value{};
  YamlReadArchive archive(node, path);
  value.Serialize(&archive);
  archive.CheckAllKeysUsed();
  if constexpr (requires { value.Validate(path); }) {
    value.Validate(path);
  } else {
    value.Validate();
  }
  return value;
}

/// `T` as a YAML map (the resolved configuration, for results and hashes).
template <typename T>
YAML::Node SaveOptions(const T& value) {
  YAML::Emitter out;
  out.SetDoublePrecision(17);
  YamlWriteArchive archive(&out);
  archive.Write(value);
  return YAML::Load(out.c_str());
}

/// Parses a YAML file; a missing file or a syntax error throws InputError naming the file and
/// line.
YAML::Node LoadYamlFile(const std::string& filename);

/// Parses YAML text; errors name `what` and the line.
YAML::Node ParseYaml(const std::string& text, const std::string& what);

/// Applies "a.b.c=value" to `root` (the value is parsed as YAML, so numbers, lists
/// "[1, 2]" and strings all work). Throws on a malformed assignment.
void ApplyOverride(YAML::Node* root, const std::string& assignment);

/// A double as YAML text that reads back to the same value (17 significant digits), for
/// building "--set"-style assignments.
std::string ExactNumber(double value);

/// Checks a configuration document (null, or a map of sections): every section's name is one
/// of `known` and its value a map (or null). Throws InputError naming the section ("what: key:
/// unknown configuration section (known: ...)"); `what` names the document ("" for none).
void CheckSections(const YAML::Node& document, const std::set<std::string>& known,
                   const std::string& what = "");

/// The child `key` of a configuration document (a map of sections), or a fresh null node when
/// the document is null, not a map, or has no such section.
YAML::Node SectionOf(const YAML::Node& document, const std::string& key);

/// The node at the dotted `key` ("library.speed_mps") of `section`, or nullopt when a part is
/// missing, null, or not a map.
std::optional<YAML::Node> FindDottedKey(const YAML::Node& section, const std::string& key);

/// The scalar at the dotted `key` of `section` read as T, or nullopt when it is absent or does
/// not read as a T (left for LoadOptions to report).
template <typename T>
std::optional<T> ReadDottedKey(const YAML::Node& section, const std::string& key) {
  const std::optional<YAML::Node> node = FindDottedKey(section, key);
  if (!node || !node->IsScalar()) return std::nullopt;
  try {
    return node->as<T>();
  } catch (const YAML::Exception&) {
    return std::nullopt;
  }
}

/// A copy of `section` (a map, or null) with the dotted `key` set to `value`, a value that
/// belongs to the flight and comes from `source` (a flag such as "--speed", a campaign key).
/// One quantity has one source: when the section already sets the key to a different value,
/// that is an InputError naming both ("forward_arc.library.speed_mps (5) conflicts with
/// --speed (3)"); an equal value is accepted. `path` is the section's own key path.
YAML::Node WithFlagValue(const YAML::Node& section, const std::string& path, const std::string& key,
                         double value, const std::string& source);
YAML::Node WithFlagValue(const YAML::Node& section, const std::string& path, const std::string& key,
                         std::uint64_t value, const std::string& source);
/// The same for a text value (e.g. --sensing writing sensing.mode).
YAML::Node WithFlagValue(const YAML::Node& section, const std::string& path, const std::string& key,
                         const std::string& value, const std::string& source);

/// Stable text of a node (sorted keys) and its 64-bit FNV-1a hash as 16 hex digits, for
/// `config_hash` in results.
std::string CanonicalYaml(const YAML::Node& node);
std::string HashHex(const std::string& text);

// ---- Validation helpers: each throws InputError naming `name`, the value and the range. ----
void CheckFinite(const std::string& name, double value);
void CheckPositive(const std::string& name, double value);
void CheckNonNegative(const std::string& name, double value);
void CheckInRange(const std::string& name, double value, double lo, double hi);
void CheckOddPositive(const std::string& name, int value);
void CheckAtLeast(const std::string& name, int value, int minimum);

}  // namespace arcnav
