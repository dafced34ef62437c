#pragma once
// The cascaded flight controller (DESIGN §7, as in the paper §IV): a geometric SE(3) tracking
// controller (Lee, Leok, McClamroch, "Geometric tracking control of a quadrotor UAV on
// SE(3)", CDC 2010) at 100 Hz turning a flat reference (p, v, a, j, yaw, yaw rate) into a
// collective thrust, a desired attitude and body-rate commands; a body-rate loop at the
// physics rate turning rate commands into torques; the motor mixer turning thrust and torque
// into four rotor thrust commands.
//
// Saturation (priorities, outer loop first):
//   - the commanded acceleration keeps its vertical component (altitude first) within
//     [min_collective_accel_mps2, max collective] and gives up horizontal acceleration to
//     respect the tilt limit and the collective thrust limit;
//   - body-rate commands are limited to QuadrotorParams::max_body_rate_radps (roll and pitch
//     scaled together so the rotation axis is kept, yaw clamped on its own);
//   - the mixer keeps roll/pitch torque, then collective, then yaw (motor_mixer.h).
// Jerk feed-forward is dropped while the tilt or thrust limit is active, since the reference
// is then not the trajectory being flown.
//
// Non-finite input (reference or state) is malformed input: InputError naming the field. A
// planner that emits NaN is a bug to surface, not a condition to fly through.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "arcnav/common/flat_state.h"
#include "arcnav/common/time.h"
#include "arcnav/vehicle/motor_mixer.h"
#include "arcnav/vehicle/quadrotor.h"

namespace arcnav {

/// Gains and limits of the cascade. Gains act on errors in acceleration units (independent of
/// mass and inertia); see docs/vehicle.md for their origin.
struct ControllerParams {
  /// Position gain [1/s²] per W axis (RotorPy's Lee SE(3) defaults).
  Eigen::Vector3d kp_position_per_s2{6.5, 6.5, 15.0};
  /// Velocity gain [1/s] per W axis (RotorPy).
  Eigen::Vector3d kd_velocity_per_s{4.0, 4.0, 9.0};
  /// Attitude gain [1/s]: body-rate command per radian of attitude error, per B axis.
  Eigen::Vector3d k_attitude_per_s{10.0, 10.0, 5.0};
  /// Body-rate gain [1/s]: angular acceleration command per rad/s of rate error, per B axis.
  Eigen::Vector3d k_rate_per_s{25.0, 25.0, 12.0};
  /// Largest commanded tilt of z_B from z_W [rad] (PX4's default 45°).
  double max_tilt_rad = 0.7853981633974483;
  /// Lowest commanded vertical specific thrust [m/s²]: keeps thrust positive so the desired
  /// attitude stays defined even when the reference falls faster than gravity.
  double min_collective_accel_mps2 = 1.0;
  /// Fraction of the total rotor thrust (4 · rotor_thrust_max_N) the outer loop may command,
  /// leaving the rest as headroom for attitude torque.
  double max_collective_fraction = 0.85;
  /// Outer (SE(3)) loop rate [Hz]; must divide the physics rate.
  double outer_rate_hz = 100.0;
  /// Use the reference jerk to feed forward the body rates (differential flatness).
  bool jerk_feedforward = true;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("kp_position_per_s2", &kp_position_per_s2);
    a->Visit("kd_velocity_per_s", &kd_velocity_per_s);
    a->Visit("k_attitude_per_s", &k_attitude_per_s);
    a->Visit("k_rate_per_s", &k_rate_per_s);
    a->Visit("max_tilt_rad", &max_tilt_rad);
    a->Visit("min_collective_accel_mps2", &min_collective_accel_mps2);
    a->Visit("max_collective_fraction", &max_collective_fraction);
    a->Visit("outer_rate_hz", &outer_rate_hz);
    a->Visit("jerk_feedforward", &jerk_feedforward);
  }
  void Validate() const;
};

/// The vehicle's whole configuration (config/vehicle.yaml): its size, `quadrotor:` and
/// `controller:`.
struct VehicleParams {
  /// The vehicle's radius [m]: the sphere about the body origin that must not touch anything
  /// (DESIGN §7, ≈ 0.3 m for the paper's platform). The one place this quantity lives: the
  /// simulator judges collisions with it, and the planners are built with it (the depth
  /// history's own neighbourhood, the guidance map's clearance; planners/planner_factory.h).
  double radius_m = 0.3;
  QuadrotorParams quadrotor;
  ControllerParams controller;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("radius_m", &radius_m);
    a->Visit("quadrotor", &quadrotor);
    a->Visit("controller", &controller);
  }
  /// Validates both parts (messages prefixed "<path>.quadrotor." / "<path>.controller.") and
  /// that the outer rate divides the physics rate and the collective limit can hover.
  void Validate(const std::string& path = "vehicle") const;

  /// Outer-loop period [ns] (an integer multiple of the physics period after Validate()).
  TimeNs outer_period_ns() const;
};

