#include "arcnav/sim/failure_mode.h"

#include <algorithm>

namespace arcnav {

FailureClassifier::FailureClassifier(const FailureRules& rules) : rules_(rules) {}

void FailureClassifier::Round(TimeNs t_ns, PlanStatus status) {
  round_t_s_.push_back(ToSeconds(t_ns));
  if (FoundNothingFeasible(status)) no_feasible_t_s_.push_back(ToSeconds(t_ns));
}

void FailureClassifier::GoalDistance(TimeNs t_ns, double distance_m) {
  if (t_ns < next_goal_sample_ns_) return;
  goal_distance_.emplace_back(ToSeconds(t_ns), distance_m);
  next_goal_sample_ns_ += FromSeconds(rules_.goal_sample_period_s);
}

std::string FailureClassifier::Collision(double reference_clearance_m, double tracking_error_m,
                                         double reference_speed_mps,
                                         double estimate_tracking_error_m) const {
  if (reference_clearance_m > 0.0 && tracking_error_m > rules_.tracking_error_m) {
    const bool estimate_on_reference =
        estimate_tracking_error_m >= 0.0 && estimate_tracking_error_m <= rules_.tracking_error_m;
    return estimate_on_reference ? "collision_odometry_drift" : "collision_tracking";
  }
  if (reference_speed_mps < rules_.rest_speed_mps) return "collision_at_rest";
  return "collision_while_committed";
}

std::string FailureClassifier::Timeout(TimeNs t_end_ns, double goal_distance_m) const {
  const double t_end = ToSeconds(t_end_ns);
  const auto count_since = [](const std::vector<double>& v, double t0) {
    return static_cast<double>(v.end() - std::lower_bound(v.begin(), v.end(), t0));
  };
  const double rounds = count_since(round_t_s_, t_end - rules_.stuck_window_s);
  const double stuck = count_since(no_feasible_t_s_, t_end - rules_.stuck_window_s);
  double progress = 0.0;
  for (const auto& [t_s, distance_m] : goal_distance_) {
    if (t_s >= t_end - rules_.progress_window_s) {
      progress = distance_m - goal_distance_m;
      break;
    }
  }
  if (rounds > 0 && stuck >= rules_.stuck_fraction * rounds) return "stuck_no_feasible";
  if (progress < rules_.min_progress_m) return "no_progress";
  return "too_slow";
}

}  // namespace arcnav
