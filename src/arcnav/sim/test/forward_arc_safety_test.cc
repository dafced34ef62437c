// The safety invariant of the Forward-Arc planner (the paper §III-A; DESIGN §4) against the
// ground truth of the simulator: at every round, the committed schedule ends at rest, and
// every point of it keeps at least r_coll − δ from the true scene.
//
// δ: the planner samples each primitive at spacing s (library.sample_spacing_m), so a point of
// the schedule between two verified samples lies within s/2 of one of them; the depth points
// it is checked against are the scene's surface quantized to 1 mm along the ray, and the
// nearest depth point can be farther than the nearest surface point by at most half the
// surface distance between neighbouring pixel rays (d/f per pixel at depth d, and at most
// 10 m / 212.5 px = 4.7 cm at the range limit, ≤ 3.4 cm to the nearest ray on the diagonal).
// So δ = s/2 + 0.001 + 0.034 m.
//
// r_coll is the radius the point was verified with: a round whose primitive comes from the
// narrow-passage pass checks it, and its stop, at narrow.collision_radius_m. The schedule from
// t_k to t_k + t_p was committed by the round before. Every commit is checked: primitives with
// their stops, turns in place (kRecoveryTurn) and the stop at the goal, through the planner's
// generic round view (verified_radius_m, rest_time_s), as any planner that commits stops could
// be.

#include <cstdlib>
#include <limits>
#include <memory>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "arcnav/planning/forward_arc_planner.h"
#include "arcnav/planning/planner.h"
#include "arcnav/primitives/stop.h"
#include "arcnav/scene/scene_registry.h"
#include "arcnav/sim/flight.h"
#include "arcnav/sim/trial.h"

namespace arcnav {
namespace {

struct Violation {
  double t_k_s = 0.0;
  double t_s = 0.0;
  double clearance_m = 0.0;
  double r_coll_m = 0.0;
};

// The radius each part of the schedule was verified with, round after round: the committing
// round's from t_k + t_p on, the previous commit's before.
class VerifiedRadius {
 public:
  explicit VerifiedRadius(const ForwardArcOptions& o)
      : period_s_(o.period_s), previous_(o.collision_radius_m) {}
  /// After a committing round: the radius at ts (from t_k on), given the round.
  double At(double ts, const RoundView& round) const {
    return ts < ToSeconds(round.t_ns) + period_s_ - 1e-9 ? previous_ : round.verified_radius_m;
  }
  void Committed(const RoundView& round) { previous_ = round.verified_radius_m; }

