#pragma once
// One depth image with its camera model, pose and time: what a depth camera (simulated or
// real) hands the planners. DESIGN §5, §7.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "arcnav/common/time.h"

namespace arcnav {

/// Pinhole intrinsics of a depth camera in the optical frame C (x right, y down, z forward).
/// Defaults: a RealSense D455 at 424x240 (≈ 90° x 59° field of view) with the paper's 10 m
/// sensing range.
struct CameraIntrinsics {
  int width_px = 424;
  int height_px = 240;
  double fx_px = 212.5;
  double fy_px = 212.5;
  double cx_px = 212.0;
  double cy_px = 120.0;
  double min_range_m = 0.4;   ///< nearest depth the sensor reports
  double max_range_m = 10.0;  ///< sensing horizon; farther surfaces give no return

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("width_px", &width_px);
    a->Visit("height_px", &height_px);
    a->Visit("fx_px", &fx_px);
    a->Visit("fy_px", &fy_px);
    a->Visit("cx_px", &cx_px);
    a->Visit("cy_px", &cy_px);
    a->Visit("min_range_m", &min_range_m);
    a->Visit("max_range_m", &max_range_m);
  }
  /// Throws InputError naming the field (non-positive size or focal length, bad ranges).
  void Validate(const std::string& path = "camera") const;

  // Pixel convention (OpenCV / ROS CameraInfo): pixel centres sit at integer coordinates, so
  // pixel (u, v) (column u, row v) with depth d is the point
  //   p_C = ((u - cx) d / fx, (v - cy) d / fy, d),
  // and a point p_C with z > 0 falls on pixel (round(fx x/z + cx), round(fy y/z + cy)).
  // Renderers and the depth history both use these two functions so the convention lives in
  // one place.

  /// The point p_C [m] seen at pixel (u, v) with depth `depth_m` along z_C.
  Eigen::Vector3d BackProject(int u, int v, double depth_m) const {
    return {(u - cx_px) * depth_m / fx_px, (v - cy_px) * depth_m / fy_px, depth_m};
  }
  /// Continuous image coordinates (u, v) [px] of p_C. Pre-condition: p_C.z() > 0.
  Eigen::Vector2d Project(const Eigen::Vector3d& p_C) const {
    return {fx_px * p_C.x() / p_C.z() + cx_px, fy_px * p_C.y() / p_C.z() + cy_px};
  }
};

/// A depth image, row-major, depth along the optical axis z_C in metres; 0 means no return.
/// Invariant after `Validate()`: depth_m.size() == width * height, every value finite and
/// either 0 or within [min_range_m, max_range_m]; X_WC finite with an orthonormal rotation.
struct DepthFrame {
  TimeNs stamp_ns = 0;
  CameraIntrinsics intrinsics;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  std::vector<float> depth_m;
  /// Empty, or one flag per pixel: 1 where the pixel has no return within range (depth 0) but
  /// the sensor saw a surface beyond max_range_m, so its ray is free up to the range whatever
  /// the no-return policy (a D455 reports far surfaces; FromMillimetres flags what lies beyond
  /// the range). 0 elsewhere; never 1 on a pixel with a return. Planners that do not use it
  /// see such a pixel as a plain no-return.
  std::vector<std::uint8_t> beyond_range;

  bool BeyondRange(std::size_t i) const { return !beyond_range.empty() && beyond_range[i] != 0; }

  float Depth(int u, int v) const {
    return depth_m[static_cast<std::size_t>(v) * intrinsics.width_px + u];
  }

  /// From 16-bit millimetres (RealSense 16UC1). 0 = no return. Values nearer than min_range_m
  /// become 0 (no return); values beyond max_range_m become 0 flagged beyond_range.
  static DepthFrame FromMillimetres(const std::vector<std::uint16_t>& depth_mm,
                                    const CameraIntrinsics& intrinsics,
                                    const Eigen::Isometry3d& X_WC, TimeNs stamp_ns);
  /// From 32-bit float metres (32FC1). 0, NaN and -inf = no return (REP 118: invalid, too
  /// near); values nearer than min_range_m become 0; values beyond max_range_m and +inf (REP
  /// 118: too far) become 0 flagged beyond_range.
  static DepthFrame FromMetres(const std::vector<float>& depth_m,
                               const CameraIntrinsics& intrinsics, const Eigen::Isometry3d& X_WC,
                               TimeNs stamp_ns);

  /// Throws InputError: size mismatch with intrinsics, bad intrinsics, NaN or non-rigid pose,
  /// non-finite or out-of-range depth.
  void Validate() const;

  /// Number of pixels with a return.
  int CountValid() const;
};

/// Throws InputError naming `what` unless X is finite with an orthonormal, right-handed
/// rotation.
void ValidatePose(const Eigen::Isometry3d& X, const std::string& what);

}  // namespace arcnav
