#include "arcnav/vehicle/quadrotor.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {
namespace {

void CheckVectorPositive(const std::string& name, const Eigen::Vector3d& v) {
  for (int i = 0; i < 3; ++i) CheckPositive(name + "[" + std::to_string(i) + "]", v[i]);
}

void CheckVectorNonNegative(const std::string& name, const Eigen::Vector3d& v) {
  for (int i = 0; i < 3; ++i) CheckNonNegative(name + "[" + std::to_string(i) + "]", v[i]);
}

Eigen::Quaterniond AddScaled(const Eigen::Quaterniond& q, const Eigen::Vector4d& q_dot, double h) {
  return Eigen::Quaterniond(q.w() + h * q_dot[0], q.x() + h * q_dot[1], q.y() + h * q_dot[2],
                            q.z() + h * q_dot[3]);
}

QuadrotorState AddScaled(const QuadrotorState& s, const QuadrotorStateDerivative& d, double h) {
  QuadrotorState out;
  out.p_WB = s.p_WB + h * d.p_dot;
  out.v_WB = s.v_WB + h * d.v_dot;
  // The intermediate RK4 stages are not renormalized: the quaternion derivative is linear in
  // q, and normalizing only the final result keeps the scheme's fourth order.
  out.q_WB = AddScaled(s.q_WB, d.q_dot, h);
  out.w_B = s.w_B + h * d.w_dot;
  out.rotor_thrust_N = s.rotor_thrust_N + h * d.rotor_thrust_dot;
  return out;
}

}  // namespace

void QuadrotorParams::Validate() const {
  CheckPositive("mass_kg", mass_kg);
  CheckVectorPositive("inertia_kgm2", inertia_kgm2);
  // Principal moments of a physical body satisfy the triangle inequality.
  for (int i = 0; i < 3; ++i) {
    const double others = inertia_kgm2[(i + 1) % 3] + inertia_kgm2[(i + 2) % 3];
    ARCNAV_THROW_UNLESS(inertia_kgm2[i] <= others * (1.0 + 1e-12),
                        "inertia_kgm2: principal moments violate the triangle inequality");
  }
  CheckPositive("arm_length_m", arm_length_m);
  CheckPositive("rotor_torque_per_thrust_m", rotor_torque_per_thrust_m);
  CheckPositive("motor_time_constant_s", motor_time_constant_s);
  CheckNonNegative("rotor_thrust_min_N", rotor_thrust_min_N);
  CheckPositive("rotor_thrust_max_N", rotor_thrust_max_N);
  ARCNAV_THROW_UNLESS(rotor_thrust_max_N > rotor_thrust_min_N,
                      "rotor_thrust_max_N (" << rotor_thrust_max_N
                                             << ") must exceed rotor_thrust_min_N ("
                                             << rotor_thrust_min_N << ")");
  CheckVectorNonNegative("drag_coefficient_Ns2pm2", drag_coefficient_Ns2pm2);
  CheckVectorPositive("max_body_rate_radps", max_body_rate_radps);
  CheckPositive("gravity_mps2", gravity_mps2);
  CheckInRange("physics_rate_hz", physics_rate_hz, 500.0, 100000.0);
  const double period_ns = 1e9 / physics_rate_hz;
  ARCNAV_THROW_UNLESS(
      std::abs(period_ns - std::round(period_ns)) < 1e-6,
      "physics_rate_hz: " << physics_rate_hz << " Hz does not give an integer period in ns");
  ARCNAV_THROW_UNLESS(4.0 * rotor_thrust_max_N > mass_kg * gravity_mps2,
                      "rotor_thrust_max_N: " << rotor_thrust_max_N
                                             << " N per rotor cannot lift the vehicle's weight "
                                             << mass_kg * gravity_mps2 << " N");
  ARCNAV_THROW_UNLESS(
      4.0 * rotor_thrust_min_N < mass_kg * gravity_mps2,
      "rotor_thrust_min_N: " << rotor_thrust_min_N << " N per rotor exceeds the hover thrust");
}

TimeNs QuadrotorParams::physics_period_ns() const {
  return static_cast<TimeNs>(std::llround(1e9 / physics_rate_hz));
}

Eigen::Vector3d QuadrotorParams::RotorPosition_B(int i) const {
  const double azimuth = std::numbers::pi / 4.0 + std::numbers::pi / 2.0 * i;
  return Eigen::Vector3d(arm_length_m * std::cos(azimuth), arm_length_m * std::sin(azimuth), 0.0);
}

Eigen::Matrix4d QuadrotorParams::AllocationMatrix() const {
  Eigen::Matrix4d a;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d r = RotorPosition_B(i);
    // τ = r × (0, 0, f) + yaw_sign c_τ f z_B.
    a(0, i) = 1.0;
    a(1, i) = r.y();
    a(2, i) = -r.x();
    a(3, i) = RotorYawSign(i) * rotor_torque_per_thrust_m;
  }
  return a;
}

QuadrotorState QuadrotorState::Hover(const QuadrotorParams& params, const Eigen::Vector3d& p_WB,
                                     double yaw) {
  QuadrotorState s;
  s.p_WB = p_WB;
  s.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  s.rotor_thrust_N.setConstant(params.hover_rotor_thrust_N());
  return s;
}

bool QuadrotorState::AllFinite() const {
  return p_WB.allFinite() && v_WB.allFinite() && q_WB.coeffs().allFinite() && w_B.allFinite() &&
         rotor_thrust_N.allFinite();
}

Quadrotor::Quadrotor(const QuadrotorParams& params, const QuadrotorState& initial)
    : params_(params) {
  params_.Validate();
  allocation_ = params_.AllocationMatrix();
  inertia_inv_kgm2_ = params_.inertia_kgm2.cwiseInverse();
  set_state(initial);
}

