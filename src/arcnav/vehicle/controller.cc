#include "arcnav/vehicle/controller.h"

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

Eigen::Vector3d Vee(const Eigen::Matrix3d& m) { return {m(2, 1), m(0, 2), m(1, 0)}; }

void CheckReferenceFinite(const FlatState& r) {
  ARCNAV_THROW_UNLESS(r.p_W.allFinite(), "controller reference: p_W is not finite");
  ARCNAV_THROW_UNLESS(r.v_W.allFinite(), "controller reference: v_W is not finite");
  ARCNAV_THROW_UNLESS(r.a_W.allFinite(), "controller reference: a_W is not finite");
  ARCNAV_THROW_UNLESS(r.j_W.allFinite(), "controller reference: j_W is not finite");
  ARCNAV_THROW_UNLESS(std::isfinite(r.yaw), "controller reference: yaw is not finite");
  ARCNAV_THROW_UNLESS(std::isfinite(r.yaw_rate), "controller reference: yaw_rate is not finite");
}

// Runs `validate` and prefixes any InputError with `prefix` so nested keys read in full.
template <typename F>
void ValidateWithPrefix(const std::string& prefix, F validate) {
  try {
    validate();
  } catch (const InputError& e) {
    throw InputError(prefix + e.what());
  }
}

}  // namespace

void ControllerParams::Validate() const {
  CheckVectorPositive("kp_position_per_s2", kp_position_per_s2);
  CheckVectorPositive("kd_velocity_per_s", kd_velocity_per_s);
  CheckVectorPositive("k_attitude_per_s", k_attitude_per_s);
  CheckVectorPositive("k_rate_per_s", k_rate_per_s);
  CheckInRange("max_tilt_rad", max_tilt_rad, 0.05, 80.0 * std::numbers::pi / 180.0);
  CheckPositive("min_collective_accel_mps2", min_collective_accel_mps2);
  CheckInRange("max_collective_fraction", max_collective_fraction, 0.1, 1.0);
  CheckInRange("outer_rate_hz", outer_rate_hz, 1.0, 10000.0);
}

void VehicleParams::Validate(const std::string& path) const {
  const std::string p = path.empty() ? "" : path + ".";
  CheckInRange(p + "radius_m", radius_m, 0.01, 10.0);
  ValidateWithPrefix(p + "quadrotor.", [&] { quadrotor.Validate(); });
  ValidateWithPrefix(p + "controller.", [&] { controller.Validate(); });
  const double ratio = quadrotor.physics_rate_hz / controller.outer_rate_hz;
  ARCNAV_THROW_UNLESS(ratio >= 1.0 && std::abs(ratio - std::round(ratio)) < 1e-9,
                      p << "controller.outer_rate_hz: " << controller.outer_rate_hz
                        << " Hz must divide " << p << "quadrotor.physics_rate_hz ("
                        << quadrotor.physics_rate_hz << " Hz)");
  const double max_collective_accel =
      controller.max_collective_fraction * 4.0 * quadrotor.rotor_thrust_max_N / quadrotor.mass_kg;
  ARCNAV_THROW_UNLESS(
      max_collective_accel > 1.05 * quadrotor.gravity_mps2,
      p << "controller.max_collective_fraction: " << controller.max_collective_fraction
        << " leaves less than 1.05 g of collective thrust");
  ARCNAV_THROW_UNLESS(controller.min_collective_accel_mps2 < quadrotor.gravity_mps2,
                      p << "controller.min_collective_accel_mps2: must be below gravity");
}

TimeNs VehicleParams::outer_period_ns() const {
  return quadrotor.physics_period_ns() *
         static_cast<TimeNs>(std::llround(quadrotor.physics_rate_hz / controller.outer_rate_hz));
}

VehicleParams LoadVehicleParamsFile(const std::string& filename) {
  return LoadOptions<VehicleParams>(LoadYamlFile(filename), "");
}

