#include "arcnav/planning/forward_arc_planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <sstream>
#include <tuple>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {

void NarrowPassageOptions::Validate(const std::string& path) const {
  CheckInRange(path + ".speed_mps", speed_mps, 0.1, 100.0);
  CheckInRange(path + ".collision_radius_m", collision_radius_m, 0.05, 5.0);
  CheckInRange(path + ".adaptive_max_speed_mps", adaptive_max_speed_mps, 0.0, 100.0);
}

void ThinObstacleOptions::Validate(const std::string& path) const {
  CheckInRange(path + ".diameter_m", diameter_m, 0.0, 1.0);
  CheckInRange(path + ".window_px", window_px, 1.0, 100.0);
  CheckInRange(path + ".latency_s", latency_s, 0.0, 1.0);
}

void AdaptiveSpeedOptions::Validate(const std::string& path) const {
  ARCNAV_THROW_UNLESS(!speed_fractions.empty(), path << ".speed_fractions: must not be empty");
  for (std::size_t i = 0; i < speed_fractions.size(); ++i) {
    CheckInRange(path + ".speed_fractions[" + std::to_string(i) + "]", speed_fractions[i], 0.01,
                 1.0);
    ARCNAV_THROW_UNLESS(i == 0 || speed_fractions[i] < speed_fractions[i - 1],
                        path << ".speed_fractions: must be decreasing (fastest first)");
  }
  CheckInRange(path + ".min_speed_mps", min_speed_mps, 0.1, 100.0);
  CheckInRange(path + ".slower_margin_m", slower_margin_m, 0.0, 1000.0);
  CheckInRange(path + ".lookahead_m", lookahead_m, 0.5, 100.0);
  CheckInRange(path + ".min_blend_s", min_blend_s, 0.05, 100.0);
  CheckInRange(path + ".goal_turn_margin", goal_turn_margin, 0.0, 100.0);
}

void ForwardArcOptions::Validate(const std::string& path) const {
  library.Validate(path + ".library");
  CheckInRange(path + ".period_s", period_s, 1e-3, 1.0);
  CheckInRange(path + ".round_slack_s", round_slack_s, 0.0, 0.25 * period_s);
  CheckInRange(path + ".pin_tolerance_m", pin_tolerance_m, 0.0, 0.1);
  CheckInRange(path + ".pin_tolerance_slow_m", pin_tolerance_slow_m, 0.0, 0.2);
  ARCNAV_THROW_UNLESS(period_s < library.duration_s,
                      path << ".period_s (" << period_s << ") must be shorter than " << path
                           << ".library.duration_s (" << library.duration_s << ")");
  CheckInRange(path + ".collision_radius_m", collision_radius_m, 0.05, 5.0);
  history.Validate(path + ".history");
  CheckPositive(path + ".goal_tolerance_m", goal_tolerance_m);
  CheckInRange(path + ".recovery_yaw_rate_radps", recovery_yaw_rate_radps, 0.0,
               library.max_yaw_rate_radps);
  CheckInRange(path + ".goal_approach_min_speed_mps", goal_approach_min_speed_mps, 0.0, 100.0);
  guidance.Validate(path + ".guidance");
  CheckNonNegative(path + ".max_backward_speed_mps", max_backward_speed_mps);
  CheckNonNegative(path + ".max_sideways_speed_mps", max_sideways_speed_mps);
  thin_obstacle.Validate(path + ".thin_obstacle");
  CheckInRange(path + ".odometry_jump_m", odometry_jump_m, 0.0, 10.0);
  narrow.Validate(path + ".narrow");
  adaptive_speed.Validate(path + ".adaptive_speed");
  ARCNAV_THROW_UNLESS(adaptive_speed.min_blend_s > period_s,
                      path << ".adaptive_speed.min_blend_s (" << adaptive_speed.min_blend_s
                           << ") must be longer than " << path << ".period_s (" << period_s
                           << "): the stop branches off one period in");
  ARCNAV_THROW_UNLESS(narrow.collision_radius_m <= collision_radius_m,
                      path << ".narrow.collision_radius_m (" << narrow.collision_radius_m
                           << ") must not exceed " << path << ".collision_radius_m ("
                           << collision_radius_m << ")");
  CheckInRange("vehicle.radius_m", vehicle_radius_m, 0.01, 10.0);
  ARCNAV_THROW_UNLESS(collision_radius_m > vehicle_radius_m,
                      path << ".collision_radius_m (" << collision_radius_m
                           << ") must exceed the vehicle's radius vehicle.radius_m ("
                           << vehicle_radius_m << ")");
  ARCNAV_THROW_UNLESS(narrow.collision_radius_m > vehicle_radius_m,
                      path << ".narrow.collision_radius_m (" << narrow.collision_radius_m
                           << ") must exceed the vehicle's radius vehicle.radius_m ("
                           << vehicle_radius_m << ")");
  // A pinned vehicle plans down to r - the tolerance: still outside its own sphere.
  const double smallest = narrow.enabled ? narrow.collision_radius_m : collision_radius_m;
  for (const auto& [key, tolerance] : {std::pair{".pin_tolerance_m", pin_tolerance_m},
                                       std::pair{".pin_tolerance_slow_m", pin_tolerance_slow_m}}) {
    ARCNAV_THROW_UNLESS(smallest - tolerance > vehicle_radius_m,
                        path << key << " (" << tolerance << ") must leave the "
                             << (narrow.enabled ? "narrow pass's " : "") << "collision radius ("
                             << smallest << ") above the vehicle's radius vehicle.radius_m ("
                             << vehicle_radius_m << ")");
  }
}

