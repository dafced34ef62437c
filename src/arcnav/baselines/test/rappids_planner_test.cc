#include "arcnav/baselines/rappids_planner.h"

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "arcnav/baselines/test/rappids_test_scene.h"
#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {
namespace {

using test::CameraPose;

DepthFrame EmptyFrame(const FlatState& ref, TimeNs t_ns) {
  DepthFrame f;
  f.intrinsics = test::SmallCamera();  // same field of view as the D455, 1/16 the pixels
  f.stamp_ns = t_ns;
  f.X_WC = CameraPose(ref.p_W, ref.yaw);
  f.depth_m.assign(static_cast<std::size_t>(f.intrinsics.width_px) * f.intrinsics.height_px, 0.0f);
  return f;
}

struct Flight {
  double mean_speed = 0.0;  // over the cruise window
  double max_speed = 0.0;
  double final_distance = 0.0;
  int committed = 0, rounds = 0;
  bool goal_reached = false;
};

// Flies the reference with perfect tracking in an empty scene (camera on the reference).
Flight FlyOpenField(const RappidsOptions& options, const Eigen::Vector3d& goal, double duration_s,
                    double cruise_from_s, double cruise_to_s) {
  RappidsPlanner planner(options);
  const Eigen::Vector3d start(0, 0, 1.5);
  planner.Reset(FlatState::Hover(start, 0.0), 0);
  planner.SetGoal(goal);
  Flight fl;
  double sum = 0.0;
  int n = 0;
  for (TimeNs t = 0; ToSeconds(t) < duration_s; t += planner.period_ns()) {
    const FlatState ref = planner.Reference(t);
    planner.AddDepthFrame(EmptyFrame(ref, t));
    const PlanDiagnostics d = planner.Plan(t);
    ++fl.rounds;
    fl.committed += d.status == PlanStatus::kCommitted;
    fl.goal_reached |= d.status == PlanStatus::kGoalReached;
    // The committed trajectory always ends at rest.
    const FlatState end = planner.committed().Evaluate(planner.committed().duration_s());
    EXPECT_LT(end.v_W.norm(), 1e-6);
    EXPECT_LT(end.a_W.norm(), 1e-6);
    const double speed = ref.v_W.norm();
    fl.max_speed = std::max(fl.max_speed, speed);
    if (ToSeconds(t) >= cruise_from_s && ToSeconds(t) <= cruise_to_s) {
      sum += speed;
      ++n;
    }
  }
  fl.mean_speed = n > 0 ? sum / n : 0.0;
  fl.final_distance = (planner.Reference(FromSeconds(duration_s)).p_W - goal).norm();
  return fl;
}

TEST(RappidsPlanner, OpenFieldReachesTheDesiredSpeed) {
  for (double v : {2.0, 3.0, 4.0, 5.0, 6.0}) {
    RappidsOptions o;
    o.speed_mps = v;
    o.budget_candidates = 300;
    const Flight fl = FlyOpenField(o, Eigen::Vector3d(200, 0, 1.5), 12.0, 6.0, 12.0);
    std::printf("desired %.1f m/s: cruise mean %.3f m/s, max %.3f m/s, committed %d/%d\n", v,
                fl.mean_speed, fl.max_speed, fl.committed, fl.rounds);
    EXPECT_NEAR(fl.mean_speed, v, 0.1 * v);
    EXPECT_LT(fl.max_speed, 1.1 * v);
    EXPECT_GT(fl.committed, fl.rounds * 9 / 10);
  }
}

TEST(RappidsPlanner, ArrivesAtTheGoalAndStops) {
  RappidsOptions o;
  o.speed_mps = 3.0;
  o.budget_candidates = 300;
  const Flight fl = FlyOpenField(o, Eigen::Vector3d(15, 4, 2.0), 20.0, 0.0, 20.0);
  std::printf("final distance to goal %.3f m, goal reached %d\n", fl.final_distance,
              fl.goal_reached);
  EXPECT_TRUE(fl.goal_reached);
  EXPECT_LT(fl.final_distance, o.goal_tolerance_m);
}

TEST(RappidsPlanner, WaitsForDataAndKeepsTheOldPlanWhenBlocked) {
  RappidsOptions o;
  o.budget_candidates = 200;
  RappidsPlanner planner(o);
  const Eigen::Vector3d start(0, 0, 1.5);
  planner.Reset(FlatState::Hover(start, 0.0), 0);
  EXPECT_EQ(planner.Plan(0).status, PlanStatus::kWaitingForData);
  planner.SetGoal(Eigen::Vector3d(30, 0, 1.5));
  EXPECT_EQ(planner.Plan(0).status, PlanStatus::kWaitingForData);
  EXPECT_EQ(planner.Reference(FromSeconds(3.0)).p_W, start);

  // A wall 1.2 m ahead: every candidate (depth >= 1.5 m) is blocked.
  test::SyntheticScene wall;
  wall.boxes.push_back({Eigen::Vector3d(1.2, -20, -20), Eigen::Vector3d(1.5, 20, 20)});
  const CameraIntrinsics k;
  planner.AddDepthFrame(test::Render(wall, k, CameraPose(start, 0.0), 0));
  const PlanDiagnostics d = planner.Plan(0);
  EXPECT_EQ(d.status, PlanStatus::kNoFeasiblePlan);
  EXPECT_EQ(d.candidates_evaluated, 200);
  EXPECT_EQ(d.feasible_count, 0);
  EXPECT_EQ(planner.Reference(FromSeconds(1.0)).p_W, start);

  // Open space: a plan toward the goal is committed and ends at rest.
  planner.AddDepthFrame(EmptyFrame(FlatState::Hover(start, 0.0), 1));
  const PlanDiagnostics ok = planner.Plan(1);
  EXPECT_EQ(ok.status, PlanStatus::kCommitted);
  EXPECT_GE(ok.feasible_count, 1);
  const FlatState end = planner.committed().Evaluate(1e9);
  EXPECT_GT(end.p_W.x(), start.x() + 1.0);
  EXPECT_LT(end.v_W.norm(), 1e-9);
  EXPECT_TRUE(planner.Reference(FromSeconds(0.5)).AllFinite());
}

TEST(RappidsPlanner, DeterministicForASeed) {
  test::SyntheticScene forest = test::Forest(5, 0.075, 1.0, 15.0, -8.0, 8.0, 1.5);
  const Eigen::Vector3d start(0, 0, 1.5);
  const DepthFrame frame = test::Render(forest, CameraIntrinsics{}, CameraPose(start, 0.0), 0);
  Eigen::Matrix<double, 3, 6> first;
  for (int rep = 0; rep < 2; ++rep) {
    RappidsPlanner planner(RappidsOptions{});
    planner.Reset(FlatState::Hover(start, 0.0), 0);
    planner.SetGoal(Eigen::Vector3d(70, 0, 1.5));
    planner.AddDepthFrame(frame);
    const PlanDiagnostics d = planner.Plan(0);
    ASSERT_EQ(d.status, PlanStatus::kCommitted);
    if (rep == 0) {
      first = planner.committed().coefficients();
    } else {
      EXPECT_EQ(planner.committed().coefficients(), first);
    }
  }
}

// Regression for the forest stall (docs/rappids.md): cruising, accelerating at 2 m/s², pitched
// 0.2 rad nose down as when accelerating, over the ground: at 2.5 m/s toward the default 3 m/s
// cap, and at 3 m/s (the original state of this test) toward a 3.5 m/s cap. (At the cap itself,
// accelerating, every candidate exceeds it, a state a capped reference never reaches.) With the
// old rules (a whole depth-monotonic section inside one pyramid, 1 m near field) nearly every
// round found nothing: at 1 m depth a 0.46 m sphere fills ±27° of the 59° image, and a level
// trajectory seen from a pitched camera leaves that window. The pyramid chain and the 1.25 m
// near field must commit here; the old rules find nothing even without the speed cap.
TEST(RappidsPlanner, CommitsWhenPitchedAtCruiseOverGround) {
  test::SyntheticScene ground;
  ground.ground = true;
  const Eigen::Vector3d p(0, 0, 1.5);
  Eigen::Isometry3d X_WC = CameraPose(p, 0.0);
  X_WC.linear() = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()).toRotationMatrix() *
                  X_WC.linear();  // nose down
  const DepthFrame frame = test::Render(ground, CameraIntrinsics{}, X_WC, 0);
  for (const auto& [speed, command] : {std::pair{2.5, 3.0}, std::pair{3.0, 3.5}}) {
    FlatState start = FlatState::Hover(p, 0.0);
    start.v_W = Eigen::Vector3d(speed, 0, 0);
    start.a_W = Eigen::Vector3d(2.0, 0, 0);
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
      const auto plan_once = [&](RappidsPlanner* planner) {
        planner->Reset(start, 0);
        planner->SetGoal(Eigen::Vector3d(70, 0, 1.5));
        planner->AddDepthFrame(frame);
        return planner->Plan(0);
      };
      RappidsOptions o;
      o.seed = seed;
      o.speed_mps = command;
      o.budget_candidates = 300;
      RappidsPlanner planner(o);
      const PlanDiagnostics d = plan_once(&planner);
      EXPECT_EQ(d.status, PlanStatus::kCommitted) << speed << " m/s, seed " << seed;
      RappidsOptions old = o;
      old.collision.min_collision_distance_m = 1.0;
      old.collision.max_pyramids_per_section = 1;
      old.max_speed_ratio = 10.0;  // no cap: only the geometry rejects
      RappidsPlanner old_planner(old);
      const PlanDiagnostics od = plan_once(&old_planner);
      EXPECT_EQ(od.status, PlanStatus::kNoFeasiblePlan) << speed << " m/s, seed " << seed;
      std::printf("%.1f m/s, seed %d: checked %d (old rules: %s after %d)\n", speed,
                  static_cast<int>(seed), planner.last_stats().candidates_checked,
                  od.status == PlanStatus::kCommitted ? "committed" : "nothing",
                  old_planner.last_stats().candidates_checked);
    }
  }
}