Se3Controller::Se3Controller(const QuadrotorParams& quadrotor, const ControllerParams& params)
    : quadrotor_(quadrotor), params_(params) {
  VehicleParams{.quadrotor = quadrotor_, .controller = params_}.Validate("");
}

OuterCommand Se3Controller::Compute(const QuadrotorState& state, const FlatState& reference) const {
  CheckReferenceFinite(reference);
  ARCNAV_THROW_UNLESS(state.AllFinite(), "controller state: every field must be finite");
  const ControllerParams& k = params_;
  const double g = quadrotor_.gravity_mps2;
  OuterCommand out;

  // Position loop with acceleration feed-forward: desired specific thrust (force / mass).
  out.p_error_W = state.p_WB - reference.p_W;
  out.v_error_W = state.v_WB - reference.v_W;
  Eigen::Vector3d a_cmd = -k.kp_position_per_s2.cwiseProduct(out.p_error_W) -
                          k.kd_velocity_per_s.cwiseProduct(out.v_error_W) + reference.a_W +
                          Eigen::Vector3d(0.0, 0.0, g);

  // Saturation, altitude first: clamp the vertical part, then cut horizontal acceleration to
  // the tilt cone and the collective limit.
  const double a_max =
      k.max_collective_fraction * 4.0 * quadrotor_.rotor_thrust_max_N / quadrotor_.mass_kg;
  const double a_z = std::clamp(a_cmd.z(), k.min_collective_accel_mps2, a_max);
  if (a_z != a_cmd.z()) out.collective_saturated = true;
  const double a_xy_tilt = a_z * std::tan(k.max_tilt_rad);
  const double a_xy_total = std::sqrt(std::max(0.0, a_max * a_max - a_z * a_z));
  const double a_xy_max = std::min(a_xy_tilt, a_xy_total);
  const double a_xy = std::hypot(a_cmd.x(), a_cmd.y());
  if (a_xy > a_xy_max) {
    const double scale = a_xy_max / a_xy;
    a_cmd.x() *= scale;
    a_cmd.y() *= scale;
    if (a_xy_tilt <= a_xy_total) {
      out.tilt_saturated = true;
    } else {
      out.collective_saturated = true;
    }
  }
  a_cmd.z() = a_z;
  out.a_cmd_W = a_cmd;

  // Desired attitude D: z_D along the thrust, heading from the reference yaw (Lee 2010 with
  // b1d = (cos ψ, sin ψ, 0)). The tilt limit keeps z_D away from the horizontal plane.
  const double c = a_cmd.norm();
  const Eigen::Vector3d z_D = a_cmd / c;
  const Eigen::Vector3d x_C(std::cos(reference.yaw), std::sin(reference.yaw), 0.0);
  const Eigen::Vector3d y_C(-std::sin(reference.yaw), std::cos(reference.yaw), 0.0);
  const Eigen::Vector3d y_D = z_D.cross(x_C).normalized();
  const Eigen::Vector3d x_D = y_D.cross(z_D);
  Eigen::Matrix3d R_WD;
  R_WD.col(0) = x_D;
  R_WD.col(1) = y_D;
  R_WD.col(2) = z_D;
  out.q_WD = Eigen::Quaterniond(R_WD);

  const Eigen::Matrix3d R_WB = state.q_WB.toRotationMatrix();
  // Lee's collective: project the desired force on the current body z axis.
  out.collective_thrust_N =
      std::clamp(quadrotor_.mass_kg * a_cmd.dot(R_WB.col(2)), 4.0 * quadrotor_.rotor_thrust_min_N,
                 k.max_collective_fraction * 4.0 * quadrotor_.rotor_thrust_max_N);

  // Body-rate feed-forward from differential flatness (rates of D expressed in D). With
  // a = c z_D:  ȧ = ċ z_D + c (q x_D − p y_D);  y_D ⊥ x_C gives the yaw rate r.
  Eigen::Vector3d w_ff_D = Eigen::Vector3d::Zero();
  const bool saturated = out.tilt_saturated || out.collective_saturated;
  const Eigen::Vector3d a_dot =
      (k.jerk_feedforward && !saturated) ? reference.j_W : Eigen::Vector3d::Zero();
  w_ff_D.x() = -a_dot.dot(y_D) / c;
  w_ff_D.y() = a_dot.dot(x_D) / c;
  w_ff_D.z() = (w_ff_D.x() * z_D.dot(x_C) + reference.yaw_rate * y_D.dot(y_C)) / x_D.dot(x_C);

  // Attitude loop: e_R = ½ vee(R_Dᵀ R − Rᵀ R_D); command rates = feed-forward − k_R e_R.
  const Eigen::Matrix3d R_BD = R_WB.transpose() * R_WD;
  const Eigen::Vector3d e_R = 0.5 * Vee(R_WD.transpose() * R_WB - R_BD);
  out.attitude_error_rad = Eigen::AngleAxisd(R_BD).angle();
  out.w_ff_B = R_BD * w_ff_D;
  Eigen::Vector3d w_cmd = out.w_ff_B - k.k_attitude_per_s.cwiseProduct(e_R);

  // Rate limits: roll and pitch scaled together (keep the tilt axis), yaw clamped alone.
  const Eigen::Vector3d& w_max = quadrotor_.max_body_rate_radps;
  const double xy_ratio =
      std::max(std::abs(w_cmd.x()) / w_max.x(), std::abs(w_cmd.y()) / w_max.y());
  if (xy_ratio > 1.0) {
    w_cmd.x() /= xy_ratio;
    w_cmd.y() /= xy_ratio;
    out.rate_saturated = true;
  }
  if (std::abs(w_cmd.z()) > w_max.z()) {
    w_cmd.z() = std::copysign(w_max.z(), w_cmd.z());
    out.rate_saturated = true;
  }
  out.w_cmd_B = w_cmd;
  return out;
}