namespace {
constexpr double kNoBound = std::numeric_limits<double>::infinity();
// Check's first pass: every 8th sample, 1.2 m apart at the default spacing (measured on arcnav
// bench against 4, 6 and 16: 6-8 were the fastest, within the machine's noise of each other).
constexpr int kCoarseStride = 8;

// A bound on the speed of `primitive` over [0, horizon_s]: its blend's, and past the blend the
// arc's constant speed.
double SpeedBoundOver(const ForwardArcPrimitive& primitive, double horizon_s) {
  const double blend = primitive.SpeedBound_mps();
  if (horizon_s <= primitive.duration_s()) return blend;
  const ArcCommand& c = primitive.command();
  return std::max(blend, std::hypot(c.v_x_mps, c.v_z_mps));
}
// The options with what derives from the vehicle's radius filled in.
ForwardArcOptions WithVehicleRadius(ForwardArcOptions o) {
  o.Validate();
  o.history.self_radius_m = o.vehicle_radius_m;
  o.guidance.blocked_radius_m = o.vehicle_radius_m;
  return o;
}
}  // namespace

ForwardArcPlanner::ForwardArcPlanner() : ForwardArcPlanner(ForwardArcOptions()) {}

ForwardArcPlanner::ForwardArcPlanner(const ForwardArcOptions& options)
    : options_(WithVehicleRadius(options)),
      period_ns_(FromSeconds(options_.period_s)),
      history_(options_.history),
      guidance_(options_.guidance) {
  Reset(FlatState(), 0);
}

void ForwardArcPlanner::DoReset(const FlatState& start, TimeNs t_ns) {
  schedule_.Reset(start, ToSeconds(t_ns));
  history_.Clear();
  guidance_.Clear();
  p_last_ = start.p_W;
  goal_reached_ = false;
  recovery_sense_ = 0.0;
  verified_radius_m_ = options_.collision_radius_m;
  start_blend_end_s_ = -std::numeric_limits<double>::infinity();
  last_odometry_.reset();
  odometry_jumps_ = 0;
}

void ForwardArcPlanner::DoSetGoal(const Eigen::Vector3d& p_WG) {
  goal_reached_ = false;
  guidance_.SetGoal(p_WG, p_last_);  // with guidance disabled it only keeps the goal
}

void ForwardArcPlanner::DoAddDepthFrame(const DepthFrame& frame) {
  history_.Insert(frame);
  guidance_.Insert(frame);
  const double focal_px = std::min(frame.intrinsics.fx_px, frame.intrinsics.fy_px);
  if (options_.thin_obstacle.diameter_m > 0.0 && focal_px != sight_focal_px_) {
    sight_focal_px_ = focal_px;
    sight_speed_mps_ = SightSpeed(options_, focal_px);
  }
}

double SightSpeed(const ForwardArcOptions& options, double focal_px) {
  const ThinObstacleOptions& thin = options.thin_obstacle;
  const double seen_m = focal_px * thin.diameter_m / thin.window_px;
  const double reaction_s = 2.0 * options.period_s + thin.latency_s;
  // Reaction, stop and r_coll for a cruise at v along x: monotone in v.
  const auto needed_m = [&](double v) {
    FlatState cruise = FlatState::Hover(Eigen::Vector3d::Zero(), 0.0);
    cruise.v_W.x() = v;
    const ForwardArcPrimitive stop = MakeStopPrimitive(cruise, options.library.stop);
    return v * reaction_s + stop.Position(stop.duration_s()).x() + options.collision_radius_m;
  };
  const double v_max = options.library.speed_mps;
  if (needed_m(v_max) <= seen_m) return v_max;
  if (needed_m(kMinSightSpeedMps) > seen_m) return kMinSightSpeedMps;
  double lo = kMinSightSpeedMps, hi = v_max;  // needed(lo) <= seen < needed(hi)
  while (hi - lo > 1e-3) {
    const double mid = 0.5 * (lo + hi);
    (needed_m(mid) <= seen_m ? lo : hi) = mid;
  }
  return lo;
}

void ForwardArcPlanner::DoAddOdometry(const Odometry& odometry) {
  if (options_.odometry_jump_m <= 0.0) return;
  if (last_odometry_) {
    const Odometry& before = *last_odometry_;
    const double dt_s = ToSeconds(odometry.stamp_ns - before.stamp_ns);
    if (dt_s > 0.0 && dt_s <= kOdometryJumpMaxGapS) {
      const Eigen::Vector3d jump =
          odometry.p_WB - (before.p_WB + 0.5 * dt_s * (before.v_WB + odometry.v_WB));
      if (jump.norm() > options_.odometry_jump_m) {
        // Frames stamped up to the estimate before the jump were registered with the old
        // frame; the reference and the takeover move with them.
        history_.Reregister(jump, before.stamp_ns);
        schedule_.Translate(jump);
        p_last_ += jump;
        ++odometry_jumps_;
      }
    }
  }
  last_odometry_ = odometry;
}

