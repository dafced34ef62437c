#pragma once
// The description of a depth camera shared by the simulator's renderer and the ROS node:
// intrinsics, frame rate, depth step and the mounting on the body (DESIGN §2, §7).

#include <string>

#include <Eigen/Geometry>

#include "arcnav/perception/depth_frame.h"

namespace arcnav {

/// Parameters of a depth camera: what it measures (intrinsics, range), how often, and where it
/// sits on the vehicle. The simulator renders with them (scene/depth_camera.h); the ROS node
/// reads the same `camera` section for a real camera's mounting and range.
///
/// Extrinsics: X_BC = (R_BM · R_MC, p_BC_m). M is a mount frame aligned with the body (FLU)
/// and rotated by rpy_BM_rad (roll, pitch, yaw about x, y, z of B, applied as
/// Rz(yaw)·Ry(pitch)·Rx(roll)); R_MC is the fixed optical convention "optical z = mount x,
/// optical x = -mount y, optical y = -mount z". The defaults (p_BC_m = 0, rpy_BM_rad = 0)
/// put the camera at the body origin looking along body x. A positive pitch tilts the camera
/// down (FLU: +pitch about y_B turns x_B toward -z_B).
struct DepthCameraOptions {
  CameraIntrinsics intrinsics;    ///< D455 at 424x240, fx = fy = 212.5, 0.4–10 m
  double rate_hz = 30.0;          ///< frame rate [Hz] (the simulator renders at it)
  double quantization_m = 0.001;  ///< depth step [m] of the rendered image; 0 = none
  /// Simulator only: a surface between max_range_m and this distance gives no return but flags
  /// its pixel beyond_range (DepthFrame), as a D455 reports far surfaces that the range then
  /// cuts off; a pixel that sees nothing nearer (the sky) is a plain no-return. At most
  /// intrinsics.max_range_m (0 included): no flags. Default 20 m (a D455 reports surfaces to about
  /// 20 m).
  double far_returns_m = 20.0;
  Eigen::Vector3d p_BC_m = Eigen::Vector3d::Zero();      ///< camera origin in B
  Eigen::Vector3d rpy_BM_rad = Eigen::Vector3d::Zero();  ///< mount rotation, see above

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("intrinsics", &intrinsics);
    a->Visit("rate_hz", &rate_hz);
    a->Visit("quantization_m", &quantization_m);
    a->Visit("far_returns_m", &far_returns_m);
    a->Visit("p_BC_m", &p_BC_m);
    a->Visit("rpy_BM_rad", &rpy_BM_rad);
  }
  /// Throws InputError naming the key.
  void Validate(const std::string& path = "camera") const;

  /// The camera pose in the body frame.
  Eigen::Isometry3d X_BC() const;
};

/// R_MC of the optical convention: columns are C's axes in the (FLU) mount frame.
Eigen::Matrix3d OpticalRotation();

}  // namespace arcnav