/// Reads a vehicle YAML file (keys `quadrotor`, `controller`); throws InputError naming the
/// file or the offending key.
VehicleParams LoadVehicleParamsFile(const std::string& filename);

/// Output of the SE(3) loop, held by the rate loop until the next outer update.
struct OuterCommand {
  double collective_thrust_N = 0.0;                          ///< along +z_B
  Eigen::Vector3d w_cmd_B = Eigen::Vector3d::Zero();         ///< body-rate command [rad/s], limited
  Eigen::Vector3d w_ff_B = Eigen::Vector3d::Zero();          ///< its feed-forward part [rad/s]
  Eigen::Quaterniond q_WD = Eigen::Quaterniond::Identity();  ///< desired attitude D in W
  Eigen::Vector3d a_cmd_W = Eigen::Vector3d::Zero();         ///< commanded specific thrust [m/s²]
  Eigen::Vector3d p_error_W = Eigen::Vector3d::Zero();       ///< p − p_ref [m]
  Eigen::Vector3d v_error_W = Eigen::Vector3d::Zero();       ///< v − v_ref [m/s]
  double attitude_error_rad = 0.0;                           ///< angle between B and D
  bool tilt_saturated = false;        ///< horizontal acceleration cut by the tilt limit
  bool collective_saturated = false;  ///< vertical or total acceleration limit active
  bool rate_saturated = false;        ///< body-rate command limited
};

/// Lee et al. 2010 position and attitude tracking, producing thrust and rate commands.
class Se3Controller {
 public:
  /// Validates both parameter structs (throws InputError).
  Se3Controller(const QuadrotorParams& quadrotor, const ControllerParams& params);

  /// One outer-loop update. Throws InputError when `reference` or `state` is non-finite.
  OuterCommand Compute(const QuadrotorState& state, const FlatState& reference) const;

 private:
  QuadrotorParams quadrotor_;
  ControllerParams params_;
};

/// Everything the cascade did at its latest updates, for logs and tests.
struct ControllerDiagnostics {
  OuterCommand outer;                                            ///< latest outer-loop output
  Eigen::Vector3d torque_cmd_B_Nm = Eigen::Vector3d::Zero();     ///< latest rate-loop torque
  Eigen::Vector4d rotor_thrust_cmd_N = Eigen::Vector4d::Zero();  ///< latest mixer output
  MixerSaturation mixer;                                         ///< latest mixer saturation
  long long outer_updates = 0;            ///< UpdateOuter calls since construction / Reset
  long long saturated_outer_updates = 0;  ///< of those, with any outer saturation flag
  long long saturated_mixer_calls = 0;    ///< RotorCommands calls with any mixer flag
};

/// The whole cascade. Usage in a lock-step loop (physics period h, outer period 10 ms):
///
///   CascadedController ctrl(vehicle.quadrotor, vehicle.controller);
///   for each physics tick k:
///     if (k % (outer_period / h) == 0) ctrl.UpdateOuter(quad.state(), planner.Reference(t));
///     quad.Step(h, ctrl.RotorCommands(quad.state()));
///
/// Before the first UpdateOuter it commands hover thrust with zero body rates.
class CascadedController {
 public:
  CascadedController(const QuadrotorParams& quadrotor, const ControllerParams& params);

  /// Forgets the held command (back to hover thrust, zero rates) and the counters.
  void Reset();

  /// Outer SE(3) loop (call at outer_rate_hz). Throws InputError on non-finite input.
  void UpdateOuter(const QuadrotorState& state, const FlatState& reference);

  /// Body-rate loop and mixer (call at the physics rate): rotor thrust commands [N] within the
  /// rotor limits. τ = J k_rate (w_cmd − w) + w × J w. No heap allocation.
  Eigen::Vector4d RotorCommands(const QuadrotorState& state);

  const ControllerDiagnostics& diagnostics() const { return diagnostics_; }
  const OuterCommand& outer_command() const { return diagnostics_.outer; }

 private:
  QuadrotorParams quadrotor_;
  ControllerParams params_;
  Se3Controller se3_;
  MotorMixer mixer_;
  ControllerDiagnostics diagnostics_;
};

}  // namespace arcnav
