#include "arcnav/baselines/rappids_planner.h"

#include <algorithm>
#include <cmath>
#include <numeric>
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

void RappidsPlanner::DoReset(const FlatState& start, TimeNs t_ns) {
  rng_.seed(options_.seed);
  frame_.reset();
  committed_ = MuellerTrajectory::Hold(start.p_W, start.yaw);
  committed_start_ns_ = t_ns;
  stats_ = {};
}

void RappidsPlanner::DoSetGoal(const Eigen::Vector3d& /*p_WG*/) {}

void RappidsPlanner::DoAddDepthFrame(const DepthFrame& frame) { frame_ = frame; }

TimeNs RappidsPlanner::period_ns() const { return FromSeconds(1.0 / options_.camera_rate_hz); }

FlatState RappidsPlanner::DoReference(TimeNs t_ns) const {
  return committed_.Evaluate(ToSeconds(t_ns - committed_start_ns_));
}

PlanDiagnostics RappidsPlanner::DoPlan(TimeNs t_ns, RoundView* view) {
  PlanDiagnostics diag;
  stats_ = {};
  auto finish = [&](PlanStatus status, const char* reason = "") {
    diag.status = status;
    diag.reason = reason;
    view->count_collision = stats_.collision_blocked;
    view->count_limits = stats_.input_infeasible;
    view->verified_radius_m = options_.collision.r_plan_m;
    view->rest_time_s = ToSeconds(committed_start_ns_) + committed_.duration_s();
    return diag;
  };
  if (!goal() || !frame_) {
    return finish(PlanStatus::kWaitingForData, !goal() ? "no goal yet" : "no depth frame yet");
  }
  const Eigen::Vector3d& g = *goal();
  if ((committed_.Evaluate(committed_.duration_s()).p_W - g).norm() <= options_.goal_tolerance_m) {
    return finish(PlanStatus::kGoalReached);
  }

  const FlatState start = Reference(t_ns);
  const DepthFrame& frame = *frame_;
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

  struct Candidate {
    Eigen::Vector3d p_W;
    double duration_s;
    double cost;
  };
  std::vector<Candidate> candidates(n);
  for (int i = 0; i < n; ++i) {
    Candidate& c = candidates[i];
    if (i < n_goal) {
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
  stats_.goal_candidates = n_goal;
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return candidates[a].cost < candidates[b].cost; });

  if (!partitioner_) {
    partitioner_ = std::make_unique<PyramidPartitioner>(frame, options_.collision);
  } else {
    partitioner_->Reset(frame);
  }
  PyramidPartitioner& partitioner = *partitioner_;
  const MuellerTrajectory::YawRule yaw{start.yaw, options_.yaw_min_speed_mps};
  diag.candidates_evaluated = n;
  for (int idx : order) {
    const Candidate& c = candidates[idx];
    ++stats_.candidates_checked;
    MuellerTrajectory trajectory = MuellerTrajectory::ToRest(start, c.p_W, c.duration_s, yaw);
    if (CheckInputFeasibility(trajectory, options_.limits) != InputFeasibility::kFeasible) {
      ++stats_.input_infeasible;
      continue;
    }
    if (!partitioner.IsCollisionFree(trajectory)) {
      ++stats_.collision_blocked;
      continue;
    }
    ++diag.feasible_count;
    diag.chosen_index = idx;
    diag.cost = c.cost;
    committed_ = std::move(trajectory);
    committed_start_ns_ = t_ns;
    view->committed = true;
    if (keeps_round_details()) {
      // RAPPIDS stops at the first feasible candidate in cost order: only it is kept.
      CandidateView chosen;
      chosen.trajectory = std::make_shared<const MuellerTrajectory>(committed_);
      chosen.verdict = CandidateVerdict::kFeasible;
      chosen.cost = c.cost;
      view->candidates.push_back(std::move(chosen));
      view->chosen = 0;
    }
    break;
  }
  diag.queries = partitioner.containment_checks();
  stats_.pyramids_grown = partitioner.pyramids_grown();
  stats_.pyramids_failed = partitioner.grow_failures();
  return finish(diag.chosen_index >= 0 ? PlanStatus::kCommitted : PlanStatus::kNoFeasiblePlan);
}

}  // namespace arcnav
