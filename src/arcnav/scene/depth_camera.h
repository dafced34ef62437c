#pragma once
// A simulated D455-like depth camera (DESIGN §7): renders a Scene into a DepthFrame the
// perception code takes as is.
//
// Model: a pinhole in the optical frame C (x right, y down, z forward). Pixel (u, v) looks
// along ((u - cx)/fx, (v - cy)/fy, 1) — pixel centres at integer coordinates, matching the
// back-projection p_C = depth · ((u - cx)/fx, (v - cy)/fy, 1) used by perception. Depth is z_C
// of the first surface hit (not the range along the ray), quantised to `quantization_m`; a
// pixel whose first surface is nearer than min_range_m or farther than max_range_m (or that
// sees nothing) is 0 = no return. Rendering is exact for the scene's analytic shapes (ground
// plane, cylinders, planar box faces) up to float ray arithmetic (~1e-5 m).
//
// How (a ray's parameter is its depth, since its direction has z_C = 1):
//  - the ground plane analytically, at every pixel;
//  - each vertical cylinder exactly, over the pixels inside the projection of its bounding
//    box: a cylinder whose box lies behind the camera or beyond max range costs nothing, one
//    whose box straddles the camera plane is tested over the whole image. A forest needs no
//    BVH, and the per-pixel test is a branch-free loop the compiler vectorises;
//  - boxes and meshes with Embree 3: 4x4 pixel tiles traced as 16-ray packets (coherent
//    context), each ray's far limit the nearest depth found so far, so the BVH culls whatever
//    lies behind a trunk, under the ground or beyond the sensing range.
// docs/scene.md has the measured cost.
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

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("intrinsics", &intrinsics);
    a->Visit("rate_hz", &rate_hz);
    a->Visit("quantization_m", &quantization_m);
    a->Visit("p_BC_m", &p_BC_m);
    a->Visit("rpy_BM_rad", &rpy_BM_rad);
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
  // Per column u and row v: the ray direction's x_C and y_C (its z_C is 1).
  std::vector<float> x_C_of_u_, y_C_of_v_;
  // Per 4x4 tile lane (tile-major) for the Embree packets: the same, and the pixel index
  // (-1 for lanes past the image edge).
  std::vector<float> tile_x_C_, tile_y_C_;
  std::vector<int> tile_pixel_;
};

}  // namespace arcnav
