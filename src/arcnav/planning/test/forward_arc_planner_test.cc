#include "arcnav/planning/forward_arc_planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/perception/test/analytic_scene.h"
#include "arcnav/primitives/library.h"
#include "arcnav/primitives/stop.h"

namespace arcnav {
namespace {

using test::AnalyticScene;
using test::CameraPose;

const Eigen::Vector3d kStart(0, 0, 1.5);

DepthFrame Frame(const AnalyticScene& scene, TimeNs t, const Eigen::Vector3d& p = kStart,
                 double yaw = 0.0) {
  return scene.Render(CameraIntrinsics(), CameraPose(p, yaw, 0.0), t);
}

// The arc command of a round's candidate (Forward-Arc's candidates are its primitives).
ArcCommand CommandOf(const CandidateView& c) {
  const auto* arc = dynamic_cast<const ForwardArcPrimitive*>(c.trajectory.get());
  EXPECT_NE(arc, nullptr);
  return arc != nullptr ? arc->command() : ArcCommand{};
}

AnalyticScene Ground() {
  AnalyticScene s;
  s.ground_z_m = 0.0;
  return s;
}

const Eigen::Vector3d kGoalAhead(30, 0, 1.5);

// A planner at rest at kStart heading along x, its goal `goal`, after one round at the time of
// the last of `frames` (round details kept).
struct OneRound {
  std::unique_ptr<ForwardArcPlanner> planner;
  PlanDiagnostics d;
  const RoundView& round() const { return planner->last_round(); }
};
OneRound PlanOnce(const ForwardArcOptions& options, const std::vector<DepthFrame>& frames,
                  const Eigen::Vector3d& goal = kGoalAhead) {
  OneRound r{std::make_unique<ForwardArcPlanner>(options), {}};
  r.planner->KeepRoundDetails(true);
  r.planner->Reset(FlatState::Hover(kStart, 0.0), 0);
  r.planner->SetGoal(goal);
  for (const DepthFrame& frame : frames) r.planner->AddDepthFrame(frame);
  r.d = r.planner->Plan(frames.back().stamp_ns);
  return r;
}

TEST(ForwardArcPlanner, WaitsForDataAndHoldsTheStart) {
  ForwardArcPlanner planner;
  planner.Reset(FlatState::Hover(kStart, 0.3), 0);
  EXPECT_EQ(planner.Plan(0).status, PlanStatus::kWaitingForData);
  planner.SetGoal({20, 0, 1.5});
  EXPECT_EQ(planner.Plan(0).status, PlanStatus::kWaitingForData);
  const FlatState ref = planner.Reference(FromSeconds(5.0));
  EXPECT_EQ(ref.p_W, kStart);
  EXPECT_DOUBLE_EQ(ref.yaw, 0.3);
  EXPECT_TRUE(planner.schedule().EndsAtRest());
}

TEST(ForwardArcPlanner, OpenFieldCommitsTheStraightArcTowardTheGoal) {
  ForwardArcOptions options;
  const auto [planner, d] = PlanOnce(options, {Frame(Ground(), 0)});
  ASSERT_EQ(d.status, PlanStatus::kCommitted);
  EXPECT_EQ(d.candidates_evaluated, options.library.omega_count);
  // From one frame, the sharper arcs leave the 90° field of view (with the r_coll view
  // margin, and no NanoMap fallback beyond the near field): unknown, not feasible.
  const auto& round = planner->last_round();
  EXPECT_GE(d.feasible_count, 3);
  EXPECT_EQ(round.count_unknown, options.library.omega_count - d.feasible_count);
  ASSERT_EQ(round.chosen, d.chosen_index);
  ASSERT_EQ(static_cast<int>(round.candidates.size()), options.library.omega_count);
  EXPECT_EQ(CommandOf(round.candidates[round.chosen]).omega_radps, 0.0);
  EXPECT_EQ(round.candidates[round.chosen].verdict, CandidateVerdict::kFeasible);
  EXPECT_TRUE(round.committed);
  EXPECT_EQ(round.pass, "nominal");
  EXPECT_DOUBLE_EQ(round.verified_radius_m, options.collision_radius_m);
  EXPECT_EQ(round.diagnostics.status, PlanStatus::kCommitted);
  EXPECT_GE(round.diagnostics.compute_ms, 0.0);
  ASSERT_TRUE(round.rest_time_s.has_value());
  EXPECT_DOUBLE_EQ(*round.rest_time_s, planner->schedule().end_time_s());
  EXPECT_GT(d.queries, 15 * 10);
  EXPECT_TRUE(planner->schedule().EndsAtRest());
  // The reference holds the start for one period, flies the primitive for one period, then
  // runs its stop (nothing was re-committed): it moves straight toward the goal and rests.
  EXPECT_NEAR((planner->Reference(FromSeconds(options.period_s)).p_W - kStart).norm(), 0.0, 1e-9);
  const FlatState moving = planner->Reference(FromSeconds(2.0 * options.period_s));
  EXPECT_GT(moving.v_W.x(), 0.0);
  const FlatState end = planner->Reference(FromSeconds(planner->schedule().end_time_s()));
  EXPECT_GT(end.p_W.x(), kStart.x());
  EXPECT_NEAR(end.p_W.y(), 0.0, 1e-9);
  EXPECT_NEAR(end.v_W.norm(), 0.0, 1e-9);
}

TEST(ForwardArcPlanner, WallAheadLeavesTheScheduleAndReportsNoFeasiblePlan) {
  AnalyticScene wall = Ground();
  wall.boxes.push_back({Eigen::Vector3d(2.0, -50, -1), Eigen::Vector3d(3.0, 50, 20)});
  ForwardArcOptions options;
  options.recovery_yaw_rate_radps = 0.0;  // the paper's behaviour: nothing is committed
  options.narrow.enabled = false;         // (the slow pass would creep up to 0.45 m of the wall)
  const auto [planner, d] = PlanOnce(options, {Frame(wall, 0)});
  EXPECT_EQ(d.status, PlanStatus::kNoFeasiblePlan);
  EXPECT_EQ(d.feasible_count, 0);
  EXPECT_EQ(planner->last_round().count_collision + planner->last_round().count_unknown,
            options.library.omega_count);
  EXPECT_EQ(planner->schedule().commit_count(), 0);
  EXPECT_FALSE(planner->last_round().committed);
  EXPECT_EQ(d.reason, "nothing feasible");
  EXPECT_EQ(planner->Reference(FromSeconds(3.0)).p_W, kStart);
}

// A vehicle at rest just inside r_coll (0.6 m) of a wall it saw on its way in, heading away
// from it, the goal ahead: every primitive starts inside the radius. Within the pin tolerance
// (pin_tolerance_m, 2 cm; up to the narrow pass's speed pin_tolerance_slow_m, 10 cm) the round
// plans at the largest radius the takeover state is free at, so the arcs that lead away are
// feasible and nothing committed comes nearer the wall; deeper inside, or with the tolerances off,
// nothing is feasible (the vehicle stays pinned).
RoundView PlanInFrontOfAWallBehind(double wall_gap_m, double pin_tolerance_m,
                                   double pin_tolerance_slow_m) {
  AnalyticScene wall = Ground();
  wall.boxes.push_back(
      {Eigen::Vector3d(-wall_gap_m - 1.0, -50, -1), Eigen::Vector3d(-wall_gap_m, 50, 20)});
  ForwardArcOptions options;
  options.narrow.enabled = false;
  options.recovery_yaw_rate_radps = 0.0;
  options.pin_tolerance_m = pin_tolerance_m;
  options.pin_tolerance_slow_m = pin_tolerance_slow_m;
  return PlanOnce(options, {Frame(wall, 0, kStart, M_PI),    // looking back at the wall
                            Frame(wall, FromSeconds(0.4))})  // and ahead
      .round();
}

TEST(ForwardArcPlanner, AVehicleAtRestJustInsideTheRadiusLeadsAwayFromTheSurface) {
  const double r_coll = ForwardArcOptions().collision_radius_m;
  const double tolerance = ForwardArcOptions().pin_tolerance_m;
  const double at_rest = ForwardArcOptions().pin_tolerance_slow_m;
  ASSERT_GT(tolerance, 0.01);
  ASSERT_GT(at_rest, 0.06);
  // The wall's face 1 cm inside r_coll (either tolerance), and 6 cm inside (the slow one only).
  for (const double depth : {0.01, 0.06}) {
    SCOPED_TRACE(depth);
    const double gap = r_coll - depth;
    const RoundView round = PlanInFrontOfAWallBehind(gap, tolerance, at_rest);
    ASSERT_EQ(round.diagnostics.status, PlanStatus::kCommitted) << round.diagnostics.reason;
    // Verified at the largest radius the takeover state is free at: under the wall's distance
    // (the depth samples lie on its face), within the tolerance of r_coll.
    EXPECT_LT(round.verified_radius_m, gap + 1e-3);
    EXPECT_GE(round.verified_radius_m, r_coll - at_rest);
    ASSERT_GE(round.chosen, 0);
    const CandidateView& chosen = round.candidates[round.chosen];
    ASSERT_NE(chosen.stop, nullptr);
    for (const Trajectory* part : {chosen.trajectory.get(), chosen.stop.get()}) {
      for (double t = 0.0; t <= part->duration_s(); t += 0.01) {
        EXPECT_GE(part->Evaluate(t).p_W.x() + gap, round.verified_radius_m - 1e-9) << t << " s";
      }
    }
    EXPECT_GT(chosen.trajectory->Evaluate(chosen.trajectory->duration_s()).p_W.x(), 2.0);
    // Pinned with both tolerances off.
    EXPECT_EQ(PlanInFrontOfAWallBehind(gap, 0.0, 0.0).diagnostics.status,
              PlanStatus::kNoFeasiblePlan);
  }
  // 6 cm inside needs the tolerance at rest; 15 cm inside is pinned.
  EXPECT_EQ(PlanInFrontOfAWallBehind(r_coll - 0.06, tolerance, 0.0).diagnostics.status,
            PlanStatus::kNoFeasiblePlan);
  EXPECT_EQ(PlanInFrontOfAWallBehind(r_coll - 0.15, tolerance, at_rest).diagnostics.status,
            PlanStatus::kNoFeasiblePlan);
}

// The same vehicle 6 cm inside the radius, flown on with perfect tracking: it sets off, and
// every round after the start commits too (the tolerance holds while it leaves slowly; a rule
// for rest alone found it pinned again one round in, and the rounds alternated between a start
// and a stop) until it is out of the radius and flies at it again.
TEST(ForwardArcPlanner, AVehicleLeavingFromInsideTheRadiusKeepsGoing) {
  const ForwardArcOptions defaults;
  const double r_coll = defaults.collision_radius_m, gap = r_coll - 0.06;
  AnalyticScene wall = Ground();
  wall.boxes.push_back({Eigen::Vector3d(-gap - 1.0, -50, -1), Eigen::Vector3d(-gap, 50, 20)});
  ForwardArcOptions options;
  options.narrow.enabled = false;
  options.recovery_yaw_rate_radps = 0.0;
  ForwardArcPlanner planner(options);
  planner.Reset(FlatState::Hover(kStart, 0.0), 0);
  planner.SetGoal(kGoalAhead);
  planner.AddDepthFrame(Frame(wall, 0, kStart, M_PI));  // looking back at the wall
  const double t_p = options.period_s;
  bool out = false;
  for (int k = 0; k < 36 && !out; ++k) {  // 3 s
    const TimeNs t = FromSeconds(0.4 + k * t_p);
    const FlatState now = planner.Reference(t);
    planner.AddDepthFrame(Frame(wall, t, now.p_W, now.yaw));
    const PlanDiagnostics d = planner.Plan(t);
    ASSERT_EQ(d.status, PlanStatus::kCommitted) << k << ": " << d.reason;
    const double verified = planner.last_round().verified_radius_m;
    EXPECT_GE(verified, r_coll - defaults.pin_tolerance_slow_m) << k;
    out = verified == r_coll;
    if (!out) {  // still inside: it leaves no faster than the slow tolerance holds
      EXPECT_LE(planner.last_round().takeover.v_W.norm(), options.narrow.speed_mps) << k;
    }
  }
  EXPECT_TRUE(out) << "the vehicle should have left the radius";
}

TEST(ForwardArcPlanner, RecoveryTurnsInPlaceTowardTheGoalSide) {
  // 1.2 m ahead: even the slow narrow-passage arcs (1 m in 2 s, 0.45 m radius) reach the wall.
  AnalyticScene wall = Ground();
  wall.boxes.push_back({Eigen::Vector3d(1.2, -50, -1), Eigen::Vector3d(3.0, 50, 20)});
  ForwardArcPlanner planner;  // recovery on by default
  planner.Reset(FlatState::Hover(kStart, 0.0), 0);
  planner.SetGoal({30, 10, 1.5});  // to the left: turn counter-clockwise
  planner.AddDepthFrame(Frame(wall, 0));
  const PlanDiagnostics d = planner.Plan(0);
  // A turn in place is committed, and said so: its own status, not "no feasible plan".
  EXPECT_EQ(d.status, PlanStatus::kRecoveryTurn);
  EXPECT_TRUE(FoundNothingFeasible(d.status));
  EXPECT_EQ(d.feasible_count, 0);
  EXPECT_TRUE(planner.last_round().committed);
  EXPECT_EQ(planner.schedule().commit_count(), 1);
  // Nothing was committed before it: the reported radius is the nominal one.
  EXPECT_DOUBLE_EQ(planner.last_round().verified_radius_m, ForwardArcOptions().collision_radius_m);
  EXPECT_TRUE(planner.schedule().EndsAtRest());
  double max_offset = 0.0;
  for (double t = 0.0; t <= planner.schedule().end_time_s(); t += 0.01) {
    max_offset = std::max(max_offset, (planner.Reference(FromSeconds(t)).p_W - kStart).norm());
  }
  EXPECT_LT(max_offset, 1e-9);
  EXPECT_GT(planner.Reference(FromSeconds(planner.schedule().end_time_s())).yaw, 0.01);
  EXPECT_NEAR(planner.Reference(FromSeconds(30.0)).yaw_rate, 0.0, 1e-9);
}

// A vehicle that set off over open ground and then finds itself boxed in (walls 0.9 m away on
// all four sides: nothing is feasible in any direction, nor any path on the guidance map) runs out
// its stop and turns in place for good. Each round's turn takes over from the last one's, so the
// yaw rate stays at recovery_yaw_rate_radps, and a turn's translation is its start state's own
// stop, so what is left of the stop it came to rest on dies out on the spot. (A turn that blended
// that residue out over the library's 2 s built accelerations above the rest threshold: the rounds
// alternated between a turn and its stop, and in a forest the vehicle turned at 0.34 rad/s
// instead of 0.8 while its reference wandered 3 cm.)
TEST(ForwardArcPlanner, ATurnInPlaceGoesOnAtItsRateOnTheSpot) {
  AnalyticScene room = Ground();
  room.boxes.push_back({Eigen::Vector3d(0.9, -5, -1), Eigen::Vector3d(2.0, 5, 20)});
  room.boxes.push_back({Eigen::Vector3d(-2.0, -5, -1), Eigen::Vector3d(-0.9, 5, 20)});
  room.boxes.push_back({Eigen::Vector3d(-5, 0.9, -1), Eigen::Vector3d(5, 2.0, 20)});
  room.boxes.push_back({Eigen::Vector3d(-5, -2.0, -1), Eigen::Vector3d(5, -0.9, 20)});
  const ForwardArcOptions options;
  ASSERT_GT(options.recovery_yaw_rate_radps, 0.0);
  ForwardArcPlanner planner(options);
  planner.Reset(FlatState::Hover(kStart, 0.0), 0);
  planner.SetGoal(kGoalAhead);
  planner.AddDepthFrame(Frame(Ground(), 0));
  ASSERT_EQ(planner.Plan(0).status, PlanStatus::kCommitted);  // sets off
  const double t_p = options.period_s;
  constexpr int kRounds = 96;  // 8 s
  int first_turn = -1, turns = 0;
  double turned = 0.0, max_offset = 0.0, previous_yaw = 0.0;
  Eigen::Vector3d p_turn = kStart;
  for (int k = 1; k < kRounds; ++k) {
    const TimeNs t = FromSeconds(k * t_p);
    const FlatState now = planner.Reference(t);
    planner.AddDepthFrame(Frame(room, t, now.p_W, now.yaw));
    const bool turn = planner.Plan(t).status == PlanStatus::kRecoveryTurn;
    if (turn && first_turn < 0) {
      first_turn = k;
      p_turn = now.p_W;
      previous_yaw = now.yaw;
    }
    if (first_turn < 0) continue;
    turns += turn;
    for (int i = 1; i <= 10; ++i) {  // between this round and the next
      const FlatState s = planner.Reference(t + FromSeconds(0.1 * i * t_p));
      max_offset = std::max(max_offset, (s.p_W - p_turn).norm());
      turned += std::remainder(s.yaw - previous_yaw, 2.0 * M_PI);
      previous_yaw = s.yaw;
    }
  }
  ASSERT_GE(first_turn, 0);
  ASSERT_LT(first_turn, 24) << "the stop from setting off takes well under 2 s";
  const int rounds = kRounds - first_turn;
  // Every round from the first turn on, never one that lets the turn run out into its stop.
  EXPECT_EQ(turns, rounds);
  // At the rate once the 0.3 s ramp is done.
  EXPECT_GT(std::abs(turned), options.recovery_yaw_rate_radps * (rounds * t_p - 0.5));
  EXPECT_LT(max_offset, 2e-3);
}

TEST(ForwardArcPlanner, StopsAtTheGoal) {
  ForwardArcPlanner planner;
  planner.Reset(FlatState::Hover(kStart, 0.0), 0);
  planner.SetGoal(kStart + Eigen::Vector3d(0.5, 0, 0));
  planner.AddDepthFrame(Frame(Ground(), 0));
  EXPECT_EQ(planner.Plan(0).status, PlanStatus::kGoalReached);
  EXPECT_TRUE(planner.last_round().committed);  // the stop at the goal is a commit
  EXPECT_TRUE(planner.schedule().EndsAtRest());
  EXPECT_EQ(planner.Plan(FromSeconds(0.1)).status, PlanStatus::kGoalReached);
  EXPECT_FALSE(planner.last_round().committed);  // and only once
}

// Closed loop with perfect tracking over open ground: cruise at 5 m/s, then the goal moves to
// `ahead` m ahead and `side` m to the left — inside the 8.3 m turning radius of a 5 m/s
// library (a_lat = 3 m/s²). Returns the seconds from the move to kGoalReached (inf: never, 40 s).
// approach_min_speed_mps = 0 is the paper's fixed-speed library (no slow narrow pass, no
// recovery turn either).
double SecondsToReachAMovedGoal(double approach_min_speed_mps, double ahead, double side) {
  ForwardArcOptions options;
  options.library.speed_mps = 5.0;
  options.goal_approach_min_speed_mps = approach_min_speed_mps;
  options.narrow.enabled = approach_min_speed_mps > 0.0;
  if (approach_min_speed_mps == 0.0) options.recovery_yaw_rate_radps = 0.0;
  ForwardArcPlanner planner(options);
  planner.Reset(FlatState::Hover(kStart, 0.0), 0);
  planner.SetGoal({200, 0, 1.5});
  const AnalyticScene ground = Ground();
  double t_goal_moved = -1.0;
  for (int k = 0; k < 12 * 40; ++k) {
    const TimeNs t = FromSeconds(k * options.period_s);
    const FlatState r = planner.Reference(t);
    if (t_goal_moved < 0.0 && r.p_W.x() > 40.0) {
      EXPECT_NEAR(r.v_W.norm(), 5.0, 0.3);
      planner.SetGoal(r.p_W + Eigen::Vector3d(ahead, side, 0.0));
      t_goal_moved = ToSeconds(t);
    }
    planner.AddDepthFrame(Frame(ground, t, r.p_W, r.yaw));
    if (planner.Plan(t).status == PlanStatus::kGoalReached && t_goal_moved >= 0.0) {
      return ToSeconds(t) - t_goal_moved;
    }
  }
  return std::numeric_limits<double>::infinity();
}

TEST(ForwardArcPlanner, SlowsDownToReachAGoalInsideItsTurningCircle) {
  // Goals 1–6 m ahead and 2–6 m to the side of the 5 m/s vehicle: with the approach speed it
  // arrives within 6 s; the paper's fixed speed misses, circles once and arrives after 10 s or
  // more.
  for (const auto& [ahead, side] : {std::pair{1.0, 2.0}, {2.0, 4.0}, {4.0, 4.0}, {6.0, 6.0}}) {
    SCOPED_TRACE(::testing::Message() << "goal " << ahead << " m ahead, " << side << " m left");
    EXPECT_LT(SecondsToReachAMovedGoal(1.0, ahead, side), 6.0);
    EXPECT_GT(SecondsToReachAMovedGoal(0.0, ahead, side), 10.0);
  }
}

TEST(ForwardArcPlanner, RejectsBadInput) {
  ForwardArcPlanner planner;
  planner.Reset(FlatState::Hover(kStart, 0.0), 0);
  EXPECT_THROW(planner.SetGoal({std::nan(""), 0, 0}), InputError);
  planner.AddDepthFrame(Frame(Ground(), FromSeconds(1.0)));
  EXPECT_THROW(planner.AddDepthFrame(Frame(Ground(), FromSeconds(0.5))), InputError);
  Odometry odom;
  odom.stamp_ns = 10;
  planner.AddOdometry(odom);
  odom.stamp_ns = 5;
  EXPECT_THROW(planner.AddOdometry(odom), InputError);
  odom.stamp_ns = 20;
  odom.p_WB.x() = std::nan("");
  EXPECT_THROW(planner.AddOdometry(odom), InputError);
  FlatState bad = FlatState::Hover(kStart, 0.0);
  bad.v_W.y() = std::nan("");
  EXPECT_THROW(planner.Reset(bad, 0), InputError);
  // Rounds never go back in time; an empty or mis-sized frame is rejected, naming the planner.
  planner.Reset(FlatState::Hover(kStart, 0.0), 0);
  planner.Plan(FromSeconds(1.0));
  EXPECT_THROW(planner.Plan(FromSeconds(0.5)), InputError);
  DepthFrame empty = Frame(Ground(), FromSeconds(2.0));
  empty.depth_m.clear();
  try {
    planner.AddDepthFrame(empty);
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("forward_arc: depth frame rejected"));
  }
}

// Checking every primitive, checking until the first feasible one in cost order, and that
// with the cost-to-go computed only as the primitives' straight-line bounds come up (the
// default; a round that keeps its details costs every primitive first) choose the same
// primitive at the same cost, at fixed and at adaptive speed.
TEST(ForwardArcPlanner, CheckingOnlyUntilTheFirstFeasibleChoosesTheSamePrimitive) {
  std::mt19937_64 rng(20261214);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  int disagreements = 0, committed = 0, fallbacks = 0;
  for (int trial = 0; trial < 24; ++trial) {
    AnalyticScene scene = Ground();
    for (int k = 0; k < 12; ++k) {
      scene.cylinders.push_back({2.0 + 10.0 * uni(rng), -6.0 + 12.0 * uni(rng), 0.375, 8.0});
    }
    const Eigen::Vector3d goal(30.0, -10.0 + 20.0 * uni(rng), 1.5);
    ForwardArcOptions all, first;
    all.check_all_primitives = true;
    first.check_all_primitives = false;
    all.adaptive_speed.enabled = first.adaptive_speed.enabled = trial % 2 == 1;
    ForwardArcPlanner a(all), b(first), c(first);
    c.KeepRoundDetails(true);
    for (ForwardArcPlanner* p : {&a, &b, &c}) {
      p->Reset(FlatState::Hover(kStart, 0.0), 0);
      p->SetGoal(goal);
      p->AddDepthFrame(Frame(scene, 0));
    }
    const PlanDiagnostics da = a.Plan(0), db = b.Plan(0), dc = c.Plan(0);
    disagreements += da.chosen_index != db.chosen_index || dc.chosen_index != db.chosen_index;
    if (db.status == PlanStatus::kCommitted) {
      EXPECT_EQ(da.cost, db.cost);
      EXPECT_EQ(dc.cost, db.cost);
    }
    committed += da.status == PlanStatus::kCommitted ? 1 : 0;
    if (trial % 2 == 0) {
      // One level: the primitives checked are a subset of the library.
      EXPECT_LE(db.queries, da.queries);
    } else {
      // A level that follows a level with nothing feasible checks in the order of the bounds
      // and costs only the feasible primitives: it may check one that the cost order would not
      // have reached (847 queries against 800 in one trial), so only the choice is compared.
      fallbacks += db.reason.rfind("slower", 0) == 0 || db.reason.rfind("narrow", 0) == 0;
    }
  }
  EXPECT_EQ(disagreements, 0);
  EXPECT_GT(committed, 12);
  EXPECT_GT(fallbacks, 0);  // the check-first order is chosen from, too
}

// The check walks every 8th sample first: a pole that only the samples between two of them
// come within the radius of still makes the straight primitive a collision.
TEST(ForwardArcPlanner, APoleBetweenTheFirstPassesSamplesIsStillFound) {
  ForwardArcOptions options;
  options.narrow.enabled = false;
  options.recovery_yaw_rate_radps = 0.0;
  const double r = options.collision_radius_m;
  // The straight primitive's samples, as the round checks them (at rest: its whole duration,
  // the radius unpinned).
  const FlatState start = FlatState::Hover(kStart, 0.0);
  std::optional<ForwardArcPrimitive> straight;
  for (const auto& p : BuildLibrary(start, options.library)) {
    if (p.trajectory.command().omega_radps == 0.0) straight = p.trajectory;
  }
  ASSERT_TRUE(straight.has_value());
  std::vector<Eigen::Vector3d> samples;
  AppendSamplePositions(*straight, 0.0, straight->duration_s(), straight->SpeedBound_mps(),
                        options.library.sample_spacing_m, &samples);
  ASSERT_GT(samples.size(), 24u);
  // Beside the sample farthest from every first-pass sample (0, 8, 16, ...), its surface
  // 0.05 m inside the radius of that sample.
  std::size_t beside = 0;
  double farthest = 0.0;
  for (std::size_t i = 1; i < samples.size(); ++i) {
    double nearest = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < samples.size(); k += 8) {
      nearest = std::min(nearest, (samples[i] - samples[k]).norm());
    }
    if (nearest > farthest) {
      farthest = nearest;
      beside = i;
    }
  }
  ASSERT_NE(beside % 8, 0u);
  const double pole_r = 0.05;
  const Eigen::Vector3d c = samples[beside] + Eigen::Vector3d(0, r + pole_r - 0.05, 0);
  const auto surface = [&](const Eigen::Vector3d& q) { return (q - c).head<2>().norm() - pole_r; };
  for (std::size_t i = 0; i < samples.size(); i += 8) {
    ASSERT_GT(surface(samples[i]), r + 0.05) << "sample " << i << " of the first pass";
  }
  AnalyticScene scene = Ground();
  scene.cylinders.push_back({c.x(), c.y(), pole_r, 8.0});
  const auto [planner, d] = PlanOnce(options, {Frame(scene, 0)});
  const RoundView& round = planner->last_round();
  int checked = 0;
  for (const CandidateView& view : round.candidates) {
    if (CommandOf(view).omega_radps != 0.0) continue;
    ++checked;
    EXPECT_EQ(view.verdict, CandidateVerdict::kCollision);
  }
  EXPECT_EQ(checked, 1);
  // Without the pole it is feasible.
  const auto [open_planner, open_d] = PlanOnce(options, {Frame(Ground(), 0)});
  for (const CandidateView& view : open_planner->last_round().candidates) {
    if (CommandOf(view).omega_radps == 0.0) {
      EXPECT_EQ(view.verdict, CandidateVerdict::kFeasible);
    }
  }
}

