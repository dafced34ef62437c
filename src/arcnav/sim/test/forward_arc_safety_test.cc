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
// t_k to t_k + t_p was committed by the round before.

#include <cstdlib>
#include <sstream>

#include <gtest/gtest.h>

#include "arcnav/planning/forward_arc_planner.h"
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
  double At(double ts, double t_k, const ForwardArcRound& round) const {
    return ts < t_k + period_s_ - 1e-9 ? previous_ : round.collision_radius_m;
  }
  void Committed(const ForwardArcRound& round) { previous_ = round.collision_radius_m; }

 private:
  double period_s_;
  double previous_;
};

TEST(ForwardArcSafety, CommittedScheduleEndsAtRestAndKeepsClearOfTheScene) {
  ForwardArcOptions options;
  const double delta = options.library.sample_spacing_m / 2.0 + 0.001 + 0.034;
  SceneOptions scene_options;
  scene_options.forest.density_per_m2 = 0.1;
  scene_options.forest.goal_distance_m = 25.0;
  scene_options.forest.length_m = 35.0;
  scene_options.forest.width_m = 30.0;
  scene_options.forest.pair_spread_m = 20.0;

  int rounds_checked = 0, commits = 0, narrow_commits = 0, successes = 0, flights = 0;
  std::vector<Violation> violations;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const SceneInstance instance = MakeScene("forest", scene_options, seed);
    for (int pair : {1, 4, 7}) {
      ForwardArcPlanner planner(options);
      VerifiedRadius radius(options);
      TrialSetup setup;
      setup.scene = &instance.scene;
      setup.start_W = instance.pairs[pair].start_W;
      setup.start_yaw_rad = instance.pairs[pair].start_yaw_rad;
      setup.goal_W = instance.pairs[pair].goal_W;
      setup.speed_mps = options.library.speed_mps;
      TrialObservers observers;
      observers.on_round = [&](TimeNs t, const PlanDiagnostics& d) {
        ++rounds_checked;
        const Schedule& schedule = planner.schedule();
        ASSERT_TRUE(schedule.EndsAtRest()) << "round at " << ToSeconds(t);
        if (d.status != PlanStatus::kCommitted) return;
        ++commits;
        const ForwardArcRound& round = planner.last_round();
        narrow_commits += round.narrow ? 1 : 0;
        const double t_k = ToSeconds(t);
        for (double ts = t_k; ts <= schedule.end_time_s() + 1e-9; ts += 0.01) {
          const double clearance = instance.scene.DistanceToSurface(schedule.Evaluate(ts).p_W);
          const double r_coll = radius.At(ts, t_k, round);
          if (clearance < r_coll - delta) violations.push_back({t_k, ts, clearance, r_coll});
        }
        radius.Committed(round);
      };
      const TrialResult r = RunTrial(setup, &planner, TrialOptions(), observers);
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
  EXPECT_TRUE(violations.empty()) << violations.size() << " violating samples";
  EXPECT_GT(commits, 200);
  EXPECT_GE(successes, flights - 1);
  std::printf(
      "safety: %d flights, %d successes, %d rounds, %d commits (%d narrow), %zu violations\n",
      flights, successes, rounds_checked, commits, narrow_commits, violations.size());
}

// The same invariant in the enclosed mesh scenes of the disaster suite (low ceilings, walls
// beside the camera: the ±29.5° vertical field of view leaves the ceiling out of view near the
// vehicle), on seeded trials that collided before the view margin lost its fallback.
// ARCNAV_SAFETY_CASES="scene pair run;..." replaces the list (diagnosis).
TEST(ForwardArcSafety, DisasterScenesCommittedScheduleKeepsClearOfTheScene) {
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
  int commits = 0, narrow_commits = 0, flights = 0;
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
    // ARCNAV_SAFETY_SET="section.key=value" overrides one option (diagnosis).
    if (const char* set = std::getenv("ARCNAV_SAFETY_SET")) ApplyOverride(&config, set);
    request.config = config;
    VerifiedRadius radius(options);
    TrialObservers observers;
    observers.on_planner = [&](TimeNs t, const Planner& p) {
      const auto& planner = dynamic_cast<const ForwardArcPlanner&>(p);
      const Schedule& schedule = planner.schedule();
      ASSERT_TRUE(schedule.EndsAtRest()) << name << " round at " << ToSeconds(t);
      const ForwardArcRound& round = planner.last_round();
      if (round.chosen < 0) return;
      ++commits;
      narrow_commits += round.narrow ? 1 : 0;
      const double t_k = ToSeconds(t);
      for (double ts = t_k; ts <= schedule.end_time_s() + 1e-9; ts += 0.01) {
        const Eigen::Vector3d p_W = schedule.Evaluate(ts).p_W;
        const double clearance = instance.scene.DistanceToSurface(p_W);
        const double r_coll = radius.At(ts, t_k, round);
        if (clearance < r_coll - delta) {
          violations.push_back({t_k, ts, clearance, r_coll});
          if (std::getenv("ARCNAV_SAFETY_CASES") != nullptr) {
            const DepthHistory& h = planner.history();
            const QueryResult q = h.Query(p_W, r_coll);
            std::printf(
                "%s %d %d: t_k %.3f ts %.3f clearance %.3f p %.2f %.2f %.2f status %s "
                "frame %d nearest %.3f\n",
                name.c_str(), pair, run, t_k, ts, clearance, p_W.x(), p_W.y(), p_W.z(),
                ToString(q.status), q.frame_index, q.nearest_distance_m);
            if (q.frame_index >= 0) {
              const Eigen::Vector3d p_C = h.X_WC(q.frame_index).inverse() * p_W;
              std::printf(
                  "   p_C %.2f %.2f %.2f |p_C| %.2f, frames %d, round collisions %d "
                  "unknown %d recovery %d\n",
                  p_C.x(), p_C.y(), p_C.z(), p_C.norm(), h.size(), round.count_collision,
                  round.count_unknown, round.recovery_turn ? 1 : 0);
            }
          }
          break;
        }
      }
      radius.Committed(round);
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
  EXPECT_TRUE(violations.empty()) << violations.size() << " violating rounds";
  EXPECT_GT(commits, 100);
  std::printf("disaster safety: %d flights, %d commits (%d narrow), %zu violations\n", flights,
              commits, narrow_commits, violations.size());
}

}  // namespace
}  // namespace arcnav