// Planning from a moving state (a hand-over in flight, DESIGN §6): Reset() with a moving state
// continues it (a stop from that state until the first round), and every round plans from the
// reference at its time, so the reference stays continuous in position, velocity and
// acceleration across every commit (Mueller's primitive fixes exactly those at its start).
// Random start states (seeded), perfect tracking in the open field.
TEST(RappidsPlanner, PlansFromAMovingStateContinuously) {
  std::mt19937_64 rng(19);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto expect_same = [](const FlatState& a, const FlatState& b, const std::string& what) {
    EXPECT_LT((a.p_W - b.p_W).norm(), 1e-9) << what;
    EXPECT_LT((a.v_W - b.v_W).norm(), 1e-9) << what;
    EXPECT_LT((a.a_W - b.a_W).norm(), 1e-8) << what;
  };
  int rounds = 0, committed = 0;
  for (int trial = 0; trial < 20; ++trial) {
    RappidsOptions o;
    o.speed_mps = 3.0;
    o.budget_candidates = 300;
    o.seed = static_cast<std::uint64_t>(trial) + 1;
    RappidsPlanner planner(o);
    const double yaw = 0.5 * u(rng);
    const double heading = yaw + 0.3 * u(rng);
    const double speed = 2.0 + 1.0 * u(rng);  // [1, 3] m/s, up to the cap
    FlatState start = FlatState::Hover(Eigen::Vector3d(0, 0, 1.5), yaw);
    start.v_W = Eigen::Vector3d(speed * std::cos(heading), speed * std::sin(heading), 0.3 * u(rng));
    start.a_W = Eigen::Vector3d(2.0 * u(rng), 2.0 * u(rng), 1.0 * u(rng));
    const TimeNs t0 = FromSeconds(1.0);
    planner.Reset(start, t0);
    const std::string tag = "trial " + std::to_string(trial);
    expect_same(planner.Reference(t0), start, tag + ": after Reset");
    const FlatState rest = planner.committed().Evaluate(planner.committed().duration_s());
    EXPECT_LT(rest.v_W.norm(), 1e-9) << tag;
    EXPECT_LT(rest.a_W.norm(), 1e-9) << tag;
    EXPECT_EQ(CheckInputFeasibility(planner.committed(), o.limits), InputFeasibility::kFeasible)
        << tag;
    planner.SetGoal(start.p_W + 60.0 * Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0.0));
    for (int k = 0; k < 12; ++k) {
      const TimeNs t = t0 + k * planner.period_ns();
      const FlatState before = planner.Reference(t);
      planner.AddDepthFrame(EmptyFrame(before, t));
      const PlanDiagnostics d = planner.Plan(t);
      const std::string round = tag + ", round " + std::to_string(k);
      expect_same(planner.last_round().takeover, before, round + ": takeover");
      expect_same(planner.Reference(t), before, round + ": across the commit");
      ++rounds;
      if (k == 0) {
        EXPECT_EQ(d.status, PlanStatus::kCommitted) << round;
      }
      if (d.status != PlanStatus::kCommitted) continue;
      ++committed;
      // The commit starts at the round's time, ends at rest, and keeps the speed cap (or the
      // start speed, when that is higher).
      EXPECT_LE(MaximumSpeed(planner.committed()),
                std::max(o.max_speed_ratio * o.speed_mps, before.v_W.norm()) + 1e-6)
          << round;
      const FlatState end = planner.committed().Evaluate(planner.committed().duration_s());
      EXPECT_LT(end.v_W.norm(), 1e-9) << round;
    }
  }
  std::printf("moving starts: %d committed of %d rounds\n", committed, rounds);
  EXPECT_GE(committed, rounds * 9 / 10);
}