FlatState ForwardArcPlanner::DoReference(TimeNs t_ns) const {
  return schedule_.Evaluate(ToSeconds(t_ns));
}

double ForwardArcPlanner::PinTolerance(const FlatState& S) const {
  return S.v_W.norm() <= options_.narrow.speed_mps
             ? std::max(options_.pin_tolerance_m, options_.pin_tolerance_slow_m)
             : options_.pin_tolerance_m;
}

double ForwardArcPlanner::UnpinnedRadius(const FlatState& S, double r_coll) const {
  const double tolerance = PinTolerance(S);
  if (tolerance <= 0.0 || history_.IsFree(S.p_W, r_coll) == QueryStatus::kFree) return r_coll;
  double lo = r_coll - tolerance, hi = r_coll;
  if (history_.IsFree(S.p_W, lo) != QueryStatus::kFree) return r_coll;  // pinned too deep
  for (int i = 0; i < 8; ++i) {                                         // to tolerance / 256
    const double mid = 0.5 * (lo + hi);
    (history_.IsFree(S.p_W, mid) == QueryStatus::kFree ? lo : hi) = mid;
  }
  return lo;
}

double ForwardArcPlanner::RoundTime(double t_s) const {
  if (options_.round_slack_s <= 0.0 || schedule_.commit_count() == 0) return t_s;
  const double t_p = options_.period_s, last = schedule_.last_commit_s();
  const double periods = std::round((t_s - last) / t_p);
  if (periods < 1.0) return t_s;
  const double nominal = last + periods * t_p;
  return std::abs(t_s - nominal) <= options_.round_slack_s ? nominal : t_s;
}

// The life of a planning round (docs/forward_arc.md): every stage below is one function.
PlanDiagnostics ForwardArcPlanner::DoPlan(TimeNs t_ns, RoundView* round) {
  PlanDiagnostics d;
  const std::int64_t queries_before = history_.query_count();
  const double t_k = RoundTime(ToSeconds(t_ns));
  schedule_.PruneBefore(t_k - 1.0);
  round->verified_radius_m = verified_radius_m_;
  if (!goal() || history_.empty()) {
    d.status = PlanStatus::kWaitingForData;
    d.reason = !goal() ? "no goal yet" : "no depth frame yet";
    RecordSchedule(round);
    return d;
  }
  if (goal_reached_) {
    d.status = PlanStatus::kGoalReached;
    d.reason = "stopped at the goal";
    RecordSchedule(round);
    return d;
  }
  // 1. Takeover: the plan takes over one period from now, where the schedule will be then.
  const FlatState S = schedule_.Evaluate(t_k + options_.period_s);
  round->takeover = S;
  p_last_ = S.p_W;
  // The guidance map may clear what the depth history verifies free now (clear_seen_free_m).
  guidance_.Update(S.p_W, t_k, &history_);
  // 2. Terminal: within the goal tolerance, stop there.
  if ((S.p_W - *goal()).norm() < options_.goal_tolerance_m) return CommitGoalStop(t_k, S, round);
  // 3. Approach: is the goal within one primitive's reach and in sight (no wall seen between)?
  const double reach = options_.library.speed_mps * options_.library.duration_s;
  const bool goal_in_sight = (S.p_W - *goal()).norm() < reach && guidance_.Visible(S.p_W, *goal());
  // 4. The cost model: how primitives are ranked, and the progress they must make.
  const CostModel cost = Costs(S, goal_in_sight);
  // 5. The passes, in order: the first with a feasible primitive that makes progress commits
  //    it with its verified stop. The round reports the committing pass, or else the first.
  //    The nominal levels come fastest first (adaptive speed): the first with a feasible
  //    primitive that makes progress wins, unless a slower level has one that is much better.
  std::optional<Selection> first;
  const char* first_pass = "";
  const std::vector<Pass> passes = Passes(S, t_k + options_.period_s, cost);
  for (std::size_t k = 0; k < passes.size(); ++k) {
    // Every pass stops at its first feasible primitive (Select: the same choice); with the
    // round's details kept or check_all_primitives, the first pass and the narrow one check
    // every primitive (the round's diagnostics).
    const bool first_only = k > 0 && !IsNarrow(passes[k]);
    Selection selection = Select(S, passes[k], cost, kNoBound, first_only);
    d.candidates_evaluated += selection.candidates;
    if (selection.primitive) {
      std::size_t chosen = k;
      const bool level = !IsNarrow(passes[k]);
      for (std::size_t j = k + 1; level && j < passes.size() && !IsNarrow(passes[j]); ++j) {
        // Costed at the faster level's horizon: the same flight time, so a slower level wins
        // only by going somewhere much better, not by looking farther ahead.
        Selection slower =
            Select(S, passes[j], cost, selection.cost - options_.adaptive_speed.slower_margin_m,
                   /*first_only=*/true, passes[k].horizon_s);
        d.candidates_evaluated += slower.candidates;
        if (slower.primitive) {
          selection = std::move(slower);
          chosen = j;
          break;
        }
      }
      const int candidates = d.candidates_evaluated;
      d = Commit(t_k, passes[chosen], std::move(selection), round);
      d.candidates_evaluated = candidates;
      d.queries = history_.query_count() - queries_before;
      if (chosen > 0 && !IsNarrow(passes[chosen])) {
        std::ostringstream reason;
        reason.precision(3);
        reason << "slower: " << passes[chosen].library.speed_mps << " m/s";
        d.reason = reason.str();
        round->diagnostics.reason = d.reason;
      }
      return d;
    }
    if (!first) {
      first = std::move(selection);
      first_pass = passes[k].name;
    }
  }
  round->pass = first_pass;
  round->count_collision = first->count_collision;
  round->count_unknown = first->count_unknown;
  round->count_limits = first->count_limits;
  round->candidates = std::move(first->details);
  d.feasible_count = first->feasible;
  d.queries = history_.query_count() - queries_before;
  d.reason = first->no_progress ? "no feasible primitive makes progress" : "nothing feasible";
  // A start under way is continued only by rounds that commit it: from here the schedule runs
  // into its stop or turns in place, and the next start blends anew. (Continued after a turn in
  // place, a start's last 0.05 s took the vehicle from rest to 1.5 m/s: 0.30 m of tracking error.)
  start_blend_end_s_ = -std::numeric_limits<double>::infinity();
  // 6. Recovery: at rest with nothing feasible, turn in place so that the camera sees more.
  if (CanTurnInPlace(S)) {
    CommitRecoveryTurn(t_k, S, round);
    d.status = PlanStatus::kRecoveryTurn;
    d.reason += ": turn in place";
  } else {
    // 7. Nothing: the committed schedule runs out into its verified stop.
    d.status = PlanStatus::kNoFeasiblePlan;
  }
  RecordSchedule(round);
  return d;
}

