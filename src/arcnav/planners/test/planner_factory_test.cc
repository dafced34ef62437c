#include "arcnav/planners/planner_factory.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {
namespace {

using ::testing::HasSubstr;

std::string ErrorOf(const std::string& name, const std::string& section_yaml,
                    const PlannerInputs& inputs = {}) {
  try {
    ResolvePlannerSection(name, ParseYaml(section_yaml, "test"), inputs);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(PlannerFactory, BuildsEveryPlannerByName) {
  for (const std::string& name : PlannerNames()) {
    const auto planner = MakePlanner(name, YAML::Node(), PlannerInputs());
    ASSERT_TRUE(planner);
    EXPECT_EQ(planner->name(), name);
    EXPECT_GT(planner->period_ns(), 0);
  }
  EXPECT_THAT(ErrorOf("astar", ""), HasSubstr("planner 'astar' is unknown"));
}

TEST(PlannerFactory, TheFlightsSpeedIsWrittenIntoThePlannersKey) {
  PlannerInputs in;
  in.speed_mps = 4.5;
  const YAML::Node fa = ResolvePlannerSection("forward_arc", YAML::Node(), in);
  EXPECT_DOUBLE_EQ(fa["library"]["speed_mps"].as<double>(), 4.5);
  const YAML::Node fl = ResolvePlannerSection("florence", YAML::Node(), in);
  EXPECT_DOUBLE_EQ(fl["speed_mps"].as<double>(), 4.5);
  in.seed = 17;
  const YAML::Node ra = ResolvePlannerSection("rappids", YAML::Node(), in);
  EXPECT_DOUBLE_EQ(ra["speed_mps"].as<double>(), 4.5);
  EXPECT_EQ(ra["seed"].as<std::uint64_t>(), 17u);
  // The same value given twice is accepted.
  EXPECT_EQ(ErrorOf("forward_arc", "{library: {speed_mps: 4.5}}", in), "");
}

TEST(PlannerFactory, ASpeedOrSeedThatConflictsWithTheFlightsIsAnErrorNamingBoth) {
  PlannerInputs in;
  in.speed_mps = 3.0;
  in.speed_source = "--speed";
  EXPECT_THAT(ErrorOf("forward_arc", "{library: {speed_mps: 5}}", in),
              HasSubstr("forward_arc.library.speed_mps (5) conflicts with --speed (3)"));
  EXPECT_THAT(ErrorOf("florence", "{speed_mps: 5}", in),
              HasSubstr("florence.speed_mps (5) conflicts with --speed"));
  in.seed = 2;
  EXPECT_THAT(ErrorOf("rappids", "{seed: 7}", in),
              HasSubstr("rappids.seed (7) conflicts with --seed (2)"));
  // A speed key that is not a number is reported by the options loader, naming the key.
  EXPECT_THAT(ErrorOf("forward_arc", "{library: {speed_mps: fast}}", in),
              HasSubstr("forward_arc.library.speed_mps"));
}

TEST(PlannerFactory, ASectionThatIsNotAMapIsAnErrorNamingIt) {
  EXPECT_THAT(ErrorOf("forward_arc", "5"), HasSubstr("forward_arc: expected a map of keys"));
  EXPECT_THAT(ErrorOf("forward_arc", "[1, 2]"), HasSubstr("forward_arc: expected a map"));
  EXPECT_THAT(ErrorOf("forward_arc", "{library: 5}"), HasSubstr("forward_arc.library"));
}

TEST(PlannerFactory, RadiiAreCheckedAgainstTheVehiclesRadius) {
  PlannerInputs in;
  in.vehicle_radius_m = 0.5;
  // The default collision radii (0.6 and 0.45 for the narrow pass) against a 0.5 m vehicle.
  EXPECT_THAT(ErrorOf("forward_arc", "", in),
              HasSubstr("forward_arc.narrow.collision_radius_m (0.45) must exceed the vehicle's "
                        "radius vehicle.radius_m (0.5)"));
  // ... and so must the radius a pinned vehicle plans at, the slow tolerance (0.1) below it.
  EXPECT_THAT(ErrorOf("forward_arc", "{narrow: {collision_radius_m: 0.55}}", in),
              HasSubstr("forward_arc.pin_tolerance_slow_m (0.1) must leave"));
  EXPECT_EQ(ErrorOf("forward_arc",
                    "{narrow: {collision_radius_m: 0.55}, pin_tolerance_slow_m: 0.04}", in),
            "");
  EXPECT_THAT(
      ErrorOf("forward_arc", "{narrow: {collision_radius_m: 0.51}, pin_tolerance_slow_m: 0.0}", in),
      HasSubstr("forward_arc.pin_tolerance_m (0.02) must leave"));
  EXPECT_THAT(ErrorOf("florence", "", in), HasSubstr("florence.robot_radius_m (0.45)"));
  EXPECT_THAT(ErrorOf("rappids", "", in), HasSubstr("rappids.collision.r_plan_m (0.46)"));
  // The derived quantities are not keys of the planner's section.
  EXPECT_THAT(ErrorOf("forward_arc", "{history: {self_radius_m: 0.3}}"),
              HasSubstr("forward_arc.history.self_radius_m: unknown key"));
  EXPECT_THAT(ErrorOf("forward_arc", "{guidance: {blocked_radius_m: 0.3}}"),
              HasSubstr("forward_arc.guidance.blocked_radius_m: unknown key"));
  EXPECT_THAT(ErrorOf("rappids", "{r_phys_m: 0.26}"), HasSubstr("rappids.r_phys_m: unknown key"));
}

}  // namespace
}  // namespace arcnav
