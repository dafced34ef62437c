#pragma once
// A simulated D455-like depth camera (DESIGN §7): renders a Scene into a DepthFrame the
// perception code takes as is.
//
// Model: a pinhole in the optical frame C (x right, y down, z forward). Pixel (u, v) looks
// along ((u - cx)/fx, (v - cy)/fy, 1) — pixel centres at integer coordinates, matching the
// back-projection p_C = depth · ((u - cx)/fx, (v - cy)/fy, 1) used by perception. Depth is z_C
// of the first surface hit (not the range along the ray), quantised to `quantization_m`; a
// pixel whose first surface is nearer than min_range_m or farther than max_range_m (or that
// sees nothing) is 0 = no return; one whose first surface lies between max_range_m and
// far_returns_m is also flagged beyond_range (the ray is free to the range). Rendering is exact for
// the scene's analytic shapes (ground plane, cylinders, planar box faces) up to float ray
// arithmetic (~1e-5 m).
//
// How (a ray's parameter is its depth, since its direction has z_C = 1):
//  - the ground plane analytically, at every pixel;
//  - each vertical cylinder exactly, over the pixels inside the projection of its bounding
//    box: a cylinder whose box lies behind the camera or beyond max range costs nothing, one
//    whose box straddles the camera plane is tested over the whole image. A forest needs no
//    BVH, and the per-pixel test is a branch-free loop the compiler vectorises;
//  - each capsule (a branch) exactly in double precision (RayCapsuleHit), when its bounding
//    sphere meets the view, over the projected boxes of 0.2 m pieces of it;
//  - boxes and meshes with Embree 3: 4x4 pixel tiles traced as 16-ray packets (coherent
//    context), each ray's far limit the nearest depth found so far, so the BVH culls whatever
//    lies behind a trunk, under the ground or beyond far_returns_m.
// docs/scene.md has the measured cost.
//
// Thread-safety: Render is const and keeps its state on the stack; one DepthCamera may render
// from several threads at once, also into the same Scene.

#include <array>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "arcnav/common/time.h"
#include "arcnav/perception/depth_camera_options.h"
#include "arcnav/perception/depth_frame.h"
#include "arcnav/scene/scene.h"

namespace arcnav {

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
  // Inward unit normals of the view's four side planes in C (capsule culling).
  std::array<Eigen::Vector3d, 4> side_planes_C_;
};

}  // namespace arcnav
