#pragma once
// Quadrotor rigid-body dynamics for the simulator (DESIGN §7): four rotors in an X layout with
// first-order motor lag, per-rotor thrust limits, rotor drag torques and quadratic body-frame
// aerodynamic drag, integrated with classical RK4. Defaults model the paper's 2.8 kg platform
// (Lee et al. 2024, §IV); docs/vehicle.md gives each value's source or rationale.
//
// Frames: W is ENU (z up), B is FLU (x forward, y left, z up). Rotor i sits at azimuth
// 45° + 90°·i in B: 0 front-left, 1 back-left, 2 back-right, 3 front-right. Diagonal pairs
// spin the same way; rotor i's drag torque on the body is yaw_sign(i)·c_τ·f_i about +z_B with
// yaw_sign = (+1, −1, +1, −1).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "arcnav/common/check.h"
#include "arcnav/common/odometry.h"
#include "arcnav/common/time.h"

namespace arcnav {

/// Physical parameters of the quadrotor. Every field has a documented default; see
/// docs/vehicle.md for sources.
struct QuadrotorParams {
  /// Total mass [kg]. The paper's platform: 2.8 kg.
  double mass_kg = 2.8;
  /// Principal moments of inertia about B's x, y, z axes [kg m²] (B's axes are principal).
  /// PX4 x500 (2.0 kg: 0.0217, 0.0217, 0.040) scaled by mass.
  Eigen::Vector3d inertia_kgm2{0.030, 0.030, 0.056};
  /// Distance from the centre of mass to each rotor axis [m] (x500: 0.25 m).
  double arm_length_m = 0.25;
  /// Rotor drag torque per unit thrust c_τ = k_m / k_f [N m / N = m] (x500 moment constant).
  double rotor_torque_per_thrust_m = 0.016;
  /// First-order time constant of each rotor's thrust response [s].
  double motor_time_constant_s = 0.03;
  /// Per-rotor thrust limits [N]; commands are clamped to [min, max]. 4·17 N gives a
  /// thrust-to-weight ratio of 2.48 at 2.8 kg.
  double rotor_thrust_min_N = 0.0;
  double rotor_thrust_max_N = 17.0;
  /// Quadratic drag per body axis: F_B,i = −c_i |v_B,i| v_B,i [N s²/m²] (½ ρ C_d A with
  /// ρ = 1.2 kg/m³, C_d ≈ 1, A ≈ 0.1 m² side-on and 0.17 m² top-down).
  Eigen::Vector3d drag_coefficient_Ns2pm2{0.06, 0.06, 0.10};
  /// Body-rate limits about B's x, y, z [rad/s]; the controller never commands more.
  Eigen::Vector3d max_body_rate_radps{5.0, 5.0, 3.0};
  /// Gravitational acceleration along −z_W [m/s²].
  double gravity_mps2 = 9.81;
  /// Physics (integration and body-rate loop) rate [Hz], ≥ 500 and dividing 1e9 ns into an
  /// integer period.
  double physics_rate_hz = 1000.0;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("mass_kg", &mass_kg);
    a->Visit("inertia_kgm2", &inertia_kgm2);
    a->Visit("arm_length_m", &arm_length_m);
    a->Visit("rotor_torque_per_thrust_m", &rotor_torque_per_thrust_m);
    a->Visit("motor_time_constant_s", &motor_time_constant_s);
    a->Visit("rotor_thrust_min_N", &rotor_thrust_min_N);
    a->Visit("rotor_thrust_max_N", &rotor_thrust_max_N);
    a->Visit("drag_coefficient_Ns2pm2", &drag_coefficient_Ns2pm2);
    a->Visit("max_body_rate_radps", &max_body_rate_radps);
    a->Visit("gravity_mps2", &gravity_mps2);
    a->Visit("physics_rate_hz", &physics_rate_hz);
  }

  /// Throws InputError naming the field when a value is non-finite or out of range (also
  /// when the thrust limits cannot hover the vehicle).
  void Validate() const;

