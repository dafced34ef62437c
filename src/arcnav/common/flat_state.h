#pragma once
// The flat state of a quadrotor reference (DESIGN §2): position and its first four
// derivatives in the world frame W, and yaw with two derivatives. Differential flatness maps
// it to attitude, body rates and thrust.

#include <cmath>

#include <Eigen/Core>

namespace arcnav {

struct FlatState {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  ///< position [m]
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();  ///< velocity [m/s]
  Eigen::Vector3d a_W = Eigen::Vector3d::Zero();  ///< acceleration [m/s^2]
  Eigen::Vector3d j_W = Eigen::Vector3d::Zero();  ///< jerk [m/s^3]
  Eigen::Vector3d s_W = Eigen::Vector3d::Zero();  ///< snap [m/s^4]
  double yaw = 0.0;                               ///< yaw about W z [rad]
  double yaw_rate = 0.0;                          ///< [rad/s]
  double yaw_acc = 0.0;                           ///< [rad/s^2]

  /// A state at rest (hover) at p_W with the given yaw.
  static FlatState Hover(const Eigen::Vector3d& p_W, double yaw) {
    FlatState s;
    s.p_W = p_W;
    s.yaw = yaw;
    return s;
  }

  /// True when every field is finite.
  bool AllFinite() const {
    return p_W.allFinite() && v_W.allFinite() && a_W.allFinite() && j_W.allFinite() &&
           s_W.allFinite() && std::isfinite(yaw) && std::isfinite(yaw_rate) &&
           std::isfinite(yaw_acc);
  }
};

}  // namespace arcnav
