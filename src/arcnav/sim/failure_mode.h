#pragma once
// Why a simulated flight failed, named from what was recorded during it (docs/results.md lists
// the modes of every failed trial). The thresholds are named here, with their reasons.
//
//   collision_while_committed  the reference itself ran into the scene while moving: the
//                              planner committed space that was not free;
//   collision_at_rest          the same with the reference at rest (hover, turn in place);
//   collision_tracking         the reference was clear, the vehicle left it;
//   collision_odometry_drift   the reference was clear and the vehicle's estimate was on it,
//                              the truth was not: the odometry's error (sensing.odometry) put
//                              the vehicle there;
//   stuck_no_feasible          timeout, most rounds of the last seconds found nothing feasible;
//   no_progress                timeout, the goal came hardly nearer lately (oscillating,
//                              orbiting, turning in place with plans);
//   too_slow                   timeout while still making progress.

#include <string>
#include <utility>
#include <vector>

#include "arcnav/common/time.h"
#include "arcnav/planning/planner.h"

namespace arcnav {

struct FailureRules {
  /// collision_tracking: the vehicle was farther than this from a clear reference [m] (the
  /// tracking error of the cascaded controller stays below 8 cm at 5 m/s, docs/results.md).
  double tracking_error_m = 0.05;
  /// collision_at_rest: the reference moved slower than this [m/s].
  double rest_speed_mps = 0.05;
  /// stuck_no_feasible: over the last stuck_window_s, at least stuck_fraction of the rounds
  /// found nothing feasible.
  double stuck_window_s = 10.0;
  double stuck_fraction = 0.5;
  /// no_progress: over the last progress_window_s the goal came less than min_progress_m
  /// nearer. The goal distance is sampled every goal_sample_period_s.
  double progress_window_s = 20.0;
  double min_progress_m = 2.0;
  double goal_sample_period_s = 1.0;
};

class FailureClassifier {
 public:
  explicit FailureClassifier(const FailureRules& rules = {});

  /// A planning round at t_ns.
  void Round(TimeNs t_ns, PlanStatus status);
  /// The vehicle's distance to the goal at t_ns (called every tick; kept once per sample
  /// period).
  void GoalDistance(TimeNs t_ns, double distance_m);

  /// The mode of a collision: the reference's clearance (distance to the surface minus the
  /// vehicle radius) [m], the vehicle's distance from the reference [m], the reference's
  /// speed [m/s] at that instant, and the distance of the vehicle's *estimated* position from
  /// the reference [m] (negative: the estimate is the truth, ideal odometry).
  std::string Collision(double reference_clearance_m, double tracking_error_m,
                        double reference_speed_mps, double estimate_tracking_error_m = -1.0) const;
  /// The mode of a timeout at t_end_ns with the vehicle goal_distance_m from the goal.
  std::string Timeout(TimeNs t_end_ns, double goal_distance_m) const;

  const FailureRules& rules() const { return rules_; }

 private:
  FailureRules rules_;
  std::vector<double> round_t_s_, no_feasible_t_s_;
  std::vector<std::pair<double, double>> goal_distance_;  // (t_s, distance_m)
  TimeNs next_goal_sample_ns_ = 0;
};

}  // namespace arcnav