PlanDiagnostics ForwardArcPlanner::CommitGoalStop(double t_k, const FlatState& S,
                                                  RoundView* round) {
  // The stop from the takeover state is the stop the previous round verified and committed;
  // its own stop keeps the schedule continuous up to snap.
  const double t_p = options_.period_s;
  auto stop =
      std::make_shared<const ForwardArcPrimitive>(MakeStopPrimitive(S, options_.library.stop));
  auto tail = std::make_shared<const ForwardArcPrimitive>(
      MakeStopPrimitive(stop->Evaluate(t_p), options_.library.stop));
  schedule_.Commit(t_k, t_p, stop, tail);
  goal_reached_ = true;
  round->committed = true;
  RecordSchedule(round);
  PlanDiagnostics d;
  d.status = PlanStatus::kGoalReached;
  d.reason = "stop at the goal";
  return d;
}

ForwardArcPlanner::Pass ForwardArcPlanner::MakePass(const char* name, const FlatState& S,
                                                    double t_s, const LibraryOptions& base,
                                                    double v, double collision_radius_m) const {
  const AdaptiveSpeedOptions& a = options_.adaptive_speed;
  Pass pass{name, base, collision_radius_m, base.duration_s};
  pass.library.speed_mps = v;
  if (!a.enabled) return pass;  // the paper: blend and check over the whole duration
  // Look ahead lookahead_m at most. Blend to the arc over the whole look-ahead (smooth, as
  // the paper), but from below min_speed_mps (the take-off, going again after a stop) as fast
  // as the stop's limits allow (a start is a stop played backwards: the same 7th-order profile,
  // so the same peak acceleration and jerk), and no faster: a start may take longer than the
  // look-ahead (from hover to 5 m/s at 5 m/s²: 2.19 s), checked over the look-ahead.
  pass.horizon_s = std::clamp(a.lookahead_m / v, a.min_blend_s, base.duration_s);
  const double v_S = S.v_W.x() * std::cos(S.yaw) + S.v_W.y() * std::sin(S.yaw);
  double blend_s = pass.horizon_s;
  const double remaining_s = start_blend_end_s_ - t_s;
  if (std::abs(v - start_blend_speed_mps_) < 1e-9 && remaining_s > 1e-3) {
    // The start under way, continued exactly: the blend from S to the same end state at the
    // same end time is the same polynomial (re-blending from mid-acceleration overshoots). In
    // its last period, a primitive must still outlast t_p: the end state, one period on.
    blend_s = std::max(remaining_s, options_.period_s);
    pass.fast_start = true;
  } else if (v_S < a.min_speed_mps && v > v_S) {
    blend_s = std::max(StopDurationClosedForm(v - v_S, base.stop), a.min_blend_s);
    pass.fast_start = true;  // continued by the next rounds (start_blend_end_s_)
  }
  pass.library.duration_s = blend_s;
  return pass;
}