// A slot 1.04 m wide (0.52 m from its centre line to each wall): nothing clears the nominal
// 0.6 m radius, so the paper's planner has nothing feasible; the narrow-passage pass flies it
// at 1 m/s with the 0.45 m radius, and every committed point keeps 0.45 m from the walls.
TEST(ForwardArcPlanner, NarrowPassageFliesASlotSlowerWithTheSmallerRadius) {
  AnalyticScene slot = Ground();
  slot.boxes.push_back({Eigen::Vector3d(0.6, 0.52, -1), Eigen::Vector3d(12.0, 3.0, 20)});
  slot.boxes.push_back({Eigen::Vector3d(0.6, -3.0, -1), Eigen::Vector3d(12.0, -0.52, 20)});
  const auto plan = [&](bool narrow) {
    ForwardArcOptions options;
    options.recovery_yaw_rate_radps = 0.0;
    options.narrow.enabled = narrow;
    return PlanOnce(options, {Frame(slot, 0)});
  };
  const auto [paper, d_paper] = plan(false);
  EXPECT_EQ(d_paper.status, PlanStatus::kNoFeasiblePlan);
  EXPECT_EQ(paper->last_round().pass, "nominal");
  EXPECT_GT(paper->last_round().count_collision, 0);

  const auto [narrow, d] = plan(true);
  ASSERT_EQ(d.status, PlanStatus::kCommitted);
  EXPECT_EQ(d.reason, "narrow pass");
  const RoundView& round = narrow->last_round();
  EXPECT_EQ(round.pass, "narrow");
  EXPECT_DOUBLE_EQ(round.verified_radius_m, 0.45);
  ASSERT_GE(round.chosen, 0);
  EXPECT_DOUBLE_EQ(CommandOf(round.candidates[round.chosen]).v_x_mps, 1.0);
  EXPECT_GT(d.candidates_evaluated, 15);  // both passes were checked
  EXPECT_TRUE(narrow->schedule().EndsAtRest());
  // The committed primitive and its stop, over their whole durations: slow, and 0.45 m clear.
  const CandidateView& rec = round.candidates[round.chosen];
  double min_wall = std::numeric_limits<double>::infinity(), max_speed = 0.0, max_x = 0.0;
  for (const Trajectory* prim : {rec.trajectory.get(), rec.stop.get()}) {
    for (double t = 0.0; t <= prim->duration_s(); t += 0.01) {
      const FlatState r = prim->Evaluate(t);
      if (r.p_W.x() > 0.6) min_wall = std::min(min_wall, 0.52 - std::abs(r.p_W.y()));
      max_speed = std::max(max_speed, r.v_W.norm());
      max_x = std::max(max_x, r.p_W.x());
    }
  }
  EXPECT_GE(min_wall, 0.45);
  EXPECT_LE(max_speed, 1.0 + 1e-6);
  EXPECT_GT(max_x, 0.9);  // 0.3 m into the slot (1 m in 2 s from hover)

  // In the open the nominal pass is used.
  const OneRound open = PlanOnce(ForwardArcOptions(), {Frame(Ground(), 0)});
  ASSERT_EQ(open.d.status, PlanStatus::kCommitted);
  EXPECT_EQ(open.round().pass, "nominal");
}