void Quadrotor::set_state(const QuadrotorState& state) {
  ARCNAV_THROW_UNLESS(state.AllFinite(), "quadrotor state: every field must be finite");
  ARCNAV_THROW_UNLESS(state.q_WB.norm() > 1e-6, "quadrotor state: q_WB has zero norm");
  state_ = state;
  state_.q_WB.normalize();
}

QuadrotorStateDerivative Quadrotor::Derivative(const QuadrotorState& s,
                                               const Eigen::Vector4d& cmd_N) const {
  const QuadrotorParams& p = params_;
  const Eigen::Vector4d wrench = allocation_ * s.rotor_thrust_N;  // [F; τ_B]
  // Stages may carry a slightly non-unit quaternion: use the normalized rotation.
  const Eigen::Matrix3d R_WB = s.q_WB.normalized().toRotationMatrix();

  const Eigen::Vector3d v_B = R_WB.transpose() * s.v_WB;
  const Eigen::Vector3d drag_B =
      -p.drag_coefficient_Ns2pm2.cwiseProduct(v_B.cwiseAbs().cwiseProduct(v_B));
  const Eigen::Vector3d force_B = Eigen::Vector3d(0.0, 0.0, wrench[0]) + drag_B;

  QuadrotorStateDerivative d;
  d.p_dot = s.v_WB;
  d.v_dot = R_WB * force_B / p.mass_kg - Eigen::Vector3d(0.0, 0.0, p.gravity_mps2);

  // q̇ = ½ q ⊗ (0, w_B).
  const Eigen::Quaterniond w_quat(0.0, s.w_B.x(), s.w_B.y(), s.w_B.z());
  const Eigen::Quaterniond q_dot = s.q_WB * w_quat;
  d.q_dot = 0.5 * Eigen::Vector4d(q_dot.w(), q_dot.x(), q_dot.y(), q_dot.z());

  const Eigen::Vector3d J_w = p.inertia_kgm2.cwiseProduct(s.w_B);
  d.w_dot = inertia_inv_kgm2_.cwiseProduct(wrench.tail<3>() - s.w_B.cross(J_w));

  d.rotor_thrust_dot = (cmd_N - s.rotor_thrust_N) / p.motor_time_constant_s;
  return d;
}

void Quadrotor::Step(double dt_s, const Eigen::Vector4d& rotor_thrust_cmd_N) {
  ARCNAV_THROW_UNLESS(std::isfinite(dt_s) && dt_s > 0.0 && dt_s <= 0.1,
                      "Quadrotor::Step: dt_s = " << dt_s << " is not in (0, 0.1]");
  ARCNAV_THROW_UNLESS(rotor_thrust_cmd_N.allFinite(),
                      "Quadrotor::Step: rotor_thrust_cmd_N must be finite");
  const Eigen::Vector4d cmd =
      rotor_thrust_cmd_N.cwiseMax(params_.rotor_thrust_min_N).cwiseMin(params_.rotor_thrust_max_N);

  const QuadrotorState& s0 = state_;
  const QuadrotorStateDerivative k1 = Derivative(s0, cmd);
  const QuadrotorStateDerivative k2 = Derivative(AddScaled(s0, k1, 0.5 * dt_s), cmd);
  const QuadrotorStateDerivative k3 = Derivative(AddScaled(s0, k2, 0.5 * dt_s), cmd);
  const QuadrotorStateDerivative k4 = Derivative(AddScaled(s0, k3, dt_s), cmd);

  const double w = dt_s / 6.0;
  QuadrotorState next;
  next.p_WB = s0.p_WB + w * (k1.p_dot + 2.0 * k2.p_dot + 2.0 * k3.p_dot + k4.p_dot);
  next.v_WB = s0.v_WB + w * (k1.v_dot + 2.0 * k2.v_dot + 2.0 * k3.v_dot + k4.v_dot);
  next.q_WB = AddScaled(s0.q_WB, k1.q_dot + 2.0 * k2.q_dot + 2.0 * k3.q_dot + k4.q_dot, w);
  next.q_WB.normalize();
  next.w_B = s0.w_B + w * (k1.w_dot + 2.0 * k2.w_dot + 2.0 * k3.w_dot + k4.w_dot);
  next.rotor_thrust_N = s0.rotor_thrust_N + w * (k1.rotor_thrust_dot + 2.0 * k2.rotor_thrust_dot +
                                                 2.0 * k3.rotor_thrust_dot + k4.rotor_thrust_dot);
  // The lag cannot overshoot its command for dt < τ, but round-off must not leave the limits.
  next.rotor_thrust_N =
      next.rotor_thrust_N.cwiseMax(params_.rotor_thrust_min_N).cwiseMin(params_.rotor_thrust_max_N);
  state_ = next;
}

Eigen::Vector3d Quadrotor::Acceleration_W() const {
  return Derivative(state_, state_.rotor_thrust_N).v_dot;
}

Odometry ToOdometry(const QuadrotorState& state, TimeNs stamp_ns) {
  Odometry odom;
  odom.stamp_ns = stamp_ns;
  odom.p_WB = state.p_WB;
  odom.q_WB = state.q_WB;
  odom.v_WB = state.v_WB;
  odom.w_B = state.w_B;
  return odom;
}

double TiltAngle(const Eigen::Quaterniond& q_WB) {
  const double cos_tilt = q_WB.normalized().toRotationMatrix()(2, 2);
  return std::acos(std::clamp(cos_tilt, -1.0, 1.0));
}

}  // namespace arcnav