std::vector<ForwardArcPlanner::Pass> ForwardArcPlanner::Passes(const FlatState& S, double t_s,
                                                               const CostModel& cost) const {
  // Approach: slow down when the goal, or (with guidance) the bend of the path where it passes
  // out of sight, is nearer than the library's reach, so that the arcs can still turn there.
  // With adaptive speed the levels take the bends (unless slow_for_bends): a slower level wins
  // where only its arcs turn onto the path; but a goal hidden behind an obstacle is approached
  // by its distance along the path, or the vehicle comes by it at the cap (a goal 3.6 m off,
  // 60 deg abeam, passed at 5 m/s, then circled for 10 s).
  const LibraryOptions& base = options_.library;
  const AdaptiveSpeedOptions& a = options_.adaptive_speed;
  const double reach = base.speed_mps * base.duration_s;
  const bool bends = !a.enabled || a.slow_for_bends;
  const bool goal_in_sight = cost.kind == CostModel::Kind::kClosestApproach;
  const double approach_m =
      goal_in_sight ? cost.to_goal_m
      : bends       ? guidance_.SightDistance(S.p_W, reach, options_.guidance.min_bend_rad)
                    : std::min(reach, cost.to_goal_m);
  // Arcs of radius R = v² / a_lat <= d / 4 can still turn there: the cap, the fastest level.
  // With adaptive speed and a goal in sight, R <= d / (2 |sin β| goal_turn_margin) instead, β
  // the goal's bearing: no slower than needed for a goal ahead. (With a margin of 1 or 1.5 it
  // overshot goals among trunks on the 28 flights of docs/results.md; docs/forward_arc.md.)
  double cap = std::min(base.speed_mps, sight_speed_mps_);
  if (options_.goal_approach_min_speed_mps > 0.0 && approach_m < reach) {
    double turn_radius_m = approach_m / 4.0;
    if (a.enabled && a.goal_turn_margin > 0.0 && goal_in_sight) {
      const Eigen::Vector3d to_goal = *goal() - S.p_W;
      const double bearing =
          std::remainder(std::atan2(to_goal.y(), to_goal.x()) - S.yaw, 2.0 * M_PI);
      const double sine = std::abs(bearing) < M_PI / 2 ? std::abs(std::sin(bearing)) : 1.0;
      turn_radius_m = approach_m / (2.0 * std::max(sine, 1e-6) * a.goal_turn_margin);
    }
    cap = std::clamp(std::sqrt(base.max_lateral_accel_mps2 * turn_radius_m),
                     std::min(options_.goal_approach_min_speed_mps, cap), cap);
  }
  std::vector<Pass> passes;
  const double r_nominal = UnpinnedRadius(S, options_.collision_radius_m);  // one per radius
  if (!a.enabled) {
    passes.push_back(MakePass("nominal", S, t_s, base, cap, r_nominal));
  } else {
    for (double f : a.speed_fractions) {
      const double v = f * cap;
      if (!passes.empty() && (v < a.min_speed_mps || v > passes.back().library.speed_mps - 1e-3)) {
        continue;
      }
      passes.push_back(MakePass("nominal", S, t_s, base, v, r_nominal));
    }
  }
  if (options_.narrow.enabled) {
    // Narrow passage: the same library slower, checked with the smaller radius; with adaptive
    // speed, as levels down to the slow pass's speed.
    const NarrowPassageOptions& narrow = options_.narrow;
    const double slow = std::min(cap, narrow.speed_mps);
    const double r_narrow = UnpinnedRadius(S, narrow.collision_radius_m);
    double last = std::numeric_limits<double>::infinity();
    if (a.enabled) {
      for (double f : a.speed_fractions) {
        const double v = f * std::min(cap, narrow.adaptive_max_speed_mps);
        if (v < slow + 1e-3 || v > last - 1e-3) continue;
        passes.push_back(MakePass("narrow", S, t_s, base, v, r_narrow));
        last = v;
      }
    }
    passes.push_back(MakePass("narrow", S, t_s, base, slow, r_narrow));
  }
  return passes;
}

ForwardArcPlanner::CostModel ForwardArcPlanner::Costs(const FlatState& S,
                                                      bool goal_in_sight) const {
  CostModel model;
  model.kind = goal_in_sight               ? CostModel::Kind::kClosestApproach
               : options_.guidance.enabled ? CostModel::Kind::kCostToGo
                                           : CostModel::Kind::kEuclidean;
  // The progress rule (guidance): a primitive must lower the takeover state's cost-to-go.
  model.to_goal_m = model.kind == CostModel::Kind::kCostToGo ? guidance_.CostToGo(S.p_W)
                                                             : (S.p_W - *goal()).norm();
  model.max_cost = model.kind == CostModel::Kind::kCostToGo
                       ? model.to_goal_m - options_.guidance.min_progress_m
                       : std::numeric_limits<double>::infinity();
  return model;
}