// Closed loop with perfect tracking over open ground toward a goal 80 m ahead.
struct OpenFlight {
  double max_speed_mps = 0.0;
  double max_accel_mps2 = 0.0;
  double seconds_to_80pct = std::numeric_limits<double>::infinity();
  double seconds_to_goal = std::numeric_limits<double>::infinity();
  double min_round_speed_mps = std::numeric_limits<double>::infinity();  ///< rounds en route
};
OpenFlight FlyTheOpenField(bool adaptive, double cap_mps) {
  ForwardArcOptions options;
  options.library.speed_mps = cap_mps;
  options.adaptive_speed.enabled = adaptive;
  ForwardArcPlanner planner(options);
  planner.Reset(FlatState::Hover(kStart, 0.0), 0);
  const Eigen::Vector3d goal(80, 0, 1.5);
  planner.SetGoal(goal);
  const AnalyticScene ground = Ground();
  OpenFlight out;
  for (int k = 0; k < 12 * 60; ++k) {
    const TimeNs t = FromSeconds(k * options.period_s);
    const FlatState r = planner.Reference(t);
    const double v = r.v_W.norm();
    out.max_speed_mps = std::max(out.max_speed_mps, v);
    out.max_accel_mps2 = std::max(out.max_accel_mps2, r.a_W.norm());
    if (v >= 0.8 * cap_mps) out.seconds_to_80pct = std::min(out.seconds_to_80pct, ToSeconds(t));
    planner.AddDepthFrame(Frame(ground, t, r.p_W, r.yaw));
    const PlanDiagnostics d = planner.Plan(t);
    if (d.status == PlanStatus::kGoalReached) {
      out.seconds_to_goal = ToSeconds(t);
      break;
    }
    if (d.status == PlanStatus::kCommitted && (goal - r.p_W).norm() > 20.0) {
      out.min_round_speed_mps = std::min(out.min_round_speed_mps, planner.last_round().speed_mps);
    }
  }
  return out;
}

