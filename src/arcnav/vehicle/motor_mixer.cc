#include "arcnav/vehicle/motor_mixer.h"

#include <algorithm>
#include <cmath>

#include "arcnav/common/check.h"

namespace arcnav {

MotorMixer::MotorMixer(const QuadrotorParams& params) {
  params.Validate();
  f_min_N_ = params.rotor_thrust_min_N;
  f_max_N_ = params.rotor_thrust_max_N;
  allocation_inv_ = params.AllocationMatrix().inverse();
}

Eigen::Vector4d MotorMixer::Mix(double collective_N, const Eigen::Vector3d& torque_B_Nm,
                                MixerSaturation* saturation) const {
  ARCNAV_THROW_UNLESS(std::isfinite(collective_N) && torque_B_Nm.allFinite(),
                      "MotorMixer::Mix: collective_N and torque_B_Nm must be finite");
  MixerSaturation sat;
  if (saturation != nullptr) *saturation = sat;
  // A feasible request is met exactly (the priorities below would otherwise give up
  // collective in corners where the yaw pattern is what makes roll/pitch fit).
  const Eigen::Vector4d exact = allocation_inv_ * Eigen::Vector4d(collective_N, torque_B_Nm.x(),
                                                                  torque_B_Nm.y(), torque_B_Nm.z());
  if (exact.minCoeff() >= f_min_N_ && exact.maxCoeff() <= f_max_N_) return exact;

  const double range = f_max_N_ - f_min_N_;

  // 1. Roll/pitch pattern (zero-sum over the rotors in the X layout).
  Eigen::Vector4d f_rp =
      allocation_inv_.col(1) * torque_B_Nm.x() + allocation_inv_.col(2) * torque_B_Nm.y();
  const double spread = f_rp.maxCoeff() - f_rp.minCoeff();
  if (spread > range) {
    f_rp *= range / spread;
    sat.roll_pitch = true;
  }

  // 2. Collective: the layout is symmetric, so collective thrust is a uniform shift F/4.
  double shift = collective_N / 4.0;
  const double shift_lo = f_min_N_ - f_rp.minCoeff();
  const double shift_hi = f_max_N_ - f_rp.maxCoeff();
  if (shift < shift_lo) {
    shift = shift_lo;
    sat.collective = true;
  } else if (shift > shift_hi) {
    shift = shift_hi;
    sat.collective = true;
  }
  const Eigen::Vector4d base = f_rp.array() + shift;

  // 3. Yaw within what is left.
  const Eigen::Vector4d f_yaw = allocation_inv_.col(3) * torque_B_Nm.z();
  double scale = 1.0;
  for (int i = 0; i < 4; ++i) {
    if (f_yaw[i] > 0.0) {
      scale = std::min(scale, (f_max_N_ - base[i]) / f_yaw[i]);
    } else if (f_yaw[i] < 0.0) {
      scale = std::min(scale, (f_min_N_ - base[i]) / f_yaw[i]);
    }
  }
  scale = std::max(scale, 0.0);
  if (scale < 1.0) sat.yaw = true;

  if (saturation != nullptr) *saturation = sat;
  // The clamp only removes round-off; the steps above already fit the limits.
  return (base + scale * f_yaw).cwiseMax(f_min_N_).cwiseMin(f_max_N_);
}

}  // namespace arcnav