double ForwardArcPlanner::Cost(const CostModel& model, const ForwardArcPrimitive& primitive,
                               double horizon_s) const {
  const Eigen::Vector3d& g = *goal();
  const double T = horizon_s;
  switch (model.kind) {
    case CostModel::Kind::kEuclidean:
      return (g - primitive.Position(T)).norm();
    case CostModel::Kind::kCostToGo:
      return guidance_.CostToGo(primitive.Position(T));
    case CostModel::Kind::kClosestApproach:
      break;
  }
  // Closest approach, sampled at the collision spacing.
  const double dt =
      options_.library.sample_spacing_m / std::max(SpeedBoundOver(primitive, horizon_s), 0.1);
  double best = std::numeric_limits<double>::infinity();
  for (double t = 0.0; t < T + 0.5 * dt; t += dt) {
    best = std::min(best, (g - primitive.Position(std::min(t, T))).norm());
  }
  return best;
}

CandidateVerdict ForwardArcPlanner::Check(const Trajectory& trajectory, double horizon_s,
                                          double speed_bound_mps, double r_coll) {
  // Every kCoarseStride-th sample first, then the others in order, each as it is checked: a
  // primitive that fails mostly runs into its obstacle metres before its end and stays in it,
  // found in a few queries instead of one every sample_spacing_m up to it. The verdict is the
  // same in any order (feasible: every sample free; else the reason of the first sample in
  // this order that is not), and so is the choice.
  const SampleTimes times(0.0, horizon_s, speed_bound_mps, options_.library.sample_spacing_m);
  const auto* arc = dynamic_cast<const ForwardArcPrimitive*>(&trajectory);
  const int n = times.count();
  const int coarse = (n - 1) / kCoarseStride + 1;  // samples 0, s, 2s, ...
  for (int k = 0; k < n; ++k) {
    const int j = k - coarse;  // then the j-th of the others
    const int i = k < coarse ? k * kCoarseStride : j + j / (kCoarseStride - 1) + 1;
    const double t = times[i];
    const QueryStatus s =
        history_.IsFree(arc != nullptr ? arc->Position(t) : trajectory.Evaluate(t).p_W, r_coll);
    if (s == QueryStatus::kFree) continue;
    return s == QueryStatus::kNearObstacle ? CandidateVerdict::kCollision
                                           : CandidateVerdict::kUnknown;
  }
  return CandidateVerdict::kFeasible;
}

bool ForwardArcPlanner::OutOfLimits(const ForwardArcPrimitive& primitive) const {
  constexpr int kSamples = 16;
  // With adaptive speed, a blend that takes over in the middle of an acceleration (a fast
  // start's short one, or one to a faster level) can overshoot the cap, the commanded maximum:
  // that is out of limits too. So is one above the thin-obstacle cap, whose stop would no
  // longer fit where the branch shows (a blend out of a stop under way overshot 1.6 m/s by
  // 65 %). (The paper's fixed-speed library is left as it was.)
  constexpr double kSpeedTolerance = 1.05;
  double max_speed = std::numeric_limits<double>::infinity();
  if (options_.adaptive_speed.enabled) max_speed = kSpeedTolerance * options_.library.speed_mps;
  if (std::isfinite(sight_speed_mps_)) {
    max_speed = std::min(max_speed,
                         kSpeedTolerance * std::min(options_.library.speed_mps, sight_speed_mps_));
  }
  const double T = primitive.duration_s();
  Eigen::Vector3d v_W;
  double yaw;
  for (int k = 1; k <= kSamples; ++k) {
    primitive.VelocityAndYaw(T * k / kSamples, &v_W, &yaw);
    const double forward = v_W.x() * std::cos(yaw) + v_W.y() * std::sin(yaw);
    if (forward < -options_.max_backward_speed_mps || v_W.norm() > max_speed) return true;
  }
  if (options_.max_sideways_speed_mps <= 0.0) return false;
  // More than 45° off the heading (|lateral| > forward) faster than the limit, sampled every
  // 20 ms: a blend's sideways slide lasts a few tenths of a second.
  constexpr double kSidewaysStepS = 0.02;
  const double limit = options_.max_sideways_speed_mps;
  for (double t = kSidewaysStepS; t <= T; t += kSidewaysStepS) {
    primitive.VelocityAndYaw(t, &v_W, &yaw);
    const double c = std::cos(yaw), sn = std::sin(yaw);
    const double forward = v_W.x() * c + v_W.y() * sn;
    const double lateral = -v_W.x() * sn + v_W.y() * c;
    if (std::abs(lateral) > forward && v_W.norm() > limit) return true;
  }
  return false;
}