// The reference of a flight toward a goal off to the side (so it turns) whose rounds arrive
// `late_ns` after their nominal times k · t_p, as the simulator's (the first physics tick at or
// after it) or a node's timer do; frames at the nominal times in every case.
std::vector<FlatState> ReferenceWithRoundsLate(TimeNs late_ns, double round_slack_s) {
  ForwardArcOptions options;
  options.round_slack_s = round_slack_s;
  ForwardArcPlanner planner(options);
  planner.Reset(FlatState::Hover(kStart, 0.0), 0);
  planner.SetGoal({40, 15, 1.5});
  const AnalyticScene ground = Ground();
  std::vector<FlatState> out;
  for (int k = 0; k < 12 * 8; ++k) {
    const TimeNs nominal = FromSeconds(k * options.period_s);
    const FlatState r = planner.Reference(nominal);
    planner.AddDepthFrame(Frame(ground, nominal, r.p_W, r.yaw));
    planner.Plan(nominal + (k % 2 == 1 ? late_ns : 0));  // every other round late
    out.push_back(planner.Reference(nominal + FromSeconds(0.5 * options.period_s)));
  }
  return out;
}

// round_slack_s: a round that comes a little late plans from its nominal time, so it takes
// over on the primitive the last round committed, not past its end inside the stop; the
// reference is then the one of rounds on time. Planning from the arrival time instead gives a
// different reference (a little of the stop's deceleration in every late round).
TEST(ForwardArcPlanner, RoundsThatComeALittleLatePlanFromTheirNominalTime) {
  constexpr TimeNs kTickNs = 1'000'000;  // the simulator's physics tick
  const double slack = ForwardArcOptions().round_slack_s;
  ASSERT_GT(slack, 1e-3);
  const std::vector<FlatState> on_time = ReferenceWithRoundsLate(0, slack);
  const std::vector<FlatState> late = ReferenceWithRoundsLate(kTickNs, slack);
  const std::vector<FlatState> late_unslacked = ReferenceWithRoundsLate(kTickNs, 0.0);
  ASSERT_EQ(on_time.size(), late.size());
  double same = 0.0, unslacked = 0.0;
  for (std::size_t i = 0; i < on_time.size(); ++i) {
    same = std::max(same,
                    (on_time[i].p_W - late[i].p_W).norm() + (on_time[i].v_W - late[i].v_W).norm());
    unslacked = std::max(unslacked, (on_time[i].v_W - late_unslacked[i].v_W).norm());
  }
  EXPECT_LT(same, 1e-9);
  EXPECT_GT(unslacked, 1e-3);
  // The flight turned and reached the library's speed.
  EXPECT_GT(on_time.back().v_W.norm(), 0.99 * LibraryOptions().speed_mps);
  EXPECT_GT(on_time.back().p_W.y(), 1.0);
}

