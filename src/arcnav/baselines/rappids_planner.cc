#include "arcnav/baselines/rappids_planner.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {

void RappidsOptions::Validate(const std::string& path) const {
  CheckInRange(path + ".speed_mps", speed_mps, 0.1, 30.0);
  CheckInRange(path + ".reference_speed_mps", reference_speed_mps, 0.1, 30.0);
  CheckInRange(path + ".depth_speed_exponent", depth_speed_exponent, 0.0, 1.0);
  CheckPositive(path + ".depth_min_m", depth_min_m);
  CheckPositive(path + ".depth_max_m", depth_max_m);
  if (!(depth_max_m >= depth_min_m))
    throw InputError(path + ".depth_max_m: must be >= depth_min_m");
  CheckPositive(path + ".duration_min_s", duration_min_s);
  CheckPositive(path + ".duration_max_s", duration_max_s);
  if (!(duration_max_s >= duration_min_s)) {
    throw InputError(path + ".duration_max_s: must be >= duration_min_s");
  }
  CheckAtLeast(path + ".budget_candidates", budget_candidates, 1);
  CheckInRange(path + ".camera_rate_hz", camera_rate_hz, 1.0, 1000.0);
  CheckInRange("vehicle.radius_m", vehicle_radius_m, 0.01, 10.0);
  CheckNonNegative(path + ".yaw_min_speed_mps", yaw_min_speed_mps);
  CheckPositive(path + ".goal_tolerance_m", goal_tolerance_m);
  CheckInRange(path + ".goal_candidate_fraction", goal_candidate_fraction, 0.0, 1.0);
  CheckInRange(path + ".max_speed_ratio", max_speed_ratio, 0.5, 10.0);
  collision.Validate(path + ".collision");
  limits.Validate(path + ".limits");
  ARCNAV_THROW_UNLESS(collision.r_plan_m >= vehicle_radius_m,
                      path << ".collision.r_plan_m (" << collision.r_plan_m
                           << ") must be at least the vehicle's radius vehicle.radius_m ("
                           << vehicle_radius_m << ")");
  if (depth_min_m * DepthScale() < collision.min_collision_distance_m) {
    throw InputError(path + ".depth_min_m: scaled minimum depth " +
                     std::to_string(depth_min_m * DepthScale()) +
                     " m is below collision.min_collision_distance_m");
  }
}

double RappidsOptions::DepthScale() const {
  return std::pow(speed_mps / reference_speed_mps, depth_speed_exponent);
}

double RappidsOptions::DurationScale() const {
  return DepthScale() * reference_speed_mps / speed_mps;
}

RappidsPlanner::RappidsPlanner(const RappidsOptions& options) : options_(options) {
  options_.Validate();
  Reset(FlatState{}, 0);
}

double RappidsPlanner::Uniform(double lo, double hi) {
  // 53 random bits: the same stream on every platform (std::uniform_real_distribution is not
  // specified bit-exactly).
  const double u = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
  return lo + (hi - lo) * u;
}

MuellerTrajectory RappidsPlanner::StopFrom(const FlatState& start) const {
  // The shortest duration on a ladder from the shortest sampled one that passes Mueller's
  // input test; the longest tried if none does.
  const MuellerTrajectory::YawRule yaw{start.yaw, options_.yaw_min_speed_mps};
  MuellerEndState rest;
  rest.v_W = Eigen::Vector3d::Zero();
  rest.a_W = Eigen::Vector3d::Zero();
  double duration_s = options_.duration_min_s * options_.DurationScale();
  constexpr int kSteps = 16;
  constexpr double kFactor = 1.25;
  for (int i = 0;; ++i, duration_s *= kFactor) {
    MuellerTrajectory stop(start, rest, duration_s, yaw);
    if (i + 1 == kSteps ||
        CheckInputFeasibility(stop, options_.limits) == InputFeasibility::kFeasible) {
      return stop;
    }
  }
}

void RappidsPlanner::DoReset(const FlatState& start, TimeNs t_ns) {
  rng_.seed(options_.seed);
  frame_.reset();
  const bool at_rest = start.v_W.isZero(0.0) && start.a_W.isZero(0.0);
  committed_ = at_rest ? MuellerTrajectory::Hold(start.p_W, start.yaw) : StopFrom(start);
  committed_start_ns_ = t_ns;
  verified_ = false;
  stats_ = {};
}

void RappidsPlanner::DoSetGoal(const Eigen::Vector3d& /*p_WG*/) {}

