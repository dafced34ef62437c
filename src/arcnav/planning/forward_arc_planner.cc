#include "arcnav/planning/forward_arc_planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {

void NarrowPassageOptions::Validate(const std::string& path) const {
  CheckInRange(path + ".speed_mps", speed_mps, 0.1, 100.0);
  CheckInRange(path + ".collision_radius_m", collision_radius_m, 0.05, 5.0);
}

void ForwardArcOptions::Validate(const std::string& path) const {
  library.Validate(path + ".library");
  CheckInRange(path + ".period_s", period_s, 1e-3, 1.0);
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
  narrow.Validate(path + ".narrow");
  ARCNAV_THROW_UNLESS(narrow.collision_radius_m <= collision_radius_m,
                      path << ".narrow.collision_radius_m (" << narrow.collision_radius_m
                           << ") must not exceed " << path << ".collision_radius_m ("
                           << collision_radius_m << ")");
}

const char* ToString(PrimitiveVerdict verdict) {
  switch (verdict) {
    case PrimitiveVerdict::kFeasible:
      return "feasible";
    case PrimitiveVerdict::kCollision:
      return "collision";
    case PrimitiveVerdict::kUnknown:
      return "unknown";
    case PrimitiveVerdict::kLimits:
      return "limits";
    case PrimitiveVerdict::kNotChecked:
      return "not_checked";
  }
  return "?";
}

ForwardArcPlanner::ForwardArcPlanner(const ForwardArcOptions& options)
    : options_(options),
      period_ns_(FromSeconds(options.period_s)),
      history_((options.Validate(), options.history)),
      guidance_(options.guidance) {
  Reset(FlatState(), 0);
}

void ForwardArcPlanner::Reset(const FlatState& start, TimeNs t_ns) {
  ARCNAV_THROW_UNLESS(start.AllFinite(), "forward_arc: non-finite start state");
  schedule_.Reset(start, ToSeconds(t_ns));
  history_.Clear();
  guidance_.Clear();
  p_WG_.reset();
  p_last_ = start.p_W;
  odometry_.Reset();
  goal_reached_ = false;
  recovery_sense_ = 0.0;
  round_ = ForwardArcRound();
}

void ForwardArcPlanner::SetGoal(const Eigen::Vector3d& p_WG) {
  ARCNAV_THROW_UNLESS(p_WG.allFinite(), "forward_arc: non-finite goal");
  p_WG_ = p_WG;
  goal_reached_ = false;
  guidance_.SetGoal(p_WG, p_last_);  // with guidance disabled it only keeps the goal
}

void ForwardArcPlanner::AddDepthFrame(const DepthFrame& frame) {
  history_.Insert(frame);  // validates the frame
  guidance_.Insert(frame);
}

void ForwardArcPlanner::AddOdometry(const Odometry& odometry) {
  // The planner plans on its own reference (the paper); odometry is validated so that a
  // broken estimator is reported, and kept for adapters.
  odometry_.Check(odometry, "forward_arc");
}

FlatState ForwardArcPlanner::Reference(TimeNs t_ns) const {
  return schedule_.Evaluate(ToSeconds(t_ns));
}

PrimitiveVerdict ForwardArcPlanner::Check(const Trajectory& trajectory, double t0_s, double t1_s,
                                          double speed_bound_mps, double r_coll) {
  samples_.clear();
  AppendSamplePositions(trajectory, t0_s, t1_s, speed_bound_mps, options_.library.sample_spacing_m,
                        &samples_);
  const BatchResult r = history_.IsFreeBatch(samples_, r_coll);
  if (r.first_failure < 0) return PrimitiveVerdict::kFeasible;
  return r.status == QueryStatus::kNearObstacle ? PrimitiveVerdict::kCollision
                                                : PrimitiveVerdict::kUnknown;
}

bool ForwardArcPlanner::MovesBackward(const ForwardArcPrimitive& primitive) const {
  constexpr int kSamples = 16;
  const double T = primitive.duration_s();
  for (int k = 1; k <= kSamples; ++k) {
    const FlatState s = primitive.Evaluate(T * k / kSamples);
    const double forward = s.v_W.x() * std::cos(s.yaw) + s.v_W.y() * std::sin(s.yaw);
    if (forward < -options_.max_backward_speed_mps) return true;
  }
  return false;
}

double ForwardArcPlanner::Cost(const ForwardArcPrimitive& primitive, bool near_goal) const {
  const Eigen::Vector3d& g = *p_WG_;
  const double T = primitive.duration_s();
  // Disabled (or without a path), the cost-to-go is the paper's ‖g − γ(T)‖.
  if (!near_goal) return guidance_.CostToGo(primitive.Position(T));
  // Closest approach, sampled at the collision spacing.
  const double dt = options_.library.sample_spacing_m / std::max(primitive.SpeedBound_mps(), 0.1);
  double best = std::numeric_limits<double>::infinity();
  for (double t = 0.0; t < T + 0.5 * dt; t += dt) {
    best = std::min(best, (g - primitive.Position(std::min(t, T))).norm());
  }
  return best;
}