TEST(ForwardArcPlanner, AdaptiveSpeedCruisesAtTheCapWithinTheLimitsInTheOpen) {
  const double a_max = StopLimits().max_decel_mps2;
  for (const double cap : {3.0, 5.0}) {
    SCOPED_TRACE(::testing::Message() << "cap " << cap << " m/s");
    const OpenFlight fixed = FlyTheOpenField(false, cap);
    const OpenFlight adaptive = FlyTheOpenField(true, cap);
    // Nothing in the way: every round en route commits the fastest level, the cap.
    EXPECT_DOUBLE_EQ(adaptive.min_round_speed_mps, cap);
    // The cap is the commanded maximum: the reference stays within 5 % of it, and the start
    // within the stop's acceleration limit (a start is a stop played backwards).
    EXPECT_LE(adaptive.max_speed_mps, 1.05 * cap);
    EXPECT_GT(adaptive.max_speed_mps, 0.98 * cap);
    EXPECT_LE(adaptive.max_accel_mps2, 1.01 * a_max);
    EXPECT_LE(adaptive.seconds_to_goal, fixed.seconds_to_goal);
    EXPECT_LT(adaptive.seconds_to_goal, 80.0 / cap + 4.0);
  }
  // At 3 m/s the start's limits allow a 1.3 s blend, where the paper's library blends over 2 s.
  EXPECT_LT(FlyTheOpenField(true, 3.0).seconds_to_80pct,
            FlyTheOpenField(false, 3.0).seconds_to_80pct - 0.3);
}

// A wide wall 3.4 m ahead of a hovering vehicle, a 3 m/s cap. The paper's fixed-speed library
// (a 2 s blend to 3 m/s: 3 m) comes within r_coll of the wall with every arc, so it has
// nothing feasible; adaptive speed commits a slower level (its 2 s reach is shorter) whose
// primitive and stop keep r_coll.
TEST(ForwardArcPlanner, AdaptiveSpeedCommitsASlowerLevelWhereTheFastArcsAreBlocked) {
  AnalyticScene wall = Ground();
  constexpr double kWallX = 3.4;
  wall.boxes.push_back(
      {Eigen::Vector3d(kWallX, -30.0, -1), Eigen::Vector3d(kWallX + 1.0, 30.0, 20)});
  const auto plan = [&](bool adaptive) {
    ForwardArcOptions options;
    options.library.speed_mps = 3.0;
    options.recovery_yaw_rate_radps = 0.0;
    options.narrow.enabled = false;
    options.guidance.enabled = false;  // the paper's Euclidean cost: the goal is behind the wall
    options.adaptive_speed.enabled = adaptive;
    return PlanOnce(options, {Frame(wall, 0)});
  };
  const auto [paper, d_paper] = plan(false);
  EXPECT_EQ(d_paper.status, PlanStatus::kNoFeasiblePlan);

  const auto [planner, d] = plan(true);
  ASSERT_EQ(d.status, PlanStatus::kCommitted);
  const RoundView& round = planner->last_round();
  EXPECT_EQ(round.pass, "nominal");
  EXPECT_LT(round.speed_mps, 3.0);
  EXPECT_GE(round.speed_mps, ForwardArcOptions().adaptive_speed.min_speed_mps);
  EXPECT_THAT(d.reason, ::testing::StartsWith("slower: "));
  EXPECT_DOUBLE_EQ(round.verified_radius_m, 0.6);
  ASSERT_GE(round.chosen, 0);
  const CandidateView& rec = round.candidates[round.chosen];
  ASSERT_NE(rec.stop, nullptr);
  // What can be flown without another check: the primitive until the next round, then its stop.
  double min_gap = std::numeric_limits<double>::infinity(), max_speed = 0.0;
  const double t_p = ForwardArcOptions().period_s;
  for (double t = 0.0; t <= t_p; t += 0.005) {
    min_gap = std::min(min_gap, kWallX - rec.trajectory->Evaluate(t).p_W.x());
  }
  for (double t = 0.0; t <= rec.stop->duration_s(); t += 0.01) {
    const FlatState r = rec.stop->Evaluate(t);
    min_gap = std::min(min_gap, kWallX - r.p_W.x());
    max_speed = std::max(max_speed, r.v_W.norm());
  }
  EXPECT_GE(min_gap, 0.6);
  EXPECT_LE(max_speed, round.speed_mps + 1e-6);
  EXPECT_TRUE(planner->schedule().EndsAtRest());
}

