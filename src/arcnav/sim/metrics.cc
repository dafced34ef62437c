#include "arcnav/sim/metrics.h"

#include <algorithm>
#include <cmath>

namespace arcnav {
namespace {
// Speeds below this count as "at rest" for the stop counter; above kMovingSpeed the vehicle
// counts as moving again (hysteresis so hovering noise is not counted as many stops).
constexpr double kRestSpeed = 0.1;
constexpr double kMovingSpeed = 0.5;
// Stops within this distance of the goal are arrivals, not stops.
constexpr double kArrivalRadius = 1.5;
// The time breakdown (TimeBreakdown): cruise is at least this fraction of the commanded speed,
// rest and turning in place below kRestSpeed, turning above this yaw rate, and the goal
// approach begins within the commanded speed times this (a 2 s primitive's reach).
constexpr double kCruiseFraction = 0.8;
constexpr double kTurnRateRadps = 0.1;
constexpr double kApproachHorizonS = 2.0;
// The take-off ends at the cruise fraction of the commanded speed or this far from the start,
// whichever comes first (a vehicle that starts in clutter is slow, not taking off).
constexpr double kTakeOffDistanceM = 5.0;
}  // namespace

const char* ToString(TrialOutcome outcome) {
  switch (outcome) {
    case TrialOutcome::kSuccess:
      return "success";
    case TrialOutcome::kCollision:
      return "collision";
    case TrialOutcome::kTimeout:
      return "timeout";
  }
  return "unknown";
}

MetricsRecorder::MetricsRecorder(const Eigen::Vector3d& p_WG, double vehicle_radius_m,
                                 double speed_mps)
    : p_WG_(p_WG), vehicle_radius_m_(vehicle_radius_m), speed_mps_(speed_mps) {}

void MetricsRecorder::AddVehicleSample(double t_s, const Eigen::Vector3d& p_WB,
                                       const Eigen::Vector3d& v_WB, double yaw_rate_radps,
                                       double distance_to_surface_m,
                                       const Eigen::Vector3d& p_ref_W) {
  {
    // The time since the last sample (from 0 for the first) goes to one part of the breakdown.
    const double dt = t_s - (has_vehicle_sample_ ? last_vehicle_t_s_ : 0.0);
    const double speed = v_WB.norm();
    if (!has_vehicle_sample_) p_start_W_ = p_WB;
    reached_cruise_ = reached_cruise_ || speed >= kCruiseFraction * speed_mps_ ||
                      (p_WB - p_start_W_).norm() > kTakeOffDistanceM;
    in_goal_approach_ = in_goal_approach_ || (p_WB - p_WG_).norm() < speed_mps_ * kApproachHorizonS;
    double* part = &time_.cruise_s;
    if (speed < kRestSpeed) {
      part =
          std::abs(yaw_rate_radps) < kTurnRateRadps ? &time_.at_rest_s : &time_.turning_in_place_s;
    } else if (!reached_cruise_) {
      part = &time_.take_off_s;
    } else if (in_goal_approach_) {
      part = &time_.goal_approach_s;
    } else if (narrow_round_) {
      part = &time_.narrow_pass_s;
    } else if (speed < kCruiseFraction * speed_mps_) {
      part = &time_.below_80pct_s;
    }
    *part += dt;
  }
  if (has_vehicle_sample_) path_length_m_ += (p_WB - last_p_WB_).norm();
  has_vehicle_sample_ = true;
  last_vehicle_t_s_ = t_s;
  last_p_WB_ = p_WB;
  const double speed = v_WB.norm();
  max_speed_mps_ = std::max(max_speed_mps_, speed);
  min_distance_m_ = std::min(min_distance_m_, distance_to_surface_m);
  max_tracking_error_m_ = std::max(max_tracking_error_m_, (p_WB - p_ref_W).norm());
  if (speed > kMovingSpeed) {
    moving_ = true;
  } else if (moving_ && speed < kRestSpeed) {
    moving_ = false;
    if ((p_WB - p_WG_).norm() > kArrivalRadius) ++stops_;
  }
}

void MetricsRecorder::AddReferenceSample(double t_s, const FlatState& reference) {
  const double jerk_sq = reference.j_W.squaredNorm();
  // Trapezoidal rule on the control-rate samples.
  if (has_reference_sample_)
    control_effort_ += 0.5 * (jerk_sq + last_jerk_sq_) * (t_s - last_ref_t_s_);
  has_reference_sample_ = true;
  last_ref_t_s_ = t_s;
  last_jerk_sq_ = jerk_sq;
}

void MetricsRecorder::AddPlanRound(const PlanDiagnostics& d, bool narrow) {
  narrow_round_ = narrow;
  planner_ms_.push_back(d.compute_ms);
  if (FoundNothingFeasible(d.status)) ++rounds_no_feasible_;
  if (d.status == PlanStatus::kEmergencyStop) ++emergency_stops_;
  if (d.candidates_evaluated > 0) {
    feasible_fraction_sum_ += static_cast<double>(d.feasible_count) / d.candidates_evaluated;
  }
}

TrialMetrics MetricsRecorder::Finish(TrialOutcome outcome, double flight_time_s) const {
  TrialMetrics m;
  m.outcome = outcome;
  m.flight_time_s = flight_time_s;
  m.path_length_m = path_length_m_;
  m.control_effort = control_effort_;
  m.max_speed_mps = max_speed_mps_;
  m.mean_speed_mps = flight_time_s > 0.0 ? path_length_m_ / flight_time_s : 0.0;
  m.min_clearance_m = has_vehicle_sample_ ? min_distance_m_ - vehicle_radius_m_ : 0.0;
  m.final_goal_distance_m = (last_p_WB_ - p_WG_).norm();
  m.max_tracking_error_m = max_tracking_error_m_;
  m.rounds = static_cast<int>(planner_ms_.size());
  m.rounds_no_feasible = rounds_no_feasible_;
  m.emergency_stops = emergency_stops_;
  m.stops = stops_;
  m.mean_feasible_fraction = m.rounds > 0 ? feasible_fraction_sum_ / m.rounds : 0.0;
  m.planner_ms_p50 = Percentile(planner_ms_, 0.50);
  m.planner_ms_p99 = Percentile(planner_ms_, 0.99);
  m.planner_ms_max = Percentile(planner_ms_, 1.0);
  m.time = time_;
  return m;
}

double Percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  q = std::clamp(q, 0.0, 1.0);
  const std::size_t rank =
      static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size())));
  const std::size_t index = rank == 0 ? 0 : rank - 1;
  std::nth_element(values.begin(), values.begin() + static_cast<long>(index), values.end());
  return values[index];
}

}  // namespace arcnav
