#include "arcnav/sim/pair_check.h"

#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/sim/flight.h"

namespace arcnav {
namespace {

constexpr double kVehicleRadiusM = 0.3;  // vehicle.radius_m

using Eigen::Vector3d;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

// A box of half extents `half` about `centre`.
Box MakeBox(const Vector3d& centre, const Vector3d& half) {
  Box b;
  b.X_WO.translation() = centre;
  b.half_extents_m = half;
  return b;
}

// A wall x in [4.8, 5.2] across a corridor y in [-3, 3], z in [0, 4] (closed by side walls,
// floor and ceiling), with a slot of `slot_m` (full width, in y, all heights) centred on
// y = slot_y; slot_m = 0 seals it.
SceneInstance Corridor(double slot_m, double slot_y) {
  SceneInstance s;
  s.name = "corridor";
  s.scene.SetGroundPlane(true);
  s.scene.AddBox(MakeBox(Vector3d(5, -3.2, 2), Vector3d(6, 0.2, 2.5)));  // side walls
  s.scene.AddBox(MakeBox(Vector3d(5, 3.2, 2), Vector3d(6, 0.2, 2.5)));
  s.scene.AddBox(MakeBox(Vector3d(5, 0, 4.2), Vector3d(6, 3.4, 0.2)));     // ceiling
  s.scene.AddBox(MakeBox(Vector3d(-1.2, 0, 2), Vector3d(0.2, 3.4, 2.5)));  // ends
  s.scene.AddBox(MakeBox(Vector3d(11.2, 0, 2), Vector3d(0.2, 3.4, 2.5)));
  const double lo = slot_y - 0.5 * slot_m, hi = slot_y + 0.5 * slot_m;
  s.scene.AddBox(MakeBox(Vector3d(5, 0.5 * (-3.0 + lo), 2), Vector3d(0.2, 0.5 * (lo + 3.0), 2)));
  s.scene.AddBox(MakeBox(Vector3d(5, 0.5 * (hi + 3.0), 2), Vector3d(0.2, 0.5 * (3.0 - hi), 2)));
  s.scene.Commit();
  s.region = Eigen::AlignedBox3d(Vector3d(-1, -3, 0), Vector3d(11, 3, 4));
  return s;
}

StartGoalPair Pair(const Vector3d& start, const Vector3d& goal) {
  StartGoalPair p;
  p.start_W = start;
  p.goal_W = goal;
  return p;
}

TEST(PairCheck, TimeLimitsAreCappedWithTheKeysNamed) {
  TrialOptions o;  // 20 s + 3 x distance / speed
  EXPECT_DOUBLE_EQ(CheckedTimeLimit_s(o, 70.0, 3.0, "p"), 90.0);
  EXPECT_NO_THROW(CheckTrialTimeOptions(o));
  // A goal 1e6 m away (1e6 s of simulated time, recorded at 100 Hz) and one at 1e13 m (which
  // overflowed the nanosecond clock into a 0 s limit) are both input errors.
  for (double distance_m : {1e6, 1e13, std::numeric_limits<double>::infinity()}) {
    EXPECT_THAT([&] { CheckedTimeLimit_s(o, distance_m, 3.0, "scene 'x' pair 2"); },
                ThrowsMessage<InputError>(AllOf(HasSubstr("scene 'x' pair 2"),
                                                HasSubstr("above the cap of 3600 s"),
                                                HasSubstr("trial.timeout_factor"))))
        << distance_m;
  }
  // Just under the cap passes: 20 + 3 x 1193 / 1 = 3599 s.
  EXPECT_NEAR(CheckedTimeLimit_s(o, 1193.0, 1.0, "p"), 3599.0, 1e-9);
  o.timeout_base_s = 1e10;
  EXPECT_THAT(
      [&] { CheckTrialTimeOptions(o); },
      ThrowsMessage<InputError>(HasSubstr("trial.timeout_base_s: 1e+10 s exceeds the cap")));
  o.timeout_base_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(CheckTrialTimeOptions(o), InputError);
  // The same through the configuration a campaign's --set builds.
  FlightRequest request;
  request.config = ParseYaml("trial: {timeout_base_s: 1e10}", "config");
  EXPECT_THAT([&] { ResolveFlight(request); },
              ThrowsMessage<InputError>(HasSubstr("trial.timeout_base_s")));
}

TEST(PairCheck, StartsAndGoalsInOrTooNearGeometryAreInputErrors) {
  const SceneInstance s = Corridor(2.0, 0.0);
  const TrialOptions o;  // vehicle radius 0.3 m
  const Vector3d start(1, 0, 1.5), goal(9, 0, 1.5);
  EXPECT_NO_THROW(CheckPair(s, Pair(start, goal), o, kVehicleRadiusM, 3.0, "pair 0"));
  EXPECT_THAT(
      [&] { CheckPair(s, Pair(Vector3d(5, -2, 1.5), goal), o, kVehicleRadiusM, 3.0, "pair 1"); },
      ThrowsMessage<InputError>(
          AllOf(HasSubstr("pair 1: the start (5, -2, 1.5)"), HasSubstr("begin in collision"))));
  EXPECT_THAT(
      [&] { CheckPair(s, Pair(start, Vector3d(9, 2.9, 1.5)), o, kVehicleRadiusM, 3.0, "pair 2"); },
      ThrowsMessage<InputError>(
          AllOf(HasSubstr("pair 2: the goal"), HasSubstr("vehicle.radius_m"))));
  // 0.25 m from the floor is inside a 0.3 m sphere; 0.35 m is not.
  EXPECT_THROW(CheckPair(s, Pair(Vector3d(1, 0, 0.25), goal), o, kVehicleRadiusM, 3.0, "p"),
               InputError);
  EXPECT_NO_THROW(CheckPair(s, Pair(Vector3d(1, 0, 0.35), goal), o, kVehicleRadiusM, 3.0, "p"));
}

TEST(PairCheck, AGoalBehindASealedWallIsUnreachableAndAnOpenSlotNeverRejected) {
  const TrialOptions o;
  const Vector3d start(1, 0, 1.5), goal(9, 0, 1.5);
  EXPECT_THAT(
      [&] { CheckPair(Corridor(0.0, 0.0), Pair(start, goal), o, kVehicleRadiusM, 3.0, "pair 4"); },
      ThrowsMessage<InputError>(
          AllOf(HasSubstr("pair 4: the goal (9, 0, 1.5) cannot"), HasSubstr("0.3 m radius"))));
  // A slot a 0.3 m sphere just fits through (0.62 m) is never rejected, wherever it falls on
  // the grid's cells.
  std::mt19937_64 rng(20);
  for (int k = 0; k < 12; ++k) {
    const double slot_y = -2.0 + 4.0 * UniformFromBits(rng());
    EXPECT_NO_THROW(
        CheckPair(Corridor(0.62, slot_y), Pair(start, goal), o, kVehicleRadiusM, 3.0, "p"))
        << slot_y;
  }
  // A crack of 0.1 m is sealed to the grid.
  EXPECT_THROW(CheckPair(Corridor(0.1, 0.7), Pair(start, goal), o, kVehicleRadiusM, 3.0, "p"),
               InputError);
}

// The start of run `run` > 0 as Fly perturbs it (flight.cc; the test below compares one run
// with Fly's own).
Vector3d PerturbedStart(const StartGoalPair& pair, std::uint64_t seed, int index, int run) {
  if (run == 0) return pair.start_W;
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(index), static_cast<std::uint32_t>(run)};
  std::mt19937_64 rng(seq);
  const double r = 0.5 * std::sqrt(UniformFromBits(rng()));
  const double a = 2.0 * M_PI * UniformFromBits(rng());
  return pair.start_W + Vector3d(r * std::cos(a), r * std::sin(a), 0.0);
}

TEST(PairCheck, TheShippedScenesPairsAllPass) {
  // Every pair of the paper's forests (one seed per density) and of two disaster scenes with
  // all five perturbed runs, as the campaigns fly them, passes: the check rejects inputs, not
  // trials. (All 90 disaster pairs x 5 runs and 150 forest pairs passed when it was written.)
  const TrialOptions o;
  for (double density : {0.05, 0.075, 0.1}) {
    FlightRequest request;
    request.scene = "forest";
    request.density_per_m2 = density;
    const ResolvedFlight r = ResolveFlight(request);
    const SceneInstance s = MakeScene("forest", r.scene, 1);
    for (std::size_t p = 0; p < s.pairs.size(); ++p) {
      EXPECT_NO_THROW(
          CheckPair(s, s.pairs[p], o, kVehicleRadiusM, 2.0, "forest pair " + std::to_string(p)));
    }
  }
  {
    FlightRequest request;
    request.scene = "mine";
    request.pair = 1;
    request.run = 3;
    request.config = ParseYaml("trial: {timeout_base_s: 0.05, timeout_factor: 0.0}", "config");
    const FlightOutput out = Fly(request);
    EXPECT_EQ(out.pair.start_W, PerturbedStart(out.scene.pairs[1], 1, 1, 3));
  }
  for (const char* name : {"mine", "sewer4"}) {
    const SceneInstance s = MakeScene(name, SceneOptions{}, 1);
    for (std::size_t p = 0; p < s.pairs.size(); ++p) {
      for (int run = 0; run < 5; ++run) {
        StartGoalPair pair = s.pairs[p];
        pair.start_W = PerturbedStart(pair, 1, static_cast<int>(p), run);
        EXPECT_NO_THROW(CheckPair(
            s, pair, o, kVehicleRadiusM, 3.0,
            std::string(name) + " pair " + std::to_string(p) + " run " + std::to_string(run)));
      }
    }
  }
}

class PairCheckFlight : public ::testing::Test {
 protected:
  void SetUp() override {
    namespace fs = std::filesystem;
    dir_ = fs::path(ARCNAV_TEST_TMPDIR) / "pair_check_flight";
    fs::create_directories(dir_);
    obj_ = (dir_ / "block.obj").string();
    // A closed 4 m cube of rock, x, y in [0, 4], z in [0, 4] (distances to a mesh are
    // unsigned: its inside is "free" to a distance query).
    std::ofstream f(obj_);
    for (int c = 0; c < 8; ++c)
      f << "v " << 4 * (c & 1) << " " << 4 * ((c >> 1) & 1) << " " << 4 * ((c >> 2) & 1) << "\n";
    f << "f 1 2 4 3\nf 5 7 8 6\nf 1 5 6 2\nf 3 4 8 7\nf 1 3 7 5\nf 2 6 8 4\n";
  }
  FlightRequest Request(const std::string& pairs_yaml) {
    std::ofstream(obj_ + ".pairs.yaml") << pairs_yaml;
    FlightRequest request;
    request.scene = "mesh:" + obj_;
    request.planner = "forward_arc";
    request.speed_mps = 3.0;
    return request;
  }
  std::filesystem::path dir_;
  std::string obj_;
};

TEST_F(PairCheckFlight, FlyRefusesBadPairsBeforeFlying) {
  // A start inside the rock: it used to be flown and reported as a collision at 0.001 s.
  EXPECT_THAT([&] { Fly(Request("pairs:\n  - {start: [2, 2, 2], goal: [12, 2, 2]}\n")); },
              ThrowsMessage<InputError>(AllOf(HasSubstr("pair 0: the goal (12, 2, 2) cannot be"),
                                              HasSubstr("closed mesh"))));
  EXPECT_THAT([&] { Fly(Request("pairs:\n  - {start: [4.1, 2, 2], goal: [12, 2, 2]}\n")); },
              ThrowsMessage<InputError>(HasSubstr("begin in collision")));
  for (const char* far : {"1e6", "1e13"}) {
    EXPECT_THAT(
        [&] {
          Fly(Request(std::string("pairs:\n  - {start: [6, 2, 2], goal: [") + far + ", 2, 2]}\n"));
        },
        ThrowsMessage<InputError>(HasSubstr("above the cap of 3600 s")))
        << far;
  }
  // A good pair next to the rock flies, to an outcome.
  FlightRequest ok = Request("pairs:\n  - {start: [6, 2, 2], goal: [12, 2, 2]}\n");
  ok.config = ParseYaml("trial: {timeout_base_s: 1.0, timeout_factor: 0.0}", "config");
  const FlightOutput out = Fly(ok);
  EXPECT_NE(out.trial.metrics.outcome, TrialOutcome::kCollision);
  EXPECT_DOUBLE_EQ(out.trial.time_limit_s, 1.0);
}

}  // namespace
}  // namespace arcnav
