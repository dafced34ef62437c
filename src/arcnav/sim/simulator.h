#pragma once
// The simulated world of one flight (DESIGN §7): scene, depth camera, quadrotor and cascaded
// controller on one integer-nanosecond lock-step clock, judged on the ground truth, with its
// metrics and failure classification. Every event happens on a physics tick; the camera's k-th
// frame is at the first tick at or after k / rate, the controller runs every outer period, so
// rates are exact on average and the same inputs give the same flight on any machine.
//
// A driver steps it tick by tick and decides where the reference comes from: the trial runner
// (sim/trial.h) asks an in-process planner, the ROS bridge (ros/arcnav_ros) waits for
// arcnav_node's reference message. Both see the same frames at the same times and fly the same
// physics. Per tick, in order:
//
//   if (sim.FrameDue())   frame = sim.RenderFrame();        // camera
//   if (sim.ControlDue()) odometry = sim.CurrentOdometry();  // estimator
//   ... the driver plans (sim.RecordRound(diagnostics) for the failure classifier) ...
//   sim.Step(reference);  // control update (at a control tick), physics, collision / goal
//
// Collisions are judged with the vehicle's radius (vehicle.radius_m) against the scene's exact
// distance query; success is within trial.goal_tolerance_m of the goal (by the vehicle's own
// estimate under the odometry model, as on hardware: collisions are judged on the truth, and
// final_goal_distance_m is the true distance); timeout at the time
// limit.
//
// The sensor stage (sim/sensing.h, setup.sensing): with sensing.mode realistic, each frame is
// rendered from the true pose and then passed through the stereo depth model, and the vehicle
// is flown on an estimate: the frame's X_WC is the estimated camera pose at its stamp, the
// odometry is the (delayed) estimate and the controller's outer loop tracks the reference
// with the estimated state (its rate loop with the true body rates: the gyro). Collisions,
// success and every metric are judged on the truth. With sensing.mode ideal nothing of this
// runs: frames, odometry and the controller's input are the truth, as before the stage
// existed.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "arcnav/common/odometry.h"
#include "arcnav/perception/depth_camera_options.h"
#include "arcnav/planning/planner.h"
#include "arcnav/scene/depth_camera.h"
#include "arcnav/scene/scene.h"
#include "arcnav/sim/failure_mode.h"
#include "arcnav/sim/metrics.h"
#include "arcnav/sim/sensing.h"
#include "arcnav/sim/sgm_depth.h"
#include "arcnav/vehicle/controller.h"
#include "arcnav/vehicle/quadrotor.h"

namespace arcnav {

/// Parameters of a trial: outcome rules and recording.
struct TrialOptions {
  double goal_tolerance_m = 1.0;  ///< success: within this of the goal
  /// Timeout: time_limit = timeout_base_s + timeout_factor · ‖goal − start‖ / speed.
  /// With the defaults a 70 m flight at 3 m/s may take 90 s, three times its straight time.
  double timeout_base_s = 20.0;
  double timeout_factor = 3.0;
  double record_rate_hz = 100.0;  ///< trajectory samples per second (<= physics rate)

  template <typename Archive>
  void Serialize(Archive* a) {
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
  /// The vehicle's estimate of its position and yaw (the truth with ideal sensing).
  Eigen::Vector3d p_est_W = Eigen::Vector3d::Zero();
  double yaw_est_rad = 0.0;
};

/// What a simulated flight flies: a committed scene, a camera, a vehicle, start and goal.
struct SimulatorSetup {
  const Scene* scene = nullptr;
  DepthCameraOptions camera;
  VehicleParams vehicle;  ///< its radius_m is the collision sphere
  Eigen::Vector3d start_W = Eigen::Vector3d::Zero();
  double start_yaw_rad = 0.0;
  Eigen::Vector3d goal_W = Eigen::Vector3d::Zero();
  double speed_mps = 3.0;  ///< the commanded cruise speed, for the time limit
  TrialOptions trial;
  SensingOptions sensing;          ///< the sensor stage (ideal: none)
  std::uint64_t sensing_seed = 0;  ///< SensingSeed(seed, pair, run) of the flight
};

/// How a simulated flight ended.
struct SimulatorResult {
  TrialMetrics metrics;
  std::vector<TrialSample> trajectory;
  double time_limit_s = 0.0;
  double sim_time_s = 0.0;
  /// Why the flight failed ("" on success); failure_mode.h lists the modes and their rules.
  std::string failure_mode;
  /// On a collision: clearance of the reference position (distance to the surface minus the
  /// vehicle radius) [m] and ‖p_WB − p_ref‖ [m] at that instant; 0 otherwise.
  double collision_reference_clearance_m = 0.0;
  double collision_tracking_error_m = 0.0;
  /// ‖p̂ − p‖ over the flight (all 0 with ideal odometry) and at the collision.
  OdometryErrorStats odometry_error;
  double collision_odometry_error_m = 0.0;
  /// On a collision with a capsule (a forest's branch, a thin obstacle): its diameter [m];
  /// 0 when what was hit is anything else (a trunk, a wall, the ground).
  double collision_branch_diameter_m = 0.0;
};

class Simulator {
 public:
  /// Validates the setup (InputError naming what is wrong) and places the vehicle hovering at
  /// the start at t = 0.
  explicit Simulator(const SimulatorSetup& setup);