// The round examines candidates in increasing cost and stops at the first that passes every
// test; each examined candidate is counted once, by the first test it failed, and only those
// that pass the two cheap tests (speed, end point) get Mueller's input test and the pyramid
// walk. In flight (2.8 m/s) over forests (seeded).
TEST(RappidsPlanner, ExaminesInCostOrderAndCountsEachRejectionOnce) {
  long long examined = 0, full = 0, cheap = 0;
  int committed = 0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    const test::SyntheticScene forest = test::Forest(seed, 0.1, 0.5, 30.0, -15.0, 15.0, 1.5);
    const Eigen::Vector3d p(0, 0, 1.5);
    FlatState start = FlatState::Hover(p, 0.0);
    start.v_W = Eigen::Vector3d(2.8, 0.2, 0.0);
    start.a_W = Eigen::Vector3d(0.5, -0.3, 0.0);
    RappidsOptions o;
    o.seed = seed;
    o.budget_candidates = 1000;
    RappidsPlanner planner(o);
    planner.KeepRoundDetails(true);
    planner.Reset(start, 0);
    planner.SetGoal(Eigen::Vector3d(70, 0, 1.5));
    const DepthFrame frame = test::Render(forest, CameraIntrinsics{}, CameraPose(p, 0.0), 0);
    planner.AddDepthFrame(frame);
    const PlanDiagnostics d = planner.Plan(0);
    const RoundView& view = planner.last_round();
    const RappidsRoundStats& st = planner.last_stats();
    const std::vector<CandidateView>& in_order = planner.examined();
    const std::string tag = "seed " + std::to_string(seed);
    ASSERT_EQ(static_cast<int>(in_order.size()), st.candidates_checked) << tag;
    const bool ok = d.status == PlanStatus::kCommitted;
    // The generic view: the committed trajectory only.
    ASSERT_EQ(view.candidates.size(), ok ? 1u : 0u) << tag;
    EXPECT_EQ(view.chosen, ok ? 0 : -1) << tag;
    const int chosen = ok ? st.candidates_checked - 1 : -1;
    if (ok) {
      EXPECT_EQ(view.candidates[0].trajectory, in_order.back().trajectory) << tag;
    }
    int limits = 0, collision = 0, unknown = 0;
    const double cap = o.max_speed_ratio * o.speed_mps;
    for (std::size_t i = 0; i < in_order.size(); ++i) {
      const CandidateView& c = in_order[i];
      if (i > 0) {
        EXPECT_GE(c.cost, in_order[i - 1].cost) << tag << ", candidate " << i;
      }
      const auto& tr = dynamic_cast<const MuellerTrajectory&>(*c.trajectory);
      if (static_cast<int>(i) == chosen) {
        EXPECT_EQ(c.verdict, CandidateVerdict::kFeasible) << tag;
        EXPECT_LE(MaximumSpeed(tr), cap + 1e-6) << tag;
        EXPECT_EQ(CheckInputFeasibility(tr, o.limits), InputFeasibility::kFeasible) << tag;
        continue;
      }
      EXPECT_NE(c.verdict, CandidateVerdict::kFeasible) << tag << ", candidate " << i;
      limits += c.verdict == CandidateVerdict::kLimits;
      collision += c.verdict == CandidateVerdict::kCollision;
      unknown += c.verdict == CandidateVerdict::kUnknown;
      // A candidate rejected by its limits is too fast or fails Mueller's test.
      if (c.verdict == CandidateVerdict::kLimits) {
        EXPECT_TRUE(MaximumSpeed(tr) > cap - 1e-9 ||
                    CheckInputFeasibility(tr, o.limits) != InputFeasibility::kFeasible)
            << tag << ", candidate " << i;
      }
    }
    EXPECT_EQ(limits, st.speed_rejected + st.input_infeasible) << tag;
    EXPECT_EQ(collision, st.collision_blocked) << tag;
    EXPECT_EQ(unknown, st.outside_view) << tag;
    EXPECT_EQ(st.candidates_checked, st.speed_rejected + st.input_infeasible +
                                         st.collision_blocked + st.outside_view + (ok ? 1 : 0))
        << tag;
    EXPECT_EQ(st.full_checks, st.candidates_checked - st.speed_rejected - st.end_point_blocked)
        << tag;
    EXPECT_EQ(view.count_limits, limits) << tag;
    std::printf("%s: %s, examined %d: speed %d, end point %d, input %d, walk %d\n", tag.c_str(),
                ok ? "committed" : "nothing", st.candidates_checked, st.speed_rejected,
                st.end_point_blocked, st.input_infeasible,
                st.full_checks - st.input_infeasible - (ok ? 1 : 0));
    committed += ok;
    examined += st.candidates_checked;
    full += st.full_checks;
    cheap += st.speed_rejected + st.end_point_blocked;
  }
  std::printf("8 rounds: %d committed, %lld examined, %lld got the input test and the walk\n",
              committed, examined, full);
  EXPECT_GE(committed, 7);  // a trunk may block a whole view (seed 6)
  // The cheap tests take most of the rejections, also in a round that finds nothing.
  EXPECT_GT(2 * cheap, examined - committed);
}

