#pragma once
// Motor mixer: collective thrust and body torque -> four rotor thrusts through the inverse of
// the allocation matrix (quadrotor.h's rotor layout), with saturation handled by priority.
//
// Priority when the request cannot be met within [rotor_thrust_min_N, rotor_thrust_max_N]:
//   1. roll/pitch torque (attitude stability) — scaled down uniformly only when its own rotor
//      spread exceeds the thrust range;
//   2. collective thrust — shifted (up or down) just enough to fit the roll/pitch pattern;
//   3. yaw torque — scaled down to the headroom left (yaw drag torques are weak and yaw
//      errors are harmless to the flight path).
// The result always lies within the limits; no heap allocation.

#include <Eigen/Core>

#include "arcnav/vehicle/quadrotor.h"

namespace arcnav {

/// Which priorities had to give way in the last Mix().
struct MixerSaturation {
  bool roll_pitch = false;  ///< roll/pitch torque was scaled down
  bool collective = false;  ///< collective thrust was shifted from the request
  bool yaw = false;         ///< yaw torque was scaled down
  bool any() const { return roll_pitch || collective || yaw; }
};

class MotorMixer {
 public:
  /// Validates `params` (throws InputError).
  explicit MotorMixer(const QuadrotorParams& params);

  /// Rotor thrusts [N] realizing collective thrust `collective_N` along +z_B and torque
  /// `torque_B_Nm` (in B) as closely as the limits allow, in the priority order above.
  /// Inputs must be finite (throws InputError otherwise). `saturation` may be null.
  Eigen::Vector4d Mix(double collective_N, const Eigen::Vector3d& torque_B_Nm,
                      MixerSaturation* saturation) const;

 private:
  double f_min_N_;
  double f_max_N_;
  Eigen::Matrix4d allocation_inv_;
};

}  // namespace arcnav