void RappidsPlanner::DoAddDepthFrame(const DepthFrame& frame) { frame_ = frame; }

TimeNs RappidsPlanner::period_ns() const { return FromSeconds(1.0 / options_.camera_rate_hz); }

FlatState RappidsPlanner::DoReference(TimeNs t_ns) const {
  return committed_.Evaluate(ToSeconds(t_ns - committed_start_ns_));
}

int RappidsPlanner::DrawCandidates(const FlatState& start, const DepthFrame& frame,
                                   const Eigen::Vector3d& g) {
  const CameraIntrinsics& k = frame.intrinsics;
  const double k_d = options_.DepthScale(), k_T = options_.DurationScale();
  const double d_lo = options_.depth_min_m * k_d, d_hi = options_.depth_max_m * k_d;
  const double T_lo = options_.duration_min_s * k_T, T_hi = options_.duration_max_s * k_T;
  // Terminal behaviour: the goal itself is a candidate when it is in the sampled depth band
  // (at least the minimum collision distance ahead, so its check is meaningful).
  const double goal_depth = (frame.X_WC.inverse() * g).z();
  const bool goal_in_reach = goal_depth >= options_.collision.min_collision_distance_m &&
                             goal_depth <= d_hi && (g - start.p_W).norm() <= 2.0 * d_hi;
  const int n = options_.budget_candidates;
  const int n_goal =
      goal_in_reach
          ? std::max(1, static_cast<int>(std::lround(options_.goal_candidate_fraction * n)))
          : 0;
  candidates_.resize(n);
  for (int i = 0; i < n; ++i) {
    Candidate& c = candidates_[i];
    c.at_goal = i < n_goal;
    if (c.at_goal) {
      c.p_W = g;
    } else {
      const double u = Uniform(-0.5, k.width_px - 0.5);
      const double v = Uniform(-0.5, k.height_px - 0.5);
      const double d = Uniform(d_lo, d_hi);
      const Eigen::Vector3d p_C(d * (u - k.cx_px) / k.fx_px, d * (v - k.cy_px) / k.fy_px, d);
      c.p_W = frame.X_WC * p_C;
    }
    c.duration_s = Uniform(T_lo, T_hi);
    c.cost = (c.p_W - g).norm();
  }
  return n_goal;
}

CandidateVerdict RappidsPlanner::Examine(const FlatState& start, const Candidate& c,
                                         std::optional<PyramidVerdict>* goal_end_point,
                                         std::optional<MuellerTrajectory>* trajectory) {
  PyramidPartitioner& partitioner = *partitioner_;
  const auto pyramid_verdict = [&](PyramidVerdict v) {
    if (v == PyramidVerdict::kOutsideView) {
      ++stats_.outside_view;
      return CandidateVerdict::kUnknown;
    }
    ++stats_.collision_blocked;
    return CandidateVerdict::kCollision;
  };
  // The cheapest tests first: the peak speed — bounded below by the mean speed ‖Δp‖/T, which
  // needs no trajectory, then exactly from the coefficients —, then the end point (one
  // footprint test: no trajectory through a point no pyramid can hold is free; sampled end
  // points and the goal in reach are at least min_collision_distance_m deep, so checked), then
  // Mueller's recursive input test and the pyramid walk.
  const double speed_limit =
      std::max(options_.max_speed_ratio * options_.speed_mps, start.v_W.norm()) + 1e-9;
  if ((c.p_W - start.p_W).norm() > speed_limit * c.duration_s) {
    ++stats_.speed_rejected;
    return CandidateVerdict::kLimits;
  }
  const MuellerTrajectory::YawRule yaw{start.yaw, options_.yaw_min_speed_mps};
  trajectory->emplace(MuellerTrajectory::ToRest(start, c.p_W, c.duration_s, yaw));
  if (!SpeedWithin(**trajectory, speed_limit)) {
    ++stats_.speed_rejected;
    return CandidateVerdict::kLimits;
  }
  const Eigen::Vector3d end_C = partitioner.frame().X_WC.inverse() * c.p_W;
  if (end_C.z() >= options_.collision.min_collision_distance_m) {
    std::optional<PyramidVerdict> own;
    std::optional<PyramidVerdict>& end_point = c.at_goal ? *goal_end_point : own;
    if (!end_point) end_point = partitioner.PointHoldable(end_C);
    if (*end_point != PyramidVerdict::kFree) {
      ++stats_.end_point_blocked;
      return pyramid_verdict(*end_point);
    }
  }
  ++stats_.full_checks;
  if (CheckInputFeasibility(**trajectory, options_.limits) != InputFeasibility::kFeasible) {
    ++stats_.input_infeasible;
    return CandidateVerdict::kLimits;
  }
  const PyramidVerdict walk = partitioner.Check(**trajectory);
  if (walk != PyramidVerdict::kFree) return pyramid_verdict(walk);
  return CandidateVerdict::kFeasible;
}