TEST(RappidsPlanner, OptionsRoundTripAndValidate) {
  const YAML::Node file = LoadYamlFile(std::string(ARCNAV_SOURCE_DIR) + "/config/rappids.yaml");
  const RappidsOptions loaded = LoadOptions<RappidsOptions>(file["rappids"], "rappids");
  const RappidsOptions defaults;
  EXPECT_EQ(CanonicalYaml(SaveOptions(loaded)), CanonicalYaml(SaveOptions(defaults)));
  EXPECT_DOUBLE_EQ(defaults.collision.r_plan_m, 0.46);
  EXPECT_DOUBLE_EQ(defaults.vehicle_radius_m, 0.3);  // vehicle.radius_m, set by the factory
  EXPECT_DOUBLE_EQ(defaults.limits.thrust_max_mps2, 30.0);
  EXPECT_DOUBLE_EQ(defaults.limits.body_rate_max_radps, 20.0);
  auto error_of = [](const std::string& text) -> std::string {
    try {
      LoadOptions<RappidsOptions>(ParseYaml(text, "t"), "rappids");
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error_of("budget_candidates: 0").find("rappids.budget_candidates"), std::string::npos);
  EXPECT_NE(error_of("collision: {r_plan_m: 0.1}").find("rappids.collision.r_plan_m"),
            std::string::npos);
  EXPECT_NE(error_of("bogus: 1").find("bogus"), std::string::npos);
  EXPECT_NE(error_of("depth_min_m: 0.5").find("rappids.depth_min_m"), std::string::npos);
  RappidsPlanner planner;
  EXPECT_THROW(planner.SetGoal(Eigen::Vector3d(NAN, 0, 0)), InputError);
  DepthFrame bad;
  bad.depth_m.resize(3);
  EXPECT_THROW(planner.AddDepthFrame(bad), InputError);
}

}  // namespace
}  // namespace arcnav