ForwardArcPlanner::Selection ForwardArcPlanner::Select(const FlatState& S,
                                                       const LibraryOptions& library, double r_coll,
                                                       bool near_goal, double max_cost,
                                                       ForwardArcRound* round) {
  const double t_p = options_.period_s;
  Selection out;
  BuildLibrary(S, library, &library_);
  const int n = static_cast<int>(library_.size());
  std::vector<double> cost(n);
  for (int i = 0; i < n; ++i) cost[i] = Cost(library_[i].trajectory, near_goal);
  // Cost order, ties by index: the same choice whether or not every primitive is checked.
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return cost[a] < cost[b]; });

  round->primitives.assign(options_.keep_round_details ? n : 0, PrimitiveRecord());
  round->count_collision = round->count_unknown = round->count_limits = 0;
  round->no_progress = false;
  round->collision_radius_m = r_coll;
  int chosen = -1;
  std::shared_ptr<const ForwardArcPrimitive> chosen_stop;
  for (int i : order) {
    if (chosen >= 0 && !options_.check_all_primitives) break;
    const ForwardArcPrimitive& prim = library_[i].trajectory;
    ++out.candidates;
    PrimitiveVerdict verdict =
        MovesBackward(prim) ? PrimitiveVerdict::kLimits
                            : Check(prim, 0.0, prim.duration_s(), prim.SpeedBound_mps(), r_coll);
    bool stop_failed = false;
    std::shared_ptr<const ForwardArcPrimitive> stop;
    if (verdict == PrimitiveVerdict::kFeasible || options_.keep_round_details) {
      StopReport report;
      stop = std::make_shared<const ForwardArcPrimitive>(
          MakeStopPrimitive(prim.Evaluate(t_p), options_.library.stop, &report));
      if (verdict == PrimitiveVerdict::kFeasible) {
        if (!report.within_limits) {
          verdict = PrimitiveVerdict::kLimits;
        } else {
          verdict = Check(*stop, 0.0, stop->duration_s(), stop->SpeedBound_mps(), r_coll);
        }
        stop_failed = verdict != PrimitiveVerdict::kFeasible;
      }
    }
    switch (verdict) {
      case PrimitiveVerdict::kCollision:
        ++round->count_collision;
        break;
      case PrimitiveVerdict::kUnknown:
        ++round->count_unknown;
        break;
      case PrimitiveVerdict::kLimits:
        ++round->count_limits;
        break;
      default:
        break;
    }
    if (verdict == PrimitiveVerdict::kFeasible) {
      ++out.feasible;
      if (chosen < 0) {
        chosen = i;
        chosen_stop = stop;
      }
    }
    if (options_.keep_round_details) {
      PrimitiveRecord& rec = round->primitives[i];
      rec.command = library_[i].command;
      rec.verdict = verdict;
      rec.stop_failed = stop_failed;
      rec.cost = cost[i];
      rec.primitive = std::make_shared<const ForwardArcPrimitive>(prim);
      rec.stop = stop;
    }
  }
  if (options_.keep_round_details) {
    for (int i = 0; i < n; ++i) {
      PrimitiveRecord& rec = round->primitives[i];
      if (!rec.primitive) {
        rec.command = library_[i].command;
        rec.cost = cost[i];
        rec.primitive = std::make_shared<const ForwardArcPrimitive>(library_[i].trajectory);
      }
    }
  }
  if (chosen >= 0 && cost[chosen] > max_cost) {
    // Nothing feasible leads on along the guidance path: stop on the verified stop, then turn.
    round->no_progress = true;
    chosen = -1;
  }
  out.chosen = chosen;
  if (chosen >= 0) {
    out.cost = cost[chosen];
    out.stop = chosen_stop;
  }
  return out;
}