 private:
  double period_s_;
  double previous_;
};

// Commits of each kind, over all flights.
struct Commits {
  int primitives = 0, narrow = 0, turns = 0, goal_stops = 0;
  int total() const { return primitives + turns + goal_stops; }
};

// Checks the round's commit against the true scene: the reference ends at rest, and every
// point of it from t_k on, carried into the true frame by e_W (the estimate's error; 0 with
// ideal odometry), keeps r_coll − δ. Appends violations; counts the commit; lowers *worst_m
// to the least clearance − r_coll seen when given.
void CheckCommit(const Planner& planner, const Scene& scene, double delta, VerifiedRadius* radius,
                 Commits* commits, std::vector<Violation>* violations,
                 const Eigen::Vector3d& e_W = Eigen::Vector3d::Zero(), double* worst_m = nullptr) {
  const RoundView& round = planner.last_round();
  ASSERT_TRUE(round.rest_time_s.has_value());
  const double t_k = ToSeconds(round.t_ns), t_end = *round.rest_time_s;
  const FlatState end = planner.Reference(FromSeconds(t_end + 1.0));
  ASSERT_LT(end.v_W.norm() + end.a_W.norm() + std::abs(end.yaw_rate), 1e-6)
      << "round at " << t_k << ": the committed reference does not end at rest";
  if (!round.committed) return;
  switch (round.diagnostics.status) {
    case PlanStatus::kCommitted:
      ++commits->primitives;
      commits->narrow += round.pass == "narrow" ? 1 : 0;
      break;
    case PlanStatus::kRecoveryTurn:
      ++commits->turns;
      break;
    case PlanStatus::kGoalReached:
      ++commits->goal_stops;
      break;
    default:
      ADD_FAILURE() << "a commit with status " << ToString(round.diagnostics.status);
  }
  // The commit asks no more of the vehicle than twice what a stop may (a start is a stop played
  // backwards; the paper's 2 s blends to 5 m/s reach 5.5 m/s²): a start continued from a stale
  // state asked 40 m/s² and left 0.30 m of tracking error.
  const double max_accel = 2.0 * StopLimits().max_decel_mps2;
  for (double ts = t_k; ts <= t_end + 1e-9; ts += 0.01) {
    const FlatState ref = planner.Reference(FromSeconds(ts));
    EXPECT_LE(ref.a_W.norm(), max_accel) << "round at " << t_k << ": the reference at " << ts;
    if (ref.a_W.norm() > max_accel) break;
    const Eigen::Vector3d p_W = ref.p_W + e_W;
    const double clearance = scene.DistanceToSurface(p_W);
    const double r_coll = radius->At(ts, round);
    if (worst_m != nullptr) *worst_m = std::min(*worst_m, clearance - r_coll);
    if (clearance < r_coll - delta) {
      violations->push_back({t_k, ts, clearance, r_coll});
      break;
    }
  }
  radius->Committed(round);
}

// Nine forest flights (3 seeds × 3 pairs, ρ = 0.1) with every commit checked.
void FlyForestFlightsChecked(const ForwardArcOptions& options, const char* label) {
  const double delta = options.library.sample_spacing_m / 2.0 + 0.001 + 0.034;
  SceneOptions scene_options;
  scene_options.forest.density_per_m2 = 0.1;
  scene_options.forest.goal_distance_m = 25.0;
  scene_options.forest.length_m = 35.0;
  scene_options.forest.width_m = 30.0;
  scene_options.forest.pair_spread_m = 20.0;

  int rounds_checked = 0, successes = 0, flights = 0;
  Commits commits;
  std::vector<Violation> violations;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const SceneInstance instance = MakeScene("forest", scene_options, seed);
    for (int pair : {1, 4, 7}) {
      ForwardArcPlanner planner(options);
      VerifiedRadius radius(options);
      SimulatorSetup setup;
      setup.scene = &instance.scene;
      setup.start_W = instance.pairs[pair].start_W;
      setup.start_yaw_rad = instance.pairs[pair].start_yaw_rad;
      setup.goal_W = instance.pairs[pair].goal_W;
      setup.speed_mps = options.library.speed_mps;
      TrialObservers observers;
      observers.on_round = [&](const Planner& p) {
        ++rounds_checked;
        CheckCommit(p, instance.scene, delta, &radius, &commits, &violations);
      };
      const TrialResult r = RunTrial(setup, &planner, observers);
      ++flights;
      successes += r.metrics.outcome == TrialOutcome::kSuccess ? 1 : 0;
      EXPECT_NE(r.metrics.outcome, TrialOutcome::kCollision) << "seed " << seed << " pair " << pair;
    }
  }
  for (std::size_t i = 0; i < std::min<std::size_t>(violations.size(), 10); ++i) {
    ADD_FAILURE() << "round t_k = " << violations[i].t_k_s << " s: schedule at "
                  << violations[i].t_s << " s is " << violations[i].clearance_m
                  << " m from the scene (< r_coll - delta = " << violations[i].r_coll_m - delta
                  << ")";
  }
  EXPECT_TRUE(violations.empty()) << violations.size() << " violating commits";
  EXPECT_GT(commits.primitives, 200);
  EXPECT_EQ(commits.goal_stops, successes);  // every success ends with a checked goal stop
  EXPECT_GE(successes, flights - 1);
  std::printf(
      "safety (%s): %d flights, %d successes, %d rounds, %d commits (%d primitives of which %d "
      "narrow, "
      "%d turns in place, %d goal stops), %zu violations\n",
      label, flights, successes, rounds_checked, commits.total(), commits.primitives,
      commits.narrow, commits.turns, commits.goal_stops, violations.size());
}

// A start from rest after a turn in place blends anew: a start's last period, continued after
// the stop and the turn of the rounds between, once took the vehicle from rest to 1.5 m/s in
// 0.08 s (forest ρ 0.1, 3 m/s, seed 5, pair 5, adaptive speed: 0.30 m of tracking error).
TEST(ForwardArcSafety, AStartAfterATurnInPlaceBlendsAnew) {
  FlightRequest request;
  request.scene = "forest";
  request.density_per_m2 = 0.1;
  request.speed_mps = 3.0;
  request.seed = 5;
  request.pair = 5;
  YAML::Node config(YAML::NodeType::Map);
  config["forward_arc"]["adaptive_speed"]["enabled"] = true;
  request.config = config;
  const ForwardArcOptions options;
  const double delta = options.library.sample_spacing_m / 2.0 + 0.001 + 0.034;
  std::unique_ptr<PreparedFlight> prepared = PrepareFlight(request);
  VerifiedRadius radius(options);
  Commits commits;
  std::vector<Violation> violations;
  TrialObservers observers;
  observers.on_round = [&](const Planner& planner) {
    CheckCommit(planner, prepared->scene.scene, delta, &radius, &commits, &violations);
  };
  const FlightOutput out = Fly(request, observers);
  EXPECT_EQ(out.trial.metrics.outcome, TrialOutcome::kSuccess);
  EXPECT_TRUE(violations.empty()) << violations.size() << " violating commits";
  EXPECT_LT(out.trial.metrics.max_tracking_error_m, 0.1);
}

TEST(ForwardArcSafety, CommittedScheduleEndsAtRestAndKeepsClearOfTheScene) {
  FlyForestFlightsChecked(ForwardArcOptions(), "fixed speed, 3 m/s");
}

// Adaptive speed: several levels per round, fast starts continued round after round; the
// stop of whatever is chosen is verified like any other.
TEST(ForwardArcSafety, AdaptiveSpeedKeepsTheInvariant) {
  for (const double cap : {3.0, 5.0}) {
    SCOPED_TRACE(::testing::Message() << "cap " << cap << " m/s");
    ForwardArcOptions options;
    options.adaptive_speed.enabled = true;
    options.library.speed_mps = cap;
    FlyForestFlightsChecked(options,
                            cap < 4.0 ? "adaptive speed, cap 3 m/s" : "adaptive speed, cap 5 m/s");
  }
}

// The same invariant in the enclosed mesh scenes of the disaster suite (low ceilings, walls
// beside the camera: the ±29.5° vertical field of view leaves the ceiling out of view near the
// vehicle), on seeded trials that collided before the view margin lost its fallback.
// ARCNAV_SAFETY_CASES="scene pair run;..." replaces the list (diagnosis).
void FlyDisasterFlightsChecked(bool adaptive_speed) {
  std::vector<std::tuple<std::string, int, int>> cases{
      {"cave2", 3, 1}, {"sewer2", 2, 3}, {"sewer6", 0, 2}};
  double time_cap_s = 14.0;
  if (const char* env = std::getenv("ARCNAV_SAFETY_CASES")) {
    cases.clear();
    std::stringstream all(env);
    std::string item;
    while (std::getline(all, item, ';')) {
      std::stringstream one(item);
      std::string scene;
      int pair = 0, run = 0;
      if (one >> scene >> pair >> run) cases.emplace_back(scene, pair, run);
    }
    time_cap_s = 1e9;
  }
  const ForwardArcOptions options;
  const double delta = options.library.sample_spacing_m / 2.0 + 0.001 + 0.034;
  int flights = 0;
  Commits commits;
  std::vector<Violation> violations;
  for (const auto& [name, pair, run] : cases) {
    const SceneInstance instance = MakeScene(name, SceneOptions(), 1);
    FlightRequest request;
    request.scene = name;
    request.pair = pair;
    request.run = run;
    YAML::Node config(YAML::NodeType::Map);
    // Fly the time cap at most (the planner's invariant is checked at every round anyway).
    config["trial"]["timeout_base_s"] = time_cap_s;
    config["trial"]["timeout_factor"] = 0.0;
    config["forward_arc"]["adaptive_speed"]["enabled"] = adaptive_speed;
    // ARCNAV_SAFETY_SET="section.key=value" overrides one option (diagnosis).
    if (const char* set = std::getenv("ARCNAV_SAFETY_SET")) ApplyOverride(&config, set);
    request.config = config;
    VerifiedRadius radius(options);
    TrialObservers observers;
    observers.on_round = [&](const Planner& planner) {
      const std::size_t before = violations.size();
      CheckCommit(planner, instance.scene, delta, &radius, &commits, &violations);
      if (violations.size() > before && std::getenv("ARCNAV_SAFETY_CASES") != nullptr) {
        const Violation& v = violations.back();
        std::printf("%s %d %d: t_k %.3f ts %.3f clearance %.3f r_coll %.2f status %s %s\n",
                    name.c_str(), pair, run, v.t_k_s, v.t_s, v.clearance_m, v.r_coll_m,
                    ToString(planner.last_round().diagnostics.status),
                    planner.last_round().diagnostics.reason.c_str());
      }
    };
    const FlightOutput out = Fly(request, observers);
    ++flights;
    EXPECT_NE(out.trial.metrics.outcome, TrialOutcome::kCollision) << name << " " << pair;
  }
  for (std::size_t i = 0; i < std::min<std::size_t>(violations.size(), 10); ++i) {
    ADD_FAILURE() << "round t_k = " << violations[i].t_k_s << " s: schedule at "
                  << violations[i].t_s << " s is " << violations[i].clearance_m
                  << " m from the scene (< r_coll - delta = " << violations[i].r_coll_m - delta
                  << ")";
  }
  EXPECT_TRUE(violations.empty()) << violations.size() << " violating commits";
  EXPECT_GT(commits.primitives, 100);
  std::printf(
      "disaster safety (%s): %d flights, %d commits (%d primitives of which %d narrow, %d turns "
      "in place, %d goal stops), %zu violations\n",
      adaptive_speed ? "adaptive speed" : "fixed speed", flights, commits.total(),
      commits.primitives, commits.narrow, commits.turns, commits.goal_stops, violations.size());
}

TEST(ForwardArcSafety, DisasterScenesCommittedScheduleKeepsClearOfTheScene) {
  FlyDisasterFlightsChecked(/*adaptive_speed=*/false);
}

TEST(ForwardArcSafety, DisasterScenesAdaptiveSpeedKeepsTheInvariant) {
  FlyDisasterFlightsChecked(/*adaptive_speed=*/true);
}

// ---- Under realistic sensing (docs/sensing.md): the D455 stereo model, VIO drift, and every
// other flight under the vehicle's no_return_policy unknown, the others under
// free_past_blind_band (the one that calls a pixel without a return free). The planner plans
// in its estimate's frame, so each commit's reference is carried into the true frame by the
// estimate's error at the round, e = p_true - p_est, and checked against the true scene with
// the margin per error source:
//   sampling and pixels, as above:                         s/2 + 0.001 + 0.034 = 0.110 m
//   depth error: 2 sigma of Intel's RMS at 3 m (the last second's view of what the
//     committed schedule passes, at 3 m/s), 2 * 3^2 * 0.08 / (212.5 * 0.095):   0.071 m
//   odometry: the error's change between the frames that verified a point and the round
//     (the position walk over 3 m flown, 0.03 sqrt(3) per axis, 0.073 m horizontally),
//     the 20 ms latency at 3 m/s (0.06 m) and the jitter (0.003 m), summed:        0.136 m
// so delta = 0.317 m: with r_coll = 0.6 m the true schedule keeps 0.283 m, about the vehicle's
// radius. The worst margin measured is printed (how much of the budget the flights used).
struct RealisticCase {
  std::string scene;
  std::uint64_t seed = 1;
  int pair = 0;
  int run = 0;
  std::string no_return_policy = "unknown";
};

void FlyRealisticChecked(const std::vector<RealisticCase>& cases, double time_cap_s,
                         const char* label) {
  const ForwardArcOptions options;
  const double delta_ideal = options.library.sample_spacing_m / 2.0 + 0.001 + 0.034;
  const double delta = delta_ideal + 0.071 + 0.136;
  int flights = 0, successes = 0, collisions = 0;
  double worst_m = std::numeric_limits<double>::infinity();  // min over points of clear - r_coll
  Commits commits;
  std::vector<Violation> violations;
  for (const RealisticCase& c : cases) {
    FlightRequest request;
    request.scene = c.scene;
    request.seed = c.seed;
    request.pair = c.pair;
    request.run = c.run;
    request.sensing = "realistic";
    YAML::Node config(YAML::NodeType::Map);
    config["trial"]["timeout_base_s"] = time_cap_s;
    config["trial"]["timeout_factor"] = 0.0;
    config["forward_arc"]["history"]["no_return_policy"] = c.no_return_policy;
    config["forward_arc"]["guidance"]["edge_window_px"] = 2;  // as vehicle.yaml and the specs
    config["forward_arc"]["guidance"]["max_depth_m"] = 6.0;
    config["forward_arc"]["guidance"]["clear_seen_free_m"] = 6.0;
    config["forward_arc"]["guidance"]["clear_margin_per_m"] = 0.008;
    config["forward_arc"]["odometry_jump_m"] = 0.05;
    config["forward_arc"]["max_sideways_speed_mps"] = 0.5;
    config["forward_arc"]["history"]["newer_returns_count"] = true;
    config["forward_arc"]["history"]["beyond_range_fill_px"] = 24;  // under unknown only
    if (c.scene == "forest") {
      request.density_per_m2 = 0.1;
      YAML::Node f = config["scene"]["forest"];
      f["goal_distance_m"] = 25.0;
      f["length_m"] = 35.0;
      f["width_m"] = 30.0;
      f["pair_spread_m"] = 20.0;
    }
    request.config = config;
    const std::unique_ptr<PreparedFlight> flight = PrepareFlight(request);
    const Scene& scene = flight->scene.scene;
    const std::unique_ptr<Planner> planner = MakeFlightPlanner(request, flight->resolved);
    VerifiedRadius radius(options);
    TrialObservers observers;
    observers.on_round_truth = [&](const Planner& p, const QuadrotorState& truth,
                                   const QuadrotorState& estimate) {
      CheckCommit(p, scene, delta, &radius, &commits, &violations, truth.p_WB - estimate.p_WB,
                  &worst_m);
    };
    const TrialResult trial = RunTrial(flight->setup, planner.get(), observers);
    ++flights;
    successes += trial.metrics.outcome == TrialOutcome::kSuccess ? 1 : 0;
    collisions += trial.metrics.outcome == TrialOutcome::kCollision ? 1 : 0;
    EXPECT_NE(trial.metrics.outcome, TrialOutcome::kCollision)
        << c.scene << " seed " << c.seed << " pair " << c.pair << " run " << c.run << " "
        << c.no_return_policy;
  }
  for (std::size_t i = 0; i < std::min<std::size_t>(violations.size(), 10); ++i) {
    ADD_FAILURE() << "round t_k = " << violations[i].t_k_s << " s: true schedule at "
                  << violations[i].t_s << " s is " << violations[i].clearance_m
                  << " m from the scene (< r_coll - delta = " << violations[i].r_coll_m - delta
                  << ")";
  }
  EXPECT_TRUE(violations.empty()) << violations.size() << " violating commits";
  EXPECT_GT(commits.primitives, 20 * flights);
  std::printf(
      "realistic safety (%s): %d flights, %d successes, %d collisions, %d commits (%d "
      "primitives, %d turns in place, %d goal stops), worst true clearance - r_coll %.3f m "
      "(budget -%.3f m), %zu violations\n",
      label, flights, successes, collisions, commits.total(), commits.primitives, commits.turns,
      commits.goal_stops, worst_m, delta, violations.size());
}

// The policy of the i-th case: unknown and free_past_blind_band in turn.
std::string AlternatePolicy(int i) { return i % 2 == 0 ? "unknown" : "free_past_blind_band"; }

// Under AddressSanitizer (CI's second pass, about 10x slower) every third case is flown: the
// same code paths for memory and undefined-behaviour errors, and the Release pass flies all of
// them for the safety claim.
std::vector<RealisticCase> UnderSanitizers(std::vector<RealisticCase> cases) {
#if defined(__SANITIZE_ADDRESS__)
  std::vector<RealisticCase> kept;
  for (std::size_t i = 0; i < cases.size(); i += 3) kept.push_back(cases[i]);
  return kept;
#else
  return cases;
#endif
}

// 30 forest flights drawn at random (seeded): forest layout seed and pair.
TEST(ForwardArcSafety, RealisticSensingForestKeepsClearOfTheTrueScene) {
  std::mt19937_64 rng(2026);
  std::vector<RealisticCase> cases;
  for (int i = 0; i < 30; ++i) {
    cases.push_back(
        {"forest", 1 + rng() % 1000, static_cast<int>(rng() % 10), 0, AlternatePolicy(i)});
  }
  FlyRealisticChecked(UnderSanitizers(cases), 12.0, "forest");
}

// 20 disaster flights drawn at random (seeded): scene, pair and start perturbation.
TEST(ForwardArcSafety, RealisticSensingDisasterKeepsClearOfTheTrueScene) {
  const std::vector<std::string> scenes{"cave1",  "cave2",  "industry2", "mine",   "sewer1",
                                        "sewer2", "sewer3", "sewer4",    "sewer5", "sewer6"};
  std::mt19937_64 rng(18);
  std::vector<RealisticCase> cases;
  for (int i = 0; i < 20; ++i) {
    const std::string& name = scenes[rng() % scenes.size()];
    const int pairs = static_cast<int>(MakeScene(name, SceneOptions(), 1).pairs.size());
    cases.push_back({name, 1, static_cast<int>(rng() % pairs), static_cast<int>(rng() % 3),
                     AlternatePolicy(i)});
  }
  FlyRealisticChecked(UnderSanitizers(cases), 10.0, "disaster");
}

}  // namespace
}  // namespace arcnav