// A 6 m wide wall 6 m ahead, the goal behind it: the guidance path bends around the wall's end
// where it leaves the view, 6–8 m away, within a 5 m/s library's reach (10 m). The fixed-speed
// planner lowers its speed there so that its arcs can turn (v = sqrt(a_lat · d / 4) <= 2.45 m/s);
// with adaptive speed the levels take the bend instead (slow_for_bends: false), unless asked.
TEST(ForwardArcPlanner, AdaptiveSpeedLeavesTheBendsToTheLevelsUnlessAsked) {
  AnalyticScene wall = Ground();
  wall.boxes.push_back({Eigen::Vector3d(6.0, -3.0, -1), Eigen::Vector3d(7.0, 3.0, 20)});
  const auto round_speed = [&](bool adaptive, bool slow_for_bends) {
    ForwardArcOptions options;
    options.library.speed_mps = 5.0;
    options.adaptive_speed.enabled = adaptive;
    options.adaptive_speed.slow_for_bends = slow_for_bends;
    const OneRound r = PlanOnce(options, {Frame(wall, 0)});
    EXPECT_EQ(r.d.status, PlanStatus::kCommitted);
    return r.round().speed_mps;
  };
  const LibraryOptions library;
  // The bend's cap, d being where the path leaves the view beside the wall's end (6–8 m), well
  // under the library's 5 m/s.
  const double bend_cap = std::sqrt(library.max_lateral_accel_mps2 * 8.0 / 4.0);
  EXPECT_LE(round_speed(false, false), bend_cap);
  EXPECT_LE(round_speed(true, true), bend_cap);
  EXPECT_GT(round_speed(true, false), bend_cap);
}

// goal_turn_margin: with adaptive speed the cap comes down for a goal in sight only as far as
// its bearing asks. A goal 6 m straight ahead: the distance rule caps a 5 m/s flight at
// sqrt(a_lat 6 / 4) = 2.1 m/s, the bearing rule not at all; 60 deg off the heading the bearing
// rule (margin 3: arcs of radius 6 / (2 sin 60 deg 3) = 1.15 m) is the slower.
TEST(ForwardArcPlanner, AdaptiveSpeedSlowsForTheGoalOnlyAsItsBearingAsks) {
  const auto round_speed = [](double margin, const Eigen::Vector3d& to_goal) {
    ForwardArcOptions options;
    options.library.speed_mps = 5.0;
    options.adaptive_speed.enabled = true;
    options.adaptive_speed.goal_turn_margin = margin;
    const OneRound r = PlanOnce(options, {Frame(Ground(), 0)}, kStart + to_goal);
    EXPECT_EQ(r.d.status, PlanStatus::kCommitted) << margin;
    return r.round().speed_mps;
  };
  const double a_lat = LibraryOptions().max_lateral_accel_mps2;
  const Eigen::Vector3d ahead(6.0, 0.0, 0.0);
  const Eigen::Vector3d aside = 6.0 * Eigen::Vector3d(std::cos(M_PI / 3), std::sin(M_PI / 3), 0.0);
  EXPECT_NEAR(round_speed(0.0, ahead), std::sqrt(a_lat * 6.0 / 4.0), 1e-9);
  EXPECT_DOUBLE_EQ(round_speed(3.0, ahead), 5.0);
  // Aside, a slower level may win (its arcs turn onto the goal): at most the cap.
  const double aside_cap = std::sqrt(a_lat * 6.0 / (2.0 * std::sin(M_PI / 3) * 3.0));
  ASSERT_LT(aside_cap, std::sqrt(a_lat * 6.0 / 4.0));
  EXPECT_LE(round_speed(0.0, aside), std::sqrt(a_lat * 6.0 / 4.0) + 1e-9);
  EXPECT_LE(round_speed(3.0, aside), aside_cap + 1e-9);
}

// A goal 7.5 m ahead, within a 5 m/s library's reach (10 m), hidden behind a 3 m wide wall
// 6 m out: the guidance path round the wall's end is under 9 m. With adaptive speed the cap
// comes down for the goal by that distance (v = sqrt(a_lat · d / 4) <= 2.6 m/s), as it does for
// a goal in sight, and does not leave the goal's approach to the levels (which came by goals
// hidden behind a trunk at the cap, and circled them).
TEST(ForwardArcPlanner, AdaptiveSpeedSlowsForAGoalHiddenWithinReach) {
  AnalyticScene wall = Ground();
  wall.boxes.push_back({Eigen::Vector3d(6.0, -1.5, -1), Eigen::Vector3d(7.0, 1.5, 20)});
  const Eigen::Vector3d goal = kStart + Eigen::Vector3d(7.5, 0.0, 0.0);
  const auto round_speed = [&](const Eigen::Vector3d& goal) {
    ForwardArcOptions options;
    options.library.speed_mps = 5.0;
    options.adaptive_speed.enabled = true;
    const OneRound r = PlanOnce(options, {Frame(wall, 0)}, goal);
    EXPECT_EQ(r.d.status, PlanStatus::kCommitted);
    return r.round().speed_mps;
  };
  const double path_m = std::hypot(6.0, 2.5) + std::hypot(1.5, 2.5);  // 1 m off the wall's end
  ASSERT_LT(path_m, 9.5);
  EXPECT_LE(round_speed(goal), std::sqrt(LibraryOptions().max_lateral_accel_mps2 * 9.5 / 4.0));
  // The same wall with the goal beyond the reach: the levels take the way round at the cap.
  EXPECT_DOUBLE_EQ(round_speed(kStart + Eigen::Vector3d(30.0, 0.0, 0.0)), 5.0);
}

// The odometry along the committed reference at t (the estimate of a vehicle that tracks it
// exactly), moved by `offset`.
Odometry OdometryOnTheReference(const ForwardArcPlanner& planner, TimeNs t,
                                const Eigen::Vector3d& offset = Eigen::Vector3d::Zero()) {
  const FlatState s = planner.Reference(t);
  Odometry o;
  o.stamp_ns = t;
  o.p_WB = s.p_W + offset;
  o.v_WB = s.v_W;
  return o;
}

// odometry_jump_m: a step in the estimate that its velocities do not explain moves the frames
// taken before it and the committed reference by the step; smooth flight, a gap in the
// odometry and the default (off) move nothing.
TEST(ForwardArcPlanner, AnOdometryJumpMovesTheOlderFramesAndTheReference) {
  for (const double threshold_m : {0.0, 0.05}) {
    ForwardArcOptions options;
    options.odometry_jump_m = threshold_m;
    ForwardArcPlanner planner(options);
    planner.Reset(FlatState::Hover(kStart, 0.0), 0);
    planner.SetGoal({30, 0, 1.5});
    planner.AddDepthFrame(Frame(Ground(), 0));
    ASSERT_EQ(planner.Plan(0).status, PlanStatus::kCommitted);
    // Smooth flight along the reference at 100 Hz: no jump.
    TimeNs t = 0;
    for (; t <= FromSeconds(0.3); t += FromSeconds(0.01)) {
      planner.AddOdometry(OdometryOnTheReference(planner, t));
    }
    EXPECT_EQ(planner.odometry_jumps(), 0);
    const Schedule before = planner.schedule();
    const Eigen::Isometry3d X_WC_before = planner.history().X_WC(0);
    // The estimate steps 0.3 m up (an altitude step) between two estimates 10 ms apart.
    const Eigen::Vector3d step(0.0, 0.02, 0.3);
    planner.AddOdometry(OdometryOnTheReference(planner, t, step));
    const bool on = threshold_m > 0.0;
    EXPECT_EQ(planner.odometry_jumps(), on ? 1 : 0) << threshold_m;
    const Eigen::Vector3d moved = on ? step : Eigen::Vector3d::Zero();
    // The step less what the 10 ms of velocity explain: within a millimetre of it.
    for (double s = 0.0; s < before.end_time_s() + 1.0; s += 0.05) {
      const TimeNs t_ns = FromSeconds(s);
      const FlatState now = planner.Reference(t_ns), then = before.Evaluate(ToSeconds(t_ns));
      EXPECT_LT((now.p_W - then.p_W - moved).norm(), 1e-3) << s;
      EXPECT_EQ(now.v_W, then.v_W) << s;
    }
    EXPECT_LT((planner.history().X_WC(0).translation() - X_WC_before.translation() - moved).norm(),
              1e-3);
    // A frame after the jump stays where it was registered; the next rounds plan from the
    // moved reference.
    const TimeNs t_frame = t + FromSeconds(0.01);
    planner.AddDepthFrame(Frame(Ground(), t_frame, kStart + step));
    planner.AddOdometry(OdometryOnTheReference(planner, t_frame));
    EXPECT_EQ(planner.odometry_jumps(), on ? 1 : 0);
    EXPECT_LT((planner.history().X_WC(0).translation() - (kStart + step)).norm(), 1e-12);
    EXPECT_NE(planner.Plan(FromSeconds(1.0 / 3.0)).status, PlanStatus::kWaitingForData);
    EXPECT_TRUE(planner.schedule().EndsAtRest());
    // Estimates 0.5 s apart are not compared, whatever they say.
    const int jumps = planner.odometry_jumps();
    planner.AddOdometry(OdometryOnTheReference(planner, FromSeconds(1.0), step));
    EXPECT_EQ(planner.odometry_jumps(), jumps);
  }
}