  TimeNs t_ns() const { return t_; }
  TimeNs physics_period_ns() const { return tick_ns_; }
  TimeNs control_period_ns() const { return control_ns_; }
  double time_limit_s() const { return time_limit_s_; }
  const SimulatorSetup& setup() const { return setup_; }
  const QuadrotorState& state() const { return quad_.state(); }

  /// A camera frame is due at this tick.
  bool FrameDue() const { return t_ >= next_frame_; }
  /// The camera's frame of the vehicle's true pose now, through the sensor stage (its depth
  /// sensed, its X_WC the estimated pose); the camera clock moves to its next frame.
  /// Pre-condition: FrameDue().
  DepthFrame RenderFrame();
  /// The controller runs at this tick: Step() will use its reference.
  bool ControlDue() const { return t_ >= next_control_; }
  /// The odometry a planner gets now: the estimate (sensing.odometry; latency_s old, stamped
  /// then), or the true state stamped now with ideal odometry.
  Odometry CurrentOdometry() const;
  /// The true state as odometry, stamped now (ground truth, e.g. for the ROS bridge's
  /// sim/ground_truth topic).
  Odometry TrueOdometry() const { return ToOdometry(quad_.state(), t_); }
  /// The state the controller flies on: the estimate of the true state now (the truth with
  /// ideal odometry).
  QuadrotorState EstimatedState() const;

  /// A planning round at this tick (the planner's view of it), for the failure classifier and
  /// the metrics.
  void RecordRound(const RoundView& round);

  /// One physics tick: at a control tick the outer loop tracks `reference` (which must be
  /// finite: InputError), then the physics step, then the collision, goal and time checks.
  /// No-op once done().
  void Step(const FlatState& reference);

  /// The flight has ended (collision, success or timeout).
  bool done() const { return outcome_.has_value(); }
  /// How the flight ended, once done().
  const std::optional<TrialOutcome>& outcome() const { return outcome_; }
  /// The result so far (complete once done()).
  SimulatorResult Result() const;

 private:
  void Judge();

  SimulatorSetup setup_;
  DepthCamera camera_;
  std::unique_ptr<StereoDepthModel> depth_model_;       // the fast model; null: not used
  std::unique_ptr<SgmDepthModel> sgm_model_;            // sensing.depth.model sgm; null: not
  std::unique_ptr<OdometryErrorModel> odometry_model_;  // null: ideal odometry
  Quadrotor quad_;
  CascadedController controller_;
  MetricsRecorder metrics_;
  FailureClassifier failures_;
  TimeNs tick_ns_ = 0, control_ns_ = 0, record_ns_ = 0, limit_ns_ = 0;
  double time_limit_s_ = 0.0;
  TimeNs t_ = 0;
  long long frame_k_ = 0;
  TimeNs next_frame_ = 0, next_control_ = 0, next_record_ = 0;
  FlatState reference_;
  std::vector<TrialSample> trajectory_;
  std::optional<TrialOutcome> outcome_;
  std::string failure_mode_;
  double collision_reference_clearance_m_ = 0.0;
  double collision_tracking_error_m_ = 0.0;
  double collision_odometry_error_m_ = 0.0;
  double collision_branch_diameter_m_ = 0.0;
};

}  // namespace arcnav