  /// Physics period [ns] (1e9 / physics_rate_hz, exact after Validate()).
  TimeNs physics_period_ns() const;

  /// Thrust of each rotor at hover, m g / 4 [N].
  double hover_rotor_thrust_N() const { return mass_kg * gravity_mps2 / 4.0; }

  /// Position of rotor i's hub in B [m], i ∈ [0, 4).
  Eigen::Vector3d RotorPosition_B(int i) const;

  /// ±1: sign of rotor i's drag torque about +z_B.
  static double RotorYawSign(int i) { return (i % 2 == 0) ? 1.0 : -1.0; }

  /// Allocation matrix: [F; τ_B] = A f, with F the collective thrust along +z_B [N], τ_B the
  /// torque in B [N m] and f the four rotor thrusts [N].
  Eigen::Matrix4d AllocationMatrix() const;
};

/// Full simulated state. Rotor thrusts are the motors' (lagged) actual outputs.
struct QuadrotorState {
  Eigen::Vector3d p_WB = Eigen::Vector3d::Zero();  ///< position of B in W [m]
  Eigen::Vector3d v_WB = Eigen::Vector3d::Zero();  ///< velocity of B in W, expressed in W [m/s]
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();  ///< attitude of B in W (unit)
  Eigen::Vector3d w_B = Eigen::Vector3d::Zero();  ///< angular velocity of B in W, in B [rad/s]
  Eigen::Vector4d rotor_thrust_N = Eigen::Vector4d::Zero();  ///< actual rotor thrusts [N]

  /// At rest at p_WB with the given yaw, rotors at hover thrust.
  static QuadrotorState Hover(const QuadrotorParams& params, const Eigen::Vector3d& p_WB,
                              double yaw);

  bool AllFinite() const;
};

/// Time derivative of the state (the unit-quaternion constraint is not applied here).
struct QuadrotorStateDerivative {
  Eigen::Vector3d p_dot;
  Eigen::Vector3d v_dot;
  Eigen::Vector4d q_dot;  ///< (w, x, y, z) coefficients
  Eigen::Vector3d w_dot;
  Eigen::Vector4d rotor_thrust_dot;
};

class Quadrotor {
 public:
  /// Validates `params` (throws InputError) and starts at `initial` (must be finite; the
  /// quaternion is normalized).
  explicit Quadrotor(const QuadrotorParams& params, const QuadrotorState& initial);

  /// Advances the state by dt_s [s] with the four rotor thrust commands [N], held constant
  /// over the step and clamped to [rotor_thrust_min_N, rotor_thrust_max_N]; the motors follow
  /// them through the first-order lag. One RK4 step, quaternion renormalized afterwards.
  /// No heap allocation. Throws InputError when dt_s is not in (0, 0.1] or a command is NaN.
  void Step(double dt_s, const Eigen::Vector4d& rotor_thrust_cmd_N);

  const QuadrotorState& state() const { return state_; }
  /// Replaces the state (validated as in the constructor).
  void set_state(const QuadrotorState& state);
  const QuadrotorParams& params() const { return params_; }

  /// The continuous dynamics at `state` with (already clamped) commands.
  QuadrotorStateDerivative Derivative(const QuadrotorState& state,
                                      const Eigen::Vector4d& rotor_thrust_cmd_N) const;

  /// Acceleration of B in W [m/s²] at the current state (gravity, thrust, drag), for logs
  /// and the accelerometer of a future IMU model.
  Eigen::Vector3d Acceleration_W() const;

 private:
  QuadrotorParams params_;
  Eigen::Matrix4d allocation_;
  Eigen::Vector3d inertia_inv_kgm2_;
  QuadrotorState state_;
};

/// The state read as odometry (perfect state estimate) stamped at t_ns.
Odometry ToOdometry(const QuadrotorState& state, TimeNs stamp_ns);

/// Tilt of B from vertical [rad]: the angle between z_B and z_W.
double TiltAngle(const Eigen::Quaterniond& q_WB);

}  // namespace arcnav