// The largest speed at which a trajectory moves more than 45° off its heading (|lateral| >
// forward), sampled every 10 ms.
double SidewaysSpeed(const Trajectory& trajectory) {
  double worst = 0.0;
  for (double t = 0.0; t <= trajectory.duration_s(); t += 0.01) {
    const FlatState s = trajectory.Evaluate(t);
    const double c = std::cos(s.yaw), sn = std::sin(s.yaw);
    const double forward = s.v_W.x() * c + s.v_W.y() * sn;
    const double lateral = -s.v_W.x() * sn + s.v_W.y() * c;
    if (std::abs(lateral) > forward) worst = std::max(worst, s.v_W.norm());
  }
  return worst;
}

// max_sideways_speed_mps: out of a turn in place (at rest, yawing), the blends into the sharp
// arcs that turn the other way slide sideways, out of the camera's view. With the rule on,
// every candidate that slides faster than the limit is rejected as out of limits and the
// others are not; with it off (the default) such candidates are checked like any other.
TEST(ForwardArcPlanner, SidewaysSwingsOutOfViewAreRejectedWhenAsked) {
  // A wall 1.2 m ahead: the first round turns in place toward the goal side (left); the
  // rounds after it see open ground and take over from the turning state.
  AnalyticScene wall = Ground();
  wall.boxes.push_back({Eigen::Vector3d(1.2, -50, -1), Eigen::Vector3d(3.0, 50, 20)});
  constexpr double kLimit = 0.5;
  constexpr double kSampling = 0.05;  // the rule samples every 20 ms, this test every 10 ms
  for (const double limit : {0.0, kLimit}) {
    ForwardArcOptions options;
    options.max_sideways_speed_mps = limit;
    ForwardArcPlanner planner(options);
    planner.KeepRoundDetails(true);
    planner.Reset(FlatState::Hover(kStart, 0.0), 0);
    planner.SetGoal({30, 10, 1.5});
    planner.AddDepthFrame(Frame(wall, 0));
    ASSERT_EQ(planner.Plan(0).status, PlanStatus::kRecoveryTurn);
    int swinging = 0, rejected = 0;
    for (int k = 1; k <= 3; ++k) {
      const TimeNs t = FromSeconds(0.1 * k);
      const FlatState now = planner.Reference(t);
      planner.AddDepthFrame(Frame(Ground(), t, now.p_W, now.yaw));
      planner.Plan(t);
      for (const CandidateView& c : planner.last_round().candidates) {
        const double sideways = SidewaysSpeed(*c.trajectory);
        const bool limits = c.verdict == CandidateVerdict::kLimits;
        if (sideways > kLimit + kSampling) {
          ++swinging;
          rejected += limits;
          EXPECT_EQ(limits, limit > 0.0) << limit << " " << k << " " << sideways;
        } else if (sideways < kLimit - kSampling) {
          EXPECT_FALSE(limits) << limit << " " << k << " " << sideways;
        }
      }
    }
    EXPECT_GE(swinging, 2) << limit;  // the sharpest arcs out of the turn, at least
    EXPECT_EQ(rejected, limit > 0.0 ? swinging : 0) << limit;
  }
}

// thin_obstacle: the speed is capped so that the stop the round before committed ends r_coll
// short of where an obstacle of the given diameter first shows (f · w / window_px).
TEST(ForwardArcPlanner, ThinObstacleCapsTheSpeedSoThatTheStopFitsWhereItShows) {
  const CameraIntrinsics camera;
  const double f = std::min(camera.fx_px, camera.fy_px);
  ForwardArcOptions options;
  options.library.speed_mps = 3.0;
  const auto needed_m = [&](double v) {
    FlatState cruise = FlatState::Hover(Eigen::Vector3d::Zero(), 0.0);
    cruise.v_W.x() = v;
    const ForwardArcPrimitive stop = MakeStopPrimitive(cruise, options.library.stop);
    double travelled = 0.0;  // the stop's length, summed along it
    Eigen::Vector3d p = stop.Position(0.0);
    for (double t = 0.001; t <= stop.duration_s() + 1e-9; t += 0.001) {
      travelled += (stop.Position(t) - p).norm();
      p = stop.Position(t);
    }
    const double reaction_s = 2.0 * options.period_s + options.thin_obstacle.latency_s;
    return v * reaction_s + travelled + options.collision_radius_m;
  };
  double previous = 0.0;
  for (const double w : {0.02, 0.03, 0.05}) {
    options.thin_obstacle.diameter_m = w;
    const double seen_m = f * w / options.thin_obstacle.window_px;
    const double v = SightSpeed(options, f);
    EXPECT_GT(v, previous) << w;  // thicker: seen farther, faster
    EXPECT_LT(v, options.library.speed_mps) << w;
    EXPECT_LE(needed_m(v), seen_m + 1e-6) << w;
    EXPECT_GT(needed_m(v + 0.005), seen_m) << w;  // and the largest such speed
    previous = v;
  }
  // 2 cm: seen within 1.06 m, stopped for at about 1 m/s.
  options.thin_obstacle.diameter_m = 0.02;
  EXPECT_NEAR(SightSpeed(options, f), 1.0, 0.1);
  // Seen only inside r_coll: nothing stops in time, the floor.
  options.thin_obstacle.diameter_m = 0.01;
  EXPECT_DOUBLE_EQ(SightSpeed(options, f), kMinSightSpeedMps);
  // In a planner: off, the library's speed; on, every round flies the cap.
  for (const double w : {0.0, 0.03}) {
    options.thin_obstacle.diameter_m = w;
    ForwardArcPlanner planner(options);
    planner.KeepRoundDetails(true);
    EXPECT_TRUE(std::isinf(planner.sight_speed_mps()));  // no frame yet
    planner.Reset(FlatState::Hover(kStart, 0.0), 0);
    planner.SetGoal({30, 0, 1.5});
    planner.AddDepthFrame(Frame(Ground(), 0));
    ASSERT_EQ(planner.Plan(0).status, PlanStatus::kCommitted);
    const double expected = w > 0.0 ? SightSpeed(options, f) : 3.0;
    if (w > 0.0) {
      EXPECT_DOUBLE_EQ(planner.sight_speed_mps(), expected);
    }
    EXPECT_DOUBLE_EQ(planner.last_round().speed_mps, expected) << w;
    // No candidate that was not rejected as out of limits goes faster than 5 % over the cap.
    for (const CandidateView& c : planner.last_round().candidates) {
      if (c.verdict == CandidateVerdict::kLimits) continue;
      for (double t = 0.0; t <= c.trajectory->duration_s(); t += 0.125) {
        EXPECT_LE(c.trajectory->Evaluate(t).v_W.norm(), 1.05 * expected + 1e-9) << w << " " << t;
      }
    }
  }
}

