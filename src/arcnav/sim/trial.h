#pragma once
// One lock-step trial (DESIGN §7): physics, control (100 Hz), camera (30 Hz) and planner
// (its own period) on one integer-nanosecond timeline. Every event happens on a physics tick;
// the camera's and planner's k-th events are at the first tick at or after k·period, so rates
// are exact on average and the same inputs give the same trial on any machine.
//
// Order within a tick: camera frame -> odometry -> planning round -> controller update ->
// physics step -> collision / goal checks.

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "arcnav/planning/planner.h"
#include "arcnav/scene/depth_camera.h"
#include "arcnav/scene/scene.h"
#include "arcnav/sim/metrics.h"
#include "arcnav/vehicle/controller.h"

namespace arcnav {

/// Parameters of a trial: outcome rules and recording.
struct TrialOptions {
  double vehicle_radius_m = 0.3;  ///< collision sphere about the body origin (DESIGN §7)
  double goal_tolerance_m = 1.0;  ///< success: within this of the goal
  /// Timeout: time_limit = timeout_base_s + timeout_factor · ‖goal − start‖ / speed.
  /// With the defaults a 70 m flight at 3 m/s may take 90 s, three times its straight time.
  double timeout_base_s = 20.0;
  double timeout_factor = 3.0;
  double record_rate_hz = 100.0;  ///< trajectory samples per second (<= physics rate)

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("vehicle_radius_m", &vehicle_radius_m);
    a->Visit("goal_tolerance_m", &goal_tolerance_m);
    a->Visit("timeout_base_s", &timeout_base_s);
    a->Visit("timeout_factor", &timeout_factor);
    a->Visit("record_rate_hz", &record_rate_hz);
  }
  void Validate(const std::string& path = "trial") const;

  double TimeLimit_s(double distance_m, double speed_mps) const {
    return timeout_base_s + timeout_factor * distance_m / speed_mps;
  }
};

/// A recorded sample of the flight.
struct TrialSample {
  double t_s = 0.0;
  Eigen::Vector3d p_WB, v_WB, p_ref_W, v_ref_W;
  Eigen::Vector3d rpy_rad;  ///< roll, pitch, yaw of B in W (ZYX)
  double yaw_ref_rad = 0.0;
};

struct TrialResult {
  TrialMetrics metrics;
  std::vector<TrialSample> trajectory;
  double time_limit_s = 0.0;
  double sim_time_s = 0.0;
  double wall_time_s = 0.0;     ///< whole trial, wall clock
  double render_wall_s = 0.0;   ///< of which rendering
  double planner_wall_s = 0.0;  ///< of which planner (frames + rounds)
  int frames = 0;
  /// Why the trial failed, derived from the recorded diagnostics ("" on success):
  ///   collision_while_committed  the reference itself ran into the scene while moving: the
  ///                              planner committed space that was not free;
  ///   collision_at_rest          the same with the reference at rest (hover, turn in place);
  ///   collision_tracking         the reference was clear, the vehicle left it (> 5 cm);
  ///   stuck_no_feasible          timeout, most rounds of the last 10 s had nothing feasible;
  ///   no_progress                timeout, the goal came less than 2 m nearer in the last 20 s
  ///                              (oscillating, orbiting, turning in place with plans);
  ///   too_slow                   timeout while still making progress.
  std::string failure_mode;
  /// On a collision: clearance of the reference position (distance to the surface minus the
  /// vehicle radius) [m] and ‖p_WB − p_ref‖ [m] at that instant; 0 otherwise.
  double collision_reference_clearance_m = 0.0;
  double collision_tracking_error_m = 0.0;
};

/// What a trial flies: a committed scene, a camera, a vehicle, start and goal.
struct TrialSetup {
  const Scene* scene = nullptr;
  DepthCameraOptions camera;
  VehicleParams vehicle;
  Eigen::Vector3d start_W = Eigen::Vector3d::Zero();
  double start_yaw_rad = 0.0;
  Eigen::Vector3d goal_W = Eigen::Vector3d::Zero();
  double speed_mps = 3.0;  ///< for the time limit
};

/// Observers, all optional: called after each frame insertion and each planning round.
struct TrialObservers {
  std::function<void(const DepthFrame&)> on_frame;
  std::function<void(TimeNs, const PlanDiagnostics&)> on_round;
  /// After each round, with the planner itself (for planner-specific diagnostics).
  std::function<void(TimeNs, const Planner&)> on_planner;
};

/// Flies `planner` from start to goal. Throws InputError on a bad setup.
TrialResult RunTrial(const TrialSetup& setup, Planner* planner, const TrialOptions& options,
                     const TrialObservers& observers = {});

}  // namespace arcnav