PlanDiagnostics RappidsPlanner::DoPlan(TimeNs t_ns, RoundView* view) {
  PlanDiagnostics diag;
  stats_ = {};
  const FlatState start = Reference(t_ns);
  view->takeover = start;
  auto finish = [&](PlanStatus status, const char* reason) {
    diag.status = status;
    diag.reason = reason;
    view->count_collision = stats_.collision_blocked;
    view->count_unknown = stats_.outside_view;
    view->count_limits = stats_.speed_rejected + stats_.input_infeasible;
    view->verified_radius_m = verified_ ? options_.collision.r_plan_m : 0.0;
    view->rest_time_s = ToSeconds(committed_start_ns_) + committed_.duration_s();
    return diag;
  };
  if (!goal() || !frame_) {
    return finish(PlanStatus::kWaitingForData, !goal() ? "no goal yet" : "no depth frame yet");
  }
  const Eigen::Vector3d& g = *goal();
  if ((committed_.Evaluate(committed_.duration_s()).p_W - g).norm() <= options_.goal_tolerance_m) {
    return finish(PlanStatus::kGoalReached, "stopped at the goal");
  }

  const DepthFrame& frame = *frame_;
  stats_.goal_candidates = DrawCandidates(start, frame, g);
  const int n = static_cast<int>(candidates_.size());
  diag.candidates_evaluated = n;
  // Increasing cost, ties in draw order (as a stable sort would give), lazily: a round
  // usually stops after a few tens of the candidates.
  order_.resize(n);
  for (int i = 0; i < n; ++i) order_[i] = {candidates_[i].cost, i};
  const auto later = std::greater<std::pair<double, int>>();
  std::make_heap(order_.begin(), order_.end(), later);

  if (!partitioner_) {
    partitioner_ = std::make_unique<PyramidPartitioner>(frame, options_.collision);
  } else {
    partitioner_->Reset(frame);
  }
  std::optional<PyramidVerdict> goal_end_point;
  examined_.clear();
  for (auto heap_end = order_.end(); heap_end != order_.begin(); --heap_end) {
    std::pop_heap(order_.begin(), heap_end, later);
    const int idx = (heap_end - 1)->second;
    const Candidate& c = candidates_[idx];
    ++stats_.candidates_checked;
    std::optional<MuellerTrajectory> trajectory;
    const CandidateVerdict verdict = Examine(start, c, &goal_end_point, &trajectory);
    if (keeps_round_details()) {
      CandidateView seen;
      seen.trajectory = std::make_shared<const MuellerTrajectory>(
          trajectory ? *trajectory
                     : MuellerTrajectory::ToRest(
                           start, c.p_W, c.duration_s,
                           MuellerTrajectory::YawRule{start.yaw, options_.yaw_min_speed_mps}));
      seen.verdict = verdict;
      seen.cost = c.cost;
      examined_.push_back(std::move(seen));
    }
    if (verdict != CandidateVerdict::kFeasible) continue;
    ++diag.feasible_count;
    diag.chosen_index = idx;
    diag.cost = c.cost;
    committed_ = std::move(*trajectory);
    committed_start_ns_ = t_ns;
    verified_ = true;
    view->committed = true;
    if (keeps_round_details()) {
      // The generic view shows the committed trajectory only (RAPPIDS stops at the first
      // feasible candidate; a replay page of every rejected one would grow with the budget);
      // examined() keeps them all.
      view->candidates.push_back(examined_.back());
      view->chosen = 0;
    }
    break;
  }
  PyramidPartitioner& partitioner = *partitioner_;
  diag.queries = partitioner.containment_checks();
  stats_.pyramids_grown = partitioner.pyramids_grown();
  stats_.pyramids_failed = partitioner.grow_failures();
  if (diag.chosen_index < 0) return finish(PlanStatus::kNoFeasiblePlan, "nothing feasible");
  return finish(PlanStatus::kCommitted,
                candidates_[diag.chosen_index].at_goal ? "to the goal" : "");
}

}  // namespace arcnav