ForwardArcPlanner::Selection ForwardArcPlanner::Select(const FlatState& S, const Pass& pass,
                                                       const CostModel& cost_model,
                                                       double cost_bound, bool first_only,
                                                       double cost_horizon_s) {
  if (cost_horizon_s < 0.0) cost_horizon_s = pass.horizon_s;
  const double t_p = options_.period_s;
  const bool details = keeps_round_details();
  Selection out;
  BuildLibrary(S, pass.library, &library_);
  const int n = static_cast<int>(library_.size());
  // The paper's cost and the cost-to-go (a path's length) are at least the straight-line
  // distance from the end point to the goal: with a bound, a primitive that cannot be under it
  // is not costed at all. (The closest approach can be nearer than the end point: no bound.)
  const bool euclidean_bounds =
      !std::isinf(cost_bound) && cost_model.kind != CostModel::Kind::kClosestApproach;
  std::vector<double> cost(n, std::numeric_limits<double>::quiet_NaN());
  std::vector<double> straight(n);  // from the end point (at the cost horizon) to the goal
  for (int i = 0; i < n; ++i) {
    straight[i] = (*goal() - library_[i].trajectory.Position(cost_horizon_s)).norm();
  }
  const auto exact_cost = [&](int i) {
    return euclidean_bounds && straight[i] >= cost_bound
               ? std::numeric_limits<double>::infinity()
               : Cost(cost_model, library_[i].trajectory, cost_horizon_s);
  };
  // Cost order, ties by index: the same choice whether or not every primitive is checked.
  // Ranked by the cost-to-go, a primitive is costed only when its straight-line distance to
  // the goal (a lower bound: a path to the goal is no shorter) comes up in that order; at equal
  // values bounds come before costs, so the order is the full sort's. The round's details
  // (and the paper's cost, the closest approach: no bound) cost every primitive.
  using Key = std::tuple<double, int, int>;  // value, 0 = a bound / 1 = the cost, index
  std::priority_queue<Key, std::vector<Key>, std::greater<Key>> queue;
  const bool lazy = !details && cost_model.kind == CostModel::Kind::kCostToGo;
  for (int i = 0; i < n; ++i) {
    if (lazy) {
      queue.emplace(straight[i], 0, i);
    } else {
      cost[i] = exact_cost(i);
      queue.emplace(cost[i], 1, i);
    }
  }
  const auto next_in_cost_order = [&]() {
    while (!queue.empty()) {
      const auto [value, exact, i] = queue.top();
      queue.pop();
      if (exact) return i;
      cost[i] = exact_cost(i);
      queue.emplace(cost[i], 1, i);
    }
    return -1;
  };
  if (details) out.details.assign(n, CandidateView());
  int chosen = -1;
  std::shared_ptr<const ForwardArcPrimitive> chosen_stop;
  // Checks primitive i with its stop, counted in `out` (and its details): feasible or not.
  const auto check = [&](int i, std::shared_ptr<const ForwardArcPrimitive>* stop_out) {
    const ForwardArcPrimitive& prim = library_[i].trajectory;
    ++out.candidates;
    CandidateVerdict verdict =
        OutOfLimits(prim) ? CandidateVerdict::kLimits
                          : Check(prim, pass.horizon_s, SpeedBoundOver(prim, pass.horizon_s),
                                  pass.collision_radius_m);
    bool stop_failed = false;
    std::shared_ptr<const ForwardArcPrimitive> stop;
    if (verdict == CandidateVerdict::kFeasible) {
      // The stop branches off one period in, where the next round takes over.
      StopReport report;
      stop = std::make_shared<const ForwardArcPrimitive>(
          MakeStopPrimitive(prim.Evaluate(t_p), options_.library.stop, &report));
      verdict = report.within_limits ? Check(*stop, stop->duration_s(), stop->SpeedBound_mps(),
                                             pass.collision_radius_m)
                                     : CandidateVerdict::kLimits;
      stop_failed = verdict != CandidateVerdict::kFeasible;
    }
    switch (verdict) {
      case CandidateVerdict::kCollision:
        ++out.count_collision;
        break;
      case CandidateVerdict::kUnknown:
        ++out.count_unknown;
        break;
      case CandidateVerdict::kLimits:
        ++out.count_limits;
        break;
      default:
        break;
    }
    if (verdict == CandidateVerdict::kFeasible) ++out.feasible;
    if (details) {
      CandidateView& view = out.details[i];
      view.trajectory = std::make_shared<const ForwardArcPrimitive>(prim);
      view.stop = stop;
      view.verdict = verdict;
      view.stop_failed = stop_failed;
      view.cost = cost[i];
    }
    *stop_out = std::move(stop);
    return verdict == CandidateVerdict::kFeasible;
  };
  if (lazy && !options_.check_all_primitives && std::isinf(cost_bound)) {
    // Checked before costed: a primitive is checked when its bound comes up, and only a
    // feasible one is costed (the cost-to-go is the dearer part of a level where nothing is
    // feasible) and queued again at its cost. The first cost to come up is then the lowest of
    // the feasible primitives, ties by index: the choice of the cost order below. (No bound:
    // the first level, a level tried after one with nothing feasible, the narrow pass.)
    std::vector<std::shared_ptr<const ForwardArcPrimitive>> stops(n);
    while (!queue.empty()) {
      const auto [value, exact, i] = queue.top();
      queue.pop();
      if (exact) {  // in cost order: every later one costs more
        chosen = i;
        chosen_stop = std::move(stops[i]);
        break;
      }
      if (!check(i, &stops[i])) continue;
      cost[i] = exact_cost(i);
      queue.emplace(cost[i], 1, i);
    }
  } else {
    for (int i = next_in_cost_order(); i >= 0; i = next_in_cost_order()) {
      if (chosen >= 0 && (first_only || !(options_.check_all_primitives || details))) break;
      if (cost[i] > cost_bound) break;  // in cost order: every later one costs more
      std::shared_ptr<const ForwardArcPrimitive> stop;
      if (check(i, &stop) && chosen < 0) {
        chosen = i;
        chosen_stop = std::move(stop);
      }
    }
  }
  if (details) {
    for (int i = 0; i < n; ++i) {
      CandidateView& view = out.details[i];
      if (!view.trajectory) {  // not checked
        view.trajectory = std::make_shared<const ForwardArcPrimitive>(library_[i].trajectory);
        view.cost = cost[i];
      }
    }
  }
  if (chosen >= 0 && cost[chosen] > cost_model.max_cost) {
    // Nothing feasible leads on along the guidance path: stop on the verified stop, then turn.
    out.no_progress = true;
    chosen = -1;
  }
  if (chosen >= 0) {
    out.index = chosen;
    out.cost = cost[chosen];
    out.primitive = std::make_shared<const ForwardArcPrimitive>(library_[chosen].trajectory);
    out.stop = std::move(chosen_stop);
  }
  return out;
}

