#include "arcnav/common/yaml_archive.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace arcnav {
namespace {

using ::testing::HasSubstr;

enum class Policy { kFree, kUnknown };

struct Inner {
  int count = 15;
  template <typename A>
  void Serialize(A* a) {
    a->Visit("count", &count);
  }
};

struct Outer {
  double speed_mps = 3.0;
  Eigen::Vector3d offset_m{0, 0, 0.1};
  std::vector<double> vz_mps{0.0};
  Policy policy = Policy::kFree;
  Inner inner;
  template <typename A>
  void Serialize(A* a) {
    a->Visit("speed_mps", &speed_mps);
    a->Visit("offset_m", &offset_m);
    a->Visit("vz_mps", &vz_mps);
    a->VisitEnum("policy", &policy,
                 EnumNames<Policy>{{Policy::kFree, "free"}, {Policy::kUnknown, "unknown"}});
    a->Visit("inner", &inner);
  }
  void Validate() const {
    CheckPositive("outer.speed_mps", speed_mps);
    CheckOddPositive("outer.inner.count", inner.count);
  }
};

std::string ErrorOf(const std::string& text) {
  try {
    LoadOptions<Outer>(ParseYaml(text, "test"), "outer");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(YamlArchive, ReadsValuesAndKeepsDefaults) {
  const Outer o = LoadOptions<Outer>(
      ParseYaml("speed_mps: 4.5\npolicy: unknown\ninner: {count: 7}\noffset_m: [1, 2, 3]", "t"),
      "outer");
  EXPECT_DOUBLE_EQ(o.speed_mps, 4.5);
  EXPECT_EQ(o.policy, Policy::kUnknown);
  EXPECT_EQ(o.inner.count, 7);
  EXPECT_EQ(o.offset_m, Eigen::Vector3d(1, 2, 3));
  ASSERT_EQ(o.vz_mps.size(), 1u);
}

TEST(YamlArchive, EmptyNodeGivesDefaults) {
  const Outer o = LoadOptions<Outer>(YAML::Node(), "outer");
  EXPECT_DOUBLE_EQ(o.speed_mps, 3.0);
}

TEST(YamlArchive, ErrorsNameTheKey) {
  EXPECT_THAT(ErrorOf("sped_mps: 3"), HasSubstr("outer.sped_mps: unknown key"));
  EXPECT_THAT(ErrorOf("inner: {cnt: 3}"), HasSubstr("outer.inner.cnt: unknown key"));
  EXPECT_THAT(ErrorOf("speed_mps: fast"), HasSubstr("outer.speed_mps"));
  EXPECT_THAT(ErrorOf("speed_mps: .nan"), HasSubstr("outer.speed_mps: NaN"));
  EXPECT_THAT(ErrorOf("speed_mps: -1"), HasSubstr("outer.speed_mps: must be > 0"));
  EXPECT_THAT(ErrorOf("inner: {count: 4}"), HasSubstr("outer.inner.count: must be a positive odd"));
  EXPECT_THAT(ErrorOf("policy: maybe"), HasSubstr("outer.policy: 'maybe' is not one of"));
  EXPECT_THAT(ErrorOf("offset_m: [1, 2]"), HasSubstr("outer.offset_m: expected 3 numbers"));
  EXPECT_THAT(ErrorOf("- 1\n- 2"), HasSubstr("expected a map"));
}

TEST(YamlArchive, MalformedYamlNamesLine) {
  try {
    ParseYaml("a: 1\nb: [1, 2\n", "cfg.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cfg.yaml:"));
    EXPECT_THAT(e.what(), HasSubstr("malformed YAML"));
  }
  EXPECT_THROW(LoadYamlFile("/nonexistent/file.yaml"), InputError);
}

TEST(YamlArchive, RoundTripAndOverride) {
  Outer o;
  o.speed_mps = 5;
  YAML::Node node = SaveOptions(o);
  ApplyOverride(&node, "inner.count=9");
  ApplyOverride(&node, "vz_mps=[0, 0.5, -0.5]");
  const Outer r = LoadOptions<Outer>(node, "outer");
  EXPECT_DOUBLE_EQ(r.speed_mps, 5);
  EXPECT_EQ(r.inner.count, 9);
  EXPECT_EQ(r.vz_mps.size(), 3u);
  EXPECT_THROW(ApplyOverride(&node, "novalue"), InputError);
  EXPECT_EQ(HashHex(CanonicalYaml(node)), HashHex(CanonicalYaml(YAML::Clone(node))));
  EXPECT_NE(HashHex("a"), HashHex("b"));
}

// Regression: CanonicalYaml once sorted YAML::Node handles, and yaml-cpp's assignment writes
// through, so hashing a document scrambled it (every section became the first one).
TEST(YamlArchive, CanonicalYamlLeavesTheDocumentIntact) {
  YAML::Node doc = ParseYaml("b: {y: 2, x: 1}\na: {z: 3}\nc: [3, 1]", "t");
  const std::string before = YAML::Dump(doc);
  const std::string canonical = CanonicalYaml(doc);
  EXPECT_EQ(YAML::Dump(doc), before);
  EXPECT_EQ(canonical, CanonicalYaml(ParseYaml("a: {z: 3}\nc: [3, 1]\nb: {x: 1, y: 2}", "t")));
  EXPECT_LT(canonical.find("a:"), canonical.find("b:"));
  EXPECT_EQ(doc["b"]["y"].as<int>(), 2);
  EXPECT_EQ(doc["a"]["z"].as<int>(), 3);
}

}  // namespace
}  // namespace arcnav
