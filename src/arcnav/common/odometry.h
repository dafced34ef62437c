#pragma once
// A vehicle state estimate as an estimator (VIO, the simulator's truth) reports it. A plain
// struct in common/ because the vehicle model produces it and the planners consume it, and
// neither should depend on the other for it.

#include <Eigen/Geometry>

#include "arcnav/common/time.h"

namespace arcnav {

/// Pose of the body frame B (FLU) in W (ENU), velocity of B in W, body rates in B, at stamp_ns
/// on the planner's clock.
struct Odometry {
  TimeNs stamp_ns = 0;
  Eigen::Vector3d p_WB = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v_WB = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_B = Eigen::Vector3d::Zero();
};

}  // namespace arcnav