PlanDiagnostics ForwardArcPlanner::Plan(TimeNs t_ns) {
  PlanDiagnostics d;
  const std::int64_t queries_before = history_.query_count();
  const double t_k = ToSeconds(t_ns);
  const double t_p = options_.period_s;
  round_ = ForwardArcRound();
  round_.t_k_s = t_k;
  schedule_.PruneBefore(t_k - 1.0);
  if (!p_WG_ || history_.empty()) {
    d.status = PlanStatus::kWaitingForData;
    return d;
  }
  if (goal_reached_) {
    d.status = PlanStatus::kGoalReached;
    return d;
  }
  const FlatState S = schedule_.Evaluate(t_k + t_p);
  round_.takeover = S;
  p_last_ = S.p_W;
  const Eigen::Vector3d& g = *p_WG_;
  guidance_.Update(S.p_W, t_k);
  if (options_.keep_round_details) round_.guidance_path = guidance_.path();

  if ((S.p_W - g).norm() < options_.goal_tolerance_m) {
    // Terminal: stop here. The stop's own stop keeps the schedule continuous up to snap.
    auto stop =
        std::make_shared<const ForwardArcPrimitive>(MakeStopPrimitive(S, options_.library.stop));
    auto tail = std::make_shared<const ForwardArcPrimitive>(
        MakeStopPrimitive(stop->Evaluate(t_p), options_.library.stop));
    schedule_.Commit(t_k, t_p, stop, tail);
    goal_reached_ = true;
    d.status = PlanStatus::kGoalReached;
    return d;
  }

  const double d_goal = (S.p_W - g).norm();
  const double reach = options_.library.speed_mps * options_.library.duration_s;
  // Within reach, and (with guidance) with no wall seen in between.
  const bool near_goal = d_goal < reach && guidance_.Visible(S.p_W, g);
  round_.goal_in_sight = near_goal;
  LibraryOptions library = options_.library;
  // Approach: slow down when the goal, or (with guidance) the bend of the path where it passes
  // out of sight, is nearer than the library's reach, so that the arcs can still turn there.
  const double approach_m =
      near_goal ? d_goal : guidance_.SightDistance(S.p_W, reach, options_.guidance.min_bend_rad);
  if (options_.goal_approach_min_speed_mps > 0.0 && approach_m < reach) {
    library.speed_mps = std::clamp(
        std::sqrt(library.max_lateral_accel_mps2 * approach_m / 4.0),
        std::min(options_.goal_approach_min_speed_mps, library.speed_mps), library.speed_mps);
  }
  // The progress rule (guidance): a primitive must lower the takeover state's cost-to-go.
  const double max_cost = options_.guidance.enabled && !near_goal
                              ? guidance_.CostToGo(S.p_W) - options_.guidance.min_progress_m
                              : std::numeric_limits<double>::infinity();
  Selection sel = Select(S, library, options_.collision_radius_m, near_goal, max_cost, &round_);
  d.candidates_evaluated = sel.candidates;
  if (sel.chosen < 0 && options_.narrow.enabled) {
    // Narrow passage: the same library slower, checked with the smaller radius. round_ keeps
    // the nominal pass unless this one commits.
    LibraryOptions slow = library;
    slow.speed_mps = std::min(slow.speed_mps, options_.narrow.speed_mps);
    ForwardArcRound narrow_round = round_;
    const Selection narrow_sel =
        Select(S, slow, options_.narrow.collision_radius_m, near_goal, max_cost, &narrow_round);
    d.candidates_evaluated += narrow_sel.candidates;
    if (narrow_sel.chosen >= 0) {
      sel = narrow_sel;
      round_ = std::move(narrow_round);
      round_.narrow = true;
    }
  }
  d.feasible_count = sel.feasible;
  d.queries = history_.query_count() - queries_before;
  const int chosen = sel.chosen;
  round_.chosen = chosen;
  d.chosen_index = chosen;
  if (chosen < 0) {
    d.status = PlanStatus::kNoFeasiblePlan;
    // Recovery: at rest with nothing feasible, turn in place to look around. Zero translation,
    // so the schedule stays on the point that was verified when the stop was committed.
    constexpr double kRestSpeed = 0.05, kRestAccel = 0.1;
    if (options_.recovery_yaw_rate_radps > 0.0 && S.v_W.norm() < kRestSpeed &&
        S.a_W.norm() < kRestAccel) {
      if (recovery_sense_ == 0.0) {
        // Toward the goal's side, or with guidance the side where its path leads.
        const Eigen::Vector3d to_goal = guidance_.PointAhead(2.0) - S.p_W;
        const double cross = std::cos(S.yaw) * to_goal.y() - std::sin(S.yaw) * to_goal.x();
        recovery_sense_ = cross >= 0.0 ? 1.0 : -1.0;
      }
      const ArcCommand turn{0.0, 0.0, recovery_sense_ * options_.recovery_yaw_rate_radps};
      auto primitive = std::make_shared<const ForwardArcPrimitive>(
          S, turn, options_.library.duration_s, options_.library.yaw_ramp_s);
      auto stop = std::make_shared<const ForwardArcPrimitive>(
          MakeStopPrimitive(primitive->Evaluate(t_p), options_.library.stop));
      schedule_.Commit(t_k, t_p, primitive, stop);
      round_.recovery_turn = true;
    }
    return d;
  }
  recovery_sense_ = 0.0;
  schedule_.Commit(
      t_k, t_p, std::make_shared<const ForwardArcPrimitive>(library_[chosen].trajectory), sel.stop);
  d.cost = sel.cost;
  d.status = PlanStatus::kCommitted;
  return d;
}

}  // namespace arcnav
