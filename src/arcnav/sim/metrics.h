#pragma once
// Outcomes and metrics of one trial (DESIGN §7): what a flight is judged by.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "arcnav/common/flat_state.h"
#include "arcnav/planning/planner.h"

namespace arcnav {

enum class TrialOutcome { kSuccess, kCollision, kTimeout };
const char* ToString(TrialOutcome outcome);

/// Where a flight's time went, in seconds; the parts sum to the flight time. Each instant
/// (physics tick) goes to the first part that applies, in this order:
///   at_rest_s        speed < 0.1 m/s and |yaw rate| < 0.1 rad/s (waiting, a stop);
///   turning_in_place_s  speed < 0.1 m/s, turning (the recovery turn);
///   take_off_s       moving, before the vehicle first reaches 80 % of the commanded speed or
///                    5 m from the start;
///   goal_approach_s  after the vehicle first came within the commanded speed × 2 s of the goal
///                    (the reach of a 2 s primitive: the final approach, for every planner);
///   narrow_pass_s    in a planning period whose round committed a narrow-pass primitive;
///   below_80pct_s    slower than 80 % of the commanded speed (crawling, slowing for clutter);
///   cruise_s         the rest.
struct TimeBreakdown {
  double take_off_s = 0.0;
  double at_rest_s = 0.0;
  double turning_in_place_s = 0.0;
  double goal_approach_s = 0.0;
  double narrow_pass_s = 0.0;
  double below_80pct_s = 0.0;
  double cruise_s = 0.0;
  double total_s() const {
    return take_off_s + at_rest_s + turning_in_place_s + goal_approach_s + narrow_pass_s +
           below_80pct_s + cruise_s;
  }
};

/// Summary statistics of a trial. Every field but the `planner_ms_*` ones is a deterministic
/// function of the configuration and seed; those are wall-clock.
struct TrialMetrics {
  TrialOutcome outcome = TrialOutcome::kTimeout;
  double flight_time_s = 0.0;   ///< start to success, collision or timeout
  double path_length_m = 0.0;   ///< ∫ ‖v_WB‖ dt of the vehicle
  double control_effort = 0.0;  ///< ∫ ‖j_ref‖² dt of the reference [m²/s⁵]
  double max_speed_mps = 0.0;
  double mean_speed_mps = 0.0;  ///< path_length_m / flight_time_s
  double min_clearance_m =
      0.0;  ///< min over the flight of (distance to nearest surface − vehicle radius)
  double final_goal_distance_m = 0.0;
  double max_tracking_error_m = 0.0;  ///< max ‖p_WB − p_ref‖
  int rounds = 0;                     ///< planning rounds
  int rounds_no_feasible = 0;         ///< rounds that found nothing feasible (FoundNothingFeasible)
  int emergency_stops = 0;            ///< rounds whose status was kEmergencyStop
  int stops = 0;  ///< times the vehicle came to rest (< 0.1 m/s) away from the goal
  double mean_feasible_fraction = 0.0;  ///< mean over rounds of feasible / candidates checked
  double planner_ms_p50 = 0.0;
  double planner_ms_p99 = 0.0;
  double planner_ms_max = 0.0;
  TimeBreakdown time;  ///< where the flight time went
};

/// Accumulates samples during a trial. Feed physics samples at the physics rate, reference
/// samples at the control rate, and every planning round.
class MetricsRecorder {
 public:
  /// `speed_mps`: the commanded cruise speed (the time breakdown's thresholds).
  MetricsRecorder(const Eigen::Vector3d& p_WG, double vehicle_radius_m, double speed_mps);

  /// `yaw_rate_radps`: the vehicle's rate about W's z.
  void AddVehicleSample(double t_s, const Eigen::Vector3d& p_WB, const Eigen::Vector3d& v_WB,
                        double yaw_rate_radps, double distance_to_surface_m,
                        const Eigen::Vector3d& p_ref_W);
  void AddReferenceSample(double t_s, const FlatState& reference);
  /// A planning round; `narrow`: it committed a narrow-pass primitive (the time until
  /// the next round counts as narrow_pass_s).
  void AddPlanRound(const PlanDiagnostics& diagnostics, bool narrow);

  TrialMetrics Finish(TrialOutcome outcome, double flight_time_s) const;

 private:
  Eigen::Vector3d p_WG_;
  double vehicle_radius_m_;
  double speed_mps_;
  Eigen::Vector3d p_start_W_ = Eigen::Vector3d::Zero();
  bool reached_cruise_ = false;    // the vehicle has reached 80 % of the commanded speed
  bool in_goal_approach_ = false;  // it has come within the approach reach of the goal
  bool narrow_round_ = false;      // the last round committed a narrow-pass primitive
  TimeBreakdown time_;
  bool has_vehicle_sample_ = false;
  double last_vehicle_t_s_ = 0.0;
  Eigen::Vector3d last_p_WB_ = Eigen::Vector3d::Zero();
  double path_length_m_ = 0.0;
  double max_speed_mps_ = 0.0;
  double min_distance_m_ = 1e9;
  double max_tracking_error_m_ = 0.0;
  bool moving_ = false;
  int stops_ = 0;
  bool has_reference_sample_ = false;
  double last_ref_t_s_ = 0.0;
  double last_jerk_sq_ = 0.0;
  double control_effort_ = 0.0;
  std::vector<double> planner_ms_;
  int rounds_no_feasible_ = 0;
  int emergency_stops_ = 0;
  double feasible_fraction_sum_ = 0.0;
};

/// Nearest-rank percentile (q in [0, 1]) of `values`; 0 for an empty vector.
double Percentile(std::vector<double> values, double q);

}  // namespace arcnav