// With thin_obstacle on, no candidate that is not out of limits goes faster than 5 % over the
// cap, through a stop and the rounds that take over from it braking (blends out of such states
// overshoot the library's speed: a branch-forest flight at 1.6 m/s reached 2.64 m/s without
// the rule, docs/results.md).
TEST(ForwardArcPlanner, ThinObstacleRejectsBlendsThatOvershootTheCap) {
  const double f = std::min(CameraIntrinsics().fx_px, CameraIntrinsics().fy_px);
  ForwardArcOptions options;
  options.library.speed_mps = 3.0;
  options.thin_obstacle.diameter_m = 0.03;
  options.recovery_yaw_rate_radps = 0.0;
  options.narrow.enabled = false;
  const double cap = SightSpeed(options, f);
  ForwardArcPlanner planner(options);
  planner.KeepRoundDetails(true);
  planner.Reset(FlatState::Hover(kStart, 0.0), 0);
  planner.SetGoal({30, 0, 1.5});
  // Fly the open field for a second, then a wall shows 1 m ahead: the stop runs; in it the
  // wall is gone (a spurious return) and the rounds take over braking.
  TimeNs t = 0;
  int checked = 0;
  const auto check_candidates = [&] {
    for (const CandidateView& c : planner.last_round().candidates) {
      if (c.verdict == CandidateVerdict::kLimits) continue;
      ++checked;
      for (double s = 0.0; s <= c.trajectory->duration_s(); s += 0.01) {
        EXPECT_LE(c.trajectory->Evaluate(s).v_W.norm(), 1.05 * cap + 1e-9) << s;
      }
    }
  };
  for (; t <= FromSeconds(1.0); t += FromSeconds(1.0 / 12.0)) {
    const FlatState now = planner.Reference(t);
    planner.AddDepthFrame(Frame(Ground(), t, now.p_W, now.yaw));
    planner.Plan(t);
    check_candidates();
  }
  const FlatState now = planner.Reference(t);
  AnalyticScene wall = Ground();
  wall.boxes.push_back(
      {Eigen::Vector3d(now.p_W.x() + 1.0, -50, -1), Eigen::Vector3d(now.p_W.x() + 2.0, 50, 20)});
  planner.AddDepthFrame(Frame(wall, t, now.p_W, now.yaw));
  ASSERT_TRUE(FoundNothingFeasible(planner.Plan(t).status));
  for (int k = 1; k <= 6; ++k) {
    const TimeNs t_k = t + FromSeconds(k / 12.0);
    const FlatState braking = planner.Reference(t_k);
    planner.AddDepthFrame(Frame(Ground(), t_k, braking.p_W, braking.yaw));
    planner.Plan(t_k);
    check_candidates();
  }
  EXPECT_GT(checked, 100);
  EXPECT_LE(planner.Reference(t + FromSeconds(3.0)).v_W.norm(), 1.05 * cap);
}

TEST(ForwardArcOptions, ValidationNamesTheKey) {
  auto error = [](const std::string& text) -> std::string {
    try {
      LoadOptions<ForwardArcOptions>(ParseYaml(text, "t"), "forward_arc");
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  using ::testing::HasSubstr;
  EXPECT_THAT(error("period: 0.1"), HasSubstr("forward_arc.period: unknown key"));
  EXPECT_THAT(error("period_s: 3"), HasSubstr("forward_arc.period_s"));
  EXPECT_THAT(error("round_slack_s: 0.05"), HasSubstr("forward_arc.round_slack_s"));
  EXPECT_THAT(error("round_slack_s: -0.001"), HasSubstr("forward_arc.round_slack_s"));
  EXPECT_THAT(error("pin_tolerance_m: 0.2"), HasSubstr("forward_arc.pin_tolerance_m"));
  EXPECT_THAT(error("collision_radius_m: -1"), HasSubstr("forward_arc.collision_radius_m"));
  EXPECT_THAT(error("library: {omega_count: 4}"), HasSubstr("forward_arc.library.omega_count"));
  EXPECT_THAT(error("library: {duration_s: -2}"), HasSubstr("forward_arc.library.duration_s"));
  EXPECT_THAT(error("history: {history_s: .nan}"), HasSubstr("forward_arc.history.history_s"));
  EXPECT_THAT(error("narrow: {speed_mps: 0}"), HasSubstr("forward_arc.narrow.speed_mps"));
  EXPECT_THAT(error("narrow: {collision_radius_m: 0.7}"),
              HasSubstr("forward_arc.narrow.collision_radius_m"));
  // The narrow radius must clear the vehicle (0.3 m): not a key of its own, but checked.
  EXPECT_THAT(error("narrow: {collision_radius_m: 0.25}"),
              HasSubstr("must exceed the vehicle's radius vehicle.radius_m"));
  // ... and so must the radius a pinned vehicle plans at, pin_tolerance_m below it.
  EXPECT_THAT(error("narrow: {collision_radius_m: 0.31}"),
              HasSubstr("forward_arc.pin_tolerance_m (0.02) must leave the narrow pass's "
                        "collision radius (0.31) above the vehicle's radius"));
  EXPECT_THAT(error("narrow: {collision_radius_m: 0.31}\npin_tolerance_m: 0.005"),
              HasSubstr("forward_arc.pin_tolerance_slow_m (0.1) must leave the narrow pass's "
                        "collision radius (0.31) above the vehicle's radius"));
  EXPECT_EQ(error("narrow: {collision_radius_m: 0.31}\npin_tolerance_m: 0.005\n"
                  "pin_tolerance_slow_m: 0.005"),
            "");
  EXPECT_THAT(error("pin_tolerance_slow_m: 0.3"), HasSubstr("forward_arc.pin_tolerance_slow_m"));
  EXPECT_THAT(error("narrow: {enabled: false, collision_radius_m: 0.31}\n"
                    "collision_radius_m: 0.315"),
              HasSubstr("must leave the collision radius (0.315) above"));
  EXPECT_THAT(error("adaptive_speed: {speed_fractions: [0.5, 1.0]}"),
              HasSubstr("forward_arc.adaptive_speed.speed_fractions: must be decreasing"));
  EXPECT_THAT(error("adaptive_speed: {speed_fractions: []}"),
              HasSubstr("forward_arc.adaptive_speed.speed_fractions: must not be empty"));
  EXPECT_THAT(error("adaptive_speed: {speed_fractions: [1.0, 1.5]}"),
              HasSubstr("forward_arc.adaptive_speed.speed_fractions[1]"));
  EXPECT_THAT(error("adaptive_speed: {min_blend_s: 0.05}"),
              HasSubstr("forward_arc.adaptive_speed.min_blend_s (0.05) must be longer than "
                        "forward_arc.period_s"));
  EXPECT_THAT(error("odometry_jump_m: -0.1"), HasSubstr("forward_arc.odometry_jump_m"));
  EXPECT_THAT(error("max_sideways_speed_mps: -1"), HasSubstr("forward_arc.max_sideways_speed_mps"));
  EXPECT_THAT(error("thin_obstacle: {window_px: 0}"),
              HasSubstr("forward_arc.thin_obstacle.window_px"));
  EXPECT_THAT(error("thin_obstacle: {diameter: 0.02}"),
              HasSubstr("forward_arc.thin_obstacle.diameter: unknown key"));
  EXPECT_THAT(error("adaptive_speed: {goal_turn_margin: -1}"),
              HasSubstr("forward_arc.adaptive_speed.goal_turn_margin"));
  EXPECT_THAT(error("adaptive_speed: {lookahead: 3}"),
              HasSubstr("forward_arc.adaptive_speed.lookahead: unknown key"));
  EXPECT_EQ(error(""), "");
}

TEST(ForwardArcPlanner, DerivesTheVehicleSizedQuantitiesFromTheVehiclesRadius) {
  ForwardArcOptions options;
  options.vehicle_radius_m = 0.25;
  const ForwardArcPlanner planner(options);
  EXPECT_DOUBLE_EQ(planner.history().options().self_radius_m, 0.25);
  EXPECT_DOUBLE_EQ(planner.guidance().options().blocked_radius_m, 0.25);
  EXPECT_DOUBLE_EQ(planner.options().vehicle_radius_m, 0.25);
}

TEST(ForwardArcPlanner, RoundDetailsAreKeptOnlyWhenAsked) {
  ForwardArcPlanner planner;
  planner.Reset(FlatState::Hover(kStart, 0.0), 0);
  planner.SetGoal({30, 0, 1.5});
  planner.AddDepthFrame(Frame(Ground(), 0));
  planner.Plan(0);
  EXPECT_TRUE(planner.last_round().candidates.empty());
  EXPECT_TRUE(planner.last_round().committed);
  planner.KeepRoundDetails(true);
  planner.Plan(planner.period_ns());
  EXPECT_EQ(static_cast<int>(planner.last_round().candidates.size()),
            ForwardArcOptions().library.omega_count);
  EXPECT_GT(planner.last_round().guidance_cell_m, 0.0);
}

TEST(ForwardArcOptions, ShippedConfigIsTheDefaults) {
  const YAML::Node file = LoadYamlFile(std::string(ARCNAV_SOURCE_DIR) + "/config/forward_arc.yaml");
  const ForwardArcOptions loaded =
      LoadOptions<ForwardArcOptions>(file["forward_arc"], "forward_arc");
  EXPECT_EQ(CanonicalYaml(SaveOptions(loaded)), CanonicalYaml(SaveOptions(ForwardArcOptions())));
}

}  // namespace
}  // namespace arcnav
