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
  double mean_feasible_fraction = 0.0;  ///< mean over rounds of feasible / evaluated
  double planner_ms_p50 = 0.0;
  double planner_ms_p99 = 0.0;
  double planner_ms_max = 0.0;
};

/// Accumulates samples during a trial. Feed physics samples at the physics rate, reference
/// samples at the control rate, and every planning round.
class MetricsRecorder {
 public:
  MetricsRecorder(const Eigen::Vector3d& p_WG, double vehicle_radius_m);

  void AddVehicleSample(double t_s, const Eigen::Vector3d& p_WB, const Eigen::Vector3d& v_WB,
                        double distance_to_surface_m, const Eigen::Vector3d& p_ref_W);
  void AddReferenceSample(double t_s, const FlatState& reference);
  void AddPlanRound(const PlanDiagnostics& diagnostics);

  TrialMetrics Finish(TrialOutcome outcome, double flight_time_s) const;

 private:
  Eigen::Vector3d p_WG_;
  double vehicle_radius_m_;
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