CascadedController::CascadedController(const QuadrotorParams& quadrotor,
                                       const ControllerParams& params)
    : quadrotor_(quadrotor), params_(params), se3_(quadrotor, params), mixer_(quadrotor) {
  Reset();
}

void CascadedController::Reset() {
  diagnostics_ = ControllerDiagnostics{};
  diagnostics_.outer.collective_thrust_N = quadrotor_.mass_kg * quadrotor_.gravity_mps2;
  diagnostics_.outer.a_cmd_W = Eigen::Vector3d(0.0, 0.0, quadrotor_.gravity_mps2);
}

void CascadedController::UpdateOuter(const QuadrotorState& state, const FlatState& reference) {
  diagnostics_.outer = se3_.Compute(state, reference);
  ++diagnostics_.outer_updates;
  const OuterCommand& o = diagnostics_.outer;
  if (o.tilt_saturated || o.collective_saturated || o.rate_saturated) {
    ++diagnostics_.saturated_outer_updates;
  }
}

Eigen::Vector4d CascadedController::RotorCommands(const QuadrotorState& state) {
  ARCNAV_THROW_UNLESS(state.w_B.allFinite(), "controller state: w_B is not finite");
  const Eigen::Vector3d& J = quadrotor_.inertia_kgm2;
  const Eigen::Vector3d w_error = diagnostics_.outer.w_cmd_B - state.w_B;
  const Eigen::Vector3d torque_B = J.cwiseProduct(params_.k_rate_per_s.cwiseProduct(w_error)) +
                                   state.w_B.cross(J.cwiseProduct(state.w_B));
  diagnostics_.torque_cmd_B_Nm = torque_B;
  diagnostics_.rotor_thrust_cmd_N =
      mixer_.Mix(diagnostics_.outer.collective_thrust_N, torque_B, &diagnostics_.mixer);
  if (diagnostics_.mixer.any()) ++diagnostics_.saturated_mixer_calls;
  return diagnostics_.rotor_thrust_cmd_N;
}

}  // namespace arcnav
