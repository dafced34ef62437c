#pragma once
// A simulated D455-like depth camera (DESIGN §7): renders a Scene by Embree ray casting into a
// DepthFrame the perception code takes as is.
//
// Model: a pinhole in the optical frame C (x right, y down, z forward). Pixel (u, v) looks
// along the unit direction of ((u - cx)/fx, (v - cy)/fy, 1) — pixel centres at integer
// coordinates, matching the back-projection p_C = depth · ((u - cx)/fx, (v - cy)/fy, 1) used
// by perception. Depth is z_C of the first surface hit (not the range along the ray),
// quantised to `quantization_m`; a pixel whose first surface is nearer than min_range_m or
// farther than max_range_m (or that sees nothing) is 0 = no return. Rendering is exact for the
// scene's analytic shapes (user-geometry cylinders, planar box faces, the analytic ground
// plane) up to float ray arithmetic (~1e-5 m).
//
// Performance: 4x4 pixel tiles traced as 16-ray packets (rtcIntersect16, coherent context);
// every ray's far limit is the lesser of the max-range depth and its ground-plane hit, so
// the BVH culls everything beyond the sensing range or under the ground. See docs/scene.md
// for the measured cost.
//
// Thread-safety: Render is const and keeps its state on the stack; one DepthCamera may render
// from several threads at once, also into the same Scene.

#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "arcnav/common/time.h"
#include "arcnav/perception/depth_frame.h"
#include "arcnav/scene/scene.h"

namespace arcnav {

/// Parameters of the simulated depth camera.
///
/// Extrinsics: X_BC = (R_BM · R_MC, p_BC_m). M is a mount frame aligned with the body (FLU)
/// and rotated by rpy_BM_rad (roll, pitch, yaw about x, y, z of B, applied as
/// Rz(yaw)·Ry(pitch)·Rx(roll)); R_MC is the fixed optical convention "optical z = mount x,
/// optical x = -mount y, optical y = -mount z". The defaults (p_BC_m = 0, rpy_BM_rad = 0)
/// put the camera at the body origin looking along body x. A positive pitch tilts the camera
/// down (FLU: +pitch about y_B turns x_B toward -z_B).
struct DepthCameraOptions {
  CameraIntrinsics intrinsics;    ///< D455 at 424x240, fx = fy = 212.5, 0.4–10 m
  double rate_hz = 30.0;          ///< frame rate the simulator renders at
  double quantization_m = 0.001;  ///< depth step; 0 = no quantisation
  Eigen::Vector3d p_BC_m = Eigen::Vector3d::Zero();      ///< camera origin in B
  Eigen::Vector3d rpy_BM_rad = Eigen::Vector3d::Zero();  ///< mount rotation, see above
  /// Trace only the cylinders whose boxes meet the view frustum (depth <= max_range_m): a
  /// per-frame sub-scene. The image is identical either way; culling is ~2x faster in a forest.
  bool frustum_culling = true;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("intrinsics", &intrinsics);
    a->Visit("rate_hz", &rate_hz);
    a->Visit("quantization_m", &quantization_m);
    a->Visit("p_BC_m", &p_BC_m);
    a->Visit("rpy_BM_rad", &rpy_BM_rad);
    a->Visit("frustum_culling", &frustum_culling);
  }
  /// Throws InputError naming the key.
  void Validate(const std::string& path = "depth_camera") const;

  /// The camera pose in the body frame.
  Eigen::Isometry3d X_BC() const;
};

/// R_MC of the optical convention: columns are C's axes in the (FLU) mount frame.
Eigen::Matrix3d OpticalRotation();

class DepthCamera {
 public:
  /// Validates `options`.
  explicit DepthCamera(const DepthCameraOptions& options = {});

  /// Renders `scene` (committed) from body pose X_WB; the frame's X_WC = X_WB · X_BC.
  /// Throws InputError on a non-rigid pose or an uncommitted scene.
  DepthFrame Render(const Scene& scene, const Eigen::Isometry3d& X_WB, TimeNs stamp_ns) const;

  /// Same, reusing `frame`'s storage (no allocation after the first call).
  void RenderInto(const Scene& scene, const Eigen::Isometry3d& X_WB, TimeNs stamp_ns,
                  DepthFrame* frame) const;

  const DepthCameraOptions& options() const { return options_; }
  const Eigen::Isometry3d& X_BC() const { return X_BC_; }

 private:
  DepthCameraOptions options_;
  Eigen::Isometry3d X_BC_;
  // Per 4x4 tile lane (tile-major): unit ray direction in C, ray length at max range, and
  // the pixel index (-1 for lanes past the image edge).
  std::vector<float> dir_x_C_, dir_y_C_, dir_z_C_, t_max_;
  std::vector<int> pixel_;
  std::vector<Eigen::Vector4d> frustum_C_;  // inward planes (n, w): n·p_C + w >= 0
};

}  // namespace arcnav