PlanDiagnostics ForwardArcPlanner::Commit(double t_k, const Pass& pass, Selection selection,
                                          RoundView* round) {
  recovery_sense_ = 0.0;
  verified_radius_m_ = pass.collision_radius_m;
  if (pass.fast_start) {
    start_blend_end_s_ = t_k + options_.period_s + pass.library.duration_s;
    start_blend_speed_mps_ = pass.library.speed_mps;
  } else {
    start_blend_end_s_ = -std::numeric_limits<double>::infinity();
  }
  schedule_.Commit(t_k, options_.period_s, selection.primitive, selection.stop);
  round->committed = true;
  round->pass = pass.name;
  round->verified_radius_m = verified_radius_m_;
  round->count_collision = selection.count_collision;
  round->count_unknown = selection.count_unknown;
  round->count_limits = selection.count_limits;
  round->candidates = std::move(selection.details);
  round->chosen = selection.index;
  round->speed_mps = pass.library.speed_mps;
  RecordSchedule(round);
  PlanDiagnostics d;
  d.status = PlanStatus::kCommitted;
  if (std::string(pass.name) != "nominal") d.reason = std::string(pass.name) + " pass";
  d.feasible_count = selection.feasible;
  d.chosen_index = selection.index;
  d.cost = selection.cost;
  return d;
}

bool ForwardArcPlanner::AtRest(const FlatState& S) {
  // To within what the controller cannot tell apart.
  constexpr double kRestSpeedMps = 0.05, kRestAccelMps2 = 0.1;
  return S.v_W.norm() < kRestSpeedMps && S.a_W.norm() < kRestAccelMps2;
}

bool ForwardArcPlanner::CanTurnInPlace(const FlatState& S) const {
  // At rest: a turn in place then never leaves the point where the verified schedule stopped.
  return options_.recovery_yaw_rate_radps > 0.0 && AtRest(S);
}

void ForwardArcPlanner::CommitRecoveryTurn(double t_k, const FlatState& S, RoundView* round) {
  const double t_p = options_.period_s;
  if (recovery_sense_ == 0.0) {
    // Toward the goal's side, or with guidance the side where its path leads; then on in the
    // same sense.
    const Eigen::Vector3d to_goal = guidance_.PointAhead(2.0) - S.p_W;
    const double cross = std::cos(S.yaw) * to_goal.y() - std::sin(S.yaw) * to_goal.x();
    recovery_sense_ = cross >= 0.0 ? 1.0 : -1.0;
  }
  const ArcCommand turn{0.0, 0.0, recovery_sense_ * options_.recovery_yaw_rate_radps};
  // Its translation is S's own stop (the same velocity polynomial: the command's v_x is 0),
  // so what is left of S's motion dies out as fast as the limits allow, and past it the
  // primitive turns on the spot exactly.
  StopReport stop_report;
  MakeStopPrimitive(S, options_.library.stop, &stop_report);
  auto primitive = std::make_shared<const ForwardArcPrimitive>(S, turn, stop_report.duration_s,
                                                               options_.library.yaw_ramp_s);
  auto stop = std::make_shared<const ForwardArcPrimitive>(
      MakeStopPrimitive(primitive->Evaluate(t_p), options_.library.stop));
  schedule_.Commit(t_k, t_p, primitive, stop);
  round->committed = true;
}

void ForwardArcPlanner::RecordSchedule(RoundView* round) const {
  round->rest_time_s = schedule_.end_time_s();
  if (!keeps_round_details()) return;
  round->guidance_path = guidance_.path();
  if (options_.guidance.enabled) {
    round->guidance_blocked = guidance_.BlockedCells(round->takeover.p_W.head<2>(), 20.0);
    round->guidance_cell_m = guidance_.cell_m();
  }
}

}  // namespace arcnav
