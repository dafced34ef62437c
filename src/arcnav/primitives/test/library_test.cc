#include "arcnav/primitives/library.h"

#include <cmath>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/primitives/test/random_states.h"

namespace arcnav {
namespace {

using test::Uniform;
using ::testing::HasSubstr;

TEST(Library, CommandsFormTheGrid) {
  std::mt19937_64 rng(31);
  for (int trial = 0; trial < 100; ++trial) {
    LibraryOptions o;
    o.speed_mps = Uniform(&rng, 0.5, 8.0);
    o.omega_count = 1 + 2 * static_cast<int>(Uniform(&rng, 0, 12));
    o.max_lateral_accel_mps2 = Uniform(&rng, 0.5, 6.0);
    o.vz_values_mps = {0.0, Uniform(&rng, -1, 0), Uniform(&rng, 0, 1)};
    const std::vector<ArcCommand> cmds = LibraryCommands(o);
    ASSERT_EQ(cmds.size(), 3u * o.omega_count);
    const double omega_max = std::min(o.max_yaw_rate_radps, o.max_lateral_accel_mps2 / o.speed_mps);
    const int half = o.omega_count / 2;
    for (std::size_t i = 0; i < cmds.size(); ++i) {
      const int k = static_cast<int>(i) % o.omega_count;
      EXPECT_EQ(cmds[i].v_x_mps, o.speed_mps);
      EXPECT_EQ(cmds[i].v_z_mps, o.vz_values_mps[i / o.omega_count]);
      EXPECT_LE(std::abs(cmds[i].omega_radps), omega_max * (1 + 1e-15));
      EXPECT_LE(o.speed_mps * std::abs(cmds[i].omega_radps),
                o.max_lateral_accel_mps2 * (1 + 1e-12));
      // Symmetric about an exact zero.
      EXPECT_EQ(cmds[i].omega_radps, -cmds[i - k + (o.omega_count - 1 - k)].omega_radps);
      if (k == half) {
        EXPECT_EQ(cmds[i].omega_radps, 0.0);
      }
      if (k > 0) {
        EXPECT_GT(cmds[i].omega_radps, cmds[i - 1].omega_radps);
      }
    }
    if (o.omega_count > 1) {
      EXPECT_DOUBLE_EQ(cmds.back().omega_radps, omega_max);
    }
  }
}

TEST(Library, EveryPrimitiveStartsAtTheStartState) {
  std::mt19937_64 rng(32);
  LibraryOptions o;
  o.vz_values_mps = {-0.5, 0.0, 0.5};
  std::vector<LibraryPrimitive> lib;
  for (int trial = 0; trial < 50; ++trial) {
    const FlatState start = test::RandomState(&rng);
    BuildLibrary(start, o, &lib);
    ASSERT_EQ(lib.size(), 45u);
    const std::vector<ArcCommand> cmds = LibraryCommands(o);
    for (std::size_t i = 0; i < lib.size(); ++i) {
      EXPECT_EQ(lib[i].command.omega_radps, cmds[i].omega_radps);
      EXPECT_EQ(lib[i].vz_index * o.omega_count + lib[i].omega_index, static_cast<int>(i));
      EXPECT_DOUBLE_EQ(lib[i].trajectory.duration_s(), o.duration_s);
      const FlatState s = lib[i].trajectory.Evaluate(1e-12);
      EXPECT_LT(test::RelErr(s.v_W, start.v_W), 1e-9);
      EXPECT_LT(test::RelErr(s.s_W, start.s_W), 1e-9);
    }
  }
}

// Consecutive samples are never further apart than the spacing along the path (arc length
// by dense integration), and the speed bound is an upper bound.
TEST(Library, SamplesAreAtMostTheSpacingApart) {
  std::mt19937_64 rng(33);
  for (int trial = 0; trial < 60; ++trial) {
    const FlatState start = test::RandomState(&rng);
    const ForwardArcPrimitive prim(start, test::RandomCommand(&rng), Uniform(&rng, 0.5, 3.0));
    const double spacing = Uniform(&rng, 0.05, 0.5);
    const std::vector<Eigen::Vector3d> p = SamplePositions(prim, spacing);
    ASSERT_GE(p.size(), 2u);
    EXPECT_EQ(p.front(), start.p_W);
    EXPECT_LT((p.back() - prim.Evaluate(prim.duration_s()).p_W).norm(), 1e-12);
    const double dt = prim.duration_s() / static_cast<double>(p.size() - 1);
    const double bound = prim.SpeedBound_mps();
    constexpr int kSub = 50;
    for (std::size_t i = 0; i + 1 < p.size(); ++i) {
      double length = 0.0;
      for (int k = 0; k < kSub; ++k) {
        const double t = (i + (k + 0.5) / kSub) * dt;
        const double speed = prim.Evaluate(t).v_W.norm();
        EXPECT_LE(speed, bound);
        length += speed * dt / kSub;
      }
      EXPECT_LE(length, spacing * (1 + 1e-3)) << trial << " i=" << i;
      EXPECT_LE((p[i + 1] - p[i]).norm(), spacing * (1 + 1e-9));
    }
  }
  // A generic trajectory with an explicit bound.
  std::vector<Eigen::Vector3d> p;
  const HoverTrajectory hover(FlatState::Hover({1, 2, 3}, 0));
  AppendSamplePositions(hover, 0.0, 1.0, 0.0, 0.1, &p);
  EXPECT_EQ(p.size(), 2u);
  EXPECT_THROW(AppendSamplePositions(hover, 1.0, 0.0, 1.0, 0.1, &p), InputError);
  EXPECT_THROW(AppendSamplePositions(hover, 0.0, 1.0, 1.0, 0.0, &p), InputError);
  EXPECT_THROW(SampleTimes(0.0, 1.0, std::nan(""), 0.1), InputError);
}

TEST(Library, SampleTimesAreTheSamplesTimes) {
  // Whoever checks sample by sample (the planner) queries exactly AppendSamplePositions' points.
  const FlatState s = FlatState::Hover({1, 2, 1.5}, 0.3);
  const LibraryOptions options;
  for (const auto& prim : BuildLibrary(s, options)) {
    const ForwardArcPrimitive& arc = prim.trajectory;
    for (double t1 : {arc.duration_s(), 0.7 * arc.duration_s(), arc.duration_s() + 1.0}) {
      std::vector<Eigen::Vector3d> p;
      AppendSamplePositions(arc, 0.0, t1, arc.SpeedBound_mps() + 1.0, 0.15, &p);
      const SampleTimes times(0.0, t1, arc.SpeedBound_mps() + 1.0, 0.15);
      ASSERT_EQ(static_cast<int>(p.size()), times.count());
      EXPECT_EQ(times[0], 0.0);
      EXPECT_EQ(times[times.count() - 1], t1);
      for (int i = 0; i < times.count(); ++i) EXPECT_EQ(arc.Position(times[i]), p[i]) << i;
    }
  }
}

std::string ErrorOf(const std::string& yaml) {
  try {
    LoadOptions<LibraryOptions>(ParseYaml(yaml, "test"), "library");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Library, OptionsLoadAndNameBadKeys) {
  // The shipped parameter file holds exactly the defaults.
  const LibraryOptions file = LoadOptions<LibraryOptions>(
      LoadYamlFile(std::string(ARCNAV_SOURCE_DIR) + "/config/primitives.yaml"), "library");
  EXPECT_EQ(CanonicalYaml(SaveOptions(file)), CanonicalYaml(SaveOptions(LibraryOptions{})));
  EXPECT_EQ(file.omega_count, 15);

  EXPECT_THAT(ErrorOf("duration_s: -2"), HasSubstr("library.duration_s: must be > 0"));
  EXPECT_THAT(ErrorOf("omega_count: 0"), HasSubstr("library.omega_count: must be a positive odd"));
  EXPECT_THAT(ErrorOf("omega_count: 14"), HasSubstr("library.omega_count: must be a positive odd"));
  EXPECT_THAT(ErrorOf("speed_mps: .nan"), HasSubstr("library.speed_mps: NaN"));
  EXPECT_THAT(ErrorOf("speed_mps: 0"), HasSubstr("library.speed_mps"));
  EXPECT_THAT(ErrorOf("speeed_mps: 3"), HasSubstr("library.speeed_mps: unknown key"));
  EXPECT_THAT(ErrorOf("stop: {max_jerk: 3}"), HasSubstr("library.stop.max_jerk: unknown key"));
  EXPECT_THAT(ErrorOf("stop: {max_jerk_mps3: -3}"), HasSubstr("library.stop.max_jerk_mps3"));
  EXPECT_THAT(ErrorOf("vz_values_mps: []"), HasSubstr("library.vz_values_mps: must not be empty"));
  EXPECT_THAT(ErrorOf("vz_values_mps: [0, .nan]"), HasSubstr("library.vz_values_mps[1]"));
  EXPECT_THAT(ErrorOf("sample_spacing_m: -0.1"), HasSubstr("library.sample_spacing_m"));
  EXPECT_THAT(ErrorOf("max_lateral_accel_mps2: 0"), HasSubstr("library.max_lateral_accel_mps2"));

  LibraryOptions o;
  o.omega_count = 4;
  EXPECT_THROW(BuildLibrary(FlatState{}, o), InputError);
  o = LibraryOptions{};
  o.vz_values_mps = {NAN};
  try {
    o.Validate("planner.library");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("planner.library.vz_values_mps[0]"));
  }
}

}  // namespace
}  // namespace arcnav
