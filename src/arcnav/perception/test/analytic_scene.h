#pragma once
// Test and benchmark helper: scenes of spheres, axis-aligned boxes, vertical cylinders and a
// ground plane, rendered analytically (exact ray intersections, no meshes) into depth frames
// with the CameraIntrinsics pixel convention. Not part of the library.

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "arcnav/perception/depth_frame.h"

namespace arcnav::test {

struct Sphere {
  Eigen::Vector3d c_W;
  double radius_m;
};
struct Box {  // axis-aligned in W
  Eigen::Vector3d lo_W, hi_W;
};
struct VerticalCylinder {  // axis along z_W from z = 0 to height_m
  double x_m, y_m, radius_m, height_m;
};

struct AnalyticScene {
  std::vector<Sphere> spheres;
  std::vector<Box> boxes;
  std::vector<VerticalCylinder> cylinders;
  std::optional<double> ground_z_m;  // horizontal plane, seen from either side

  /// Smallest t > 0 with o + t d on a surface, +inf if none.
  double Intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                   const std::vector<const VerticalCylinder*>& cyls) const {
    double best = std::numeric_limits<double>::infinity();
    for (const Sphere& s : spheres) {
      const Eigen::Vector3d oc = o - s.c_W;
      const double a = d.squaredNorm(), b = oc.dot(d),
                   c = oc.squaredNorm() - s.radius_m * s.radius_m;
      const double disc = b * b - a * c;
      if (disc < 0.0) continue;
      const double sq = std::sqrt(disc);
      double t = (-b - sq) / a;
      if (t <= 0.0) t = (-b + sq) / a;
      if (t > 0.0) best = std::min(best, t);
    }
    for (const Box& bx : boxes) {
      double t0 = 0.0, t1 = best;
      bool hit = true;
      for (int k = 0; k < 3 && hit; ++k) {
        if (std::abs(d[k]) < 1e-15) {
          hit = o[k] >= bx.lo_W[k] && o[k] <= bx.hi_W[k];
          continue;
        }
        double ta = (bx.lo_W[k] - o[k]) / d[k], tb = (bx.hi_W[k] - o[k]) / d[k];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
        hit = t0 <= t1;
      }
      if (hit && t0 > 0.0) best = std::min(best, t0);
    }
    for (const VerticalCylinder* cy : cyls) {
      const double ox = o.x() - cy->x_m, oy = o.y() - cy->y_m;
      const double a = d.x() * d.x() + d.y() * d.y();
      if (a < 1e-15) continue;
      const double b = ox * d.x() + oy * d.y(), c = ox * ox + oy * oy - cy->radius_m * cy->radius_m;
      const double disc = b * b - a * c;
      if (disc < 0.0) continue;
      const double t = (-b - std::sqrt(disc)) / a;
      if (t <= 0.0 || t >= best) continue;
      const double z = o.z() + t * d.z();
      if (z >= 0.0 && z <= cy->height_m) best = t;
    }
    if (ground_z_m && std::abs(d.z()) > 1e-15) {
      const double t = (*ground_z_m - o.z()) / d.z();
      if (t > 0.0) best = std::min(best, t);
    }
    return best;
  }

  /// A depth frame seen from X_WC (optical frame): depth = z_C of the first hit, 0 beyond
  /// range or below min range.
  DepthFrame Render(const CameraIntrinsics& K, const Eigen::Isometry3d& X_WC,
                    TimeNs stamp_ns) const {
    std::vector<const VerticalCylinder*> cyls;
    const Eigen::Vector3d o = X_WC.translation();
    for (const VerticalCylinder& c : cylinders) {
      const double dx = c.x_m - o.x(), dy = c.y_m - o.y();
      if (std::hypot(dx, dy) <= K.max_range_m * 2.0 + c.radius_m) cyls.push_back(&c);
    }
    const Eigen::Matrix3d R_WC = X_WC.linear();
    std::vector<float> depth(static_cast<std::size_t>(K.width_px) * K.height_px, 0.0f);
    for (int v = 0; v < K.height_px; ++v) {
      for (int u = 0; u < K.width_px; ++u) {
        const Eigen::Vector3d d_C = K.BackProject(u, v, 1.0);  // z_C = 1: t is the depth
        const double t = Intersect(o, R_WC * d_C, cyls);
        depth[static_cast<std::size_t>(v) * K.width_px + u] =
            std::isfinite(t) ? static_cast<float>(t) : 0.0f;
      }
    }
    return DepthFrame::FromMetres(depth, K, X_WC, stamp_ns);
  }
};

/// Optical-frame pose of a forward camera on a body at p_W with yaw and pitch [rad]
/// (body FLU, pitch positive nose down).
inline Eigen::Isometry3d CameraPose(const Eigen::Vector3d& p_W, double yaw, double pitch) {
  Eigen::Matrix3d R_BC;
  R_BC.col(0) = Eigen::Vector3d(0, -1, 0);  // x_C = right
  R_BC.col(1) = Eigen::Vector3d(0, 0, -1);  // y_C = down
  R_BC.col(2) = Eigen::Vector3d(1, 0, 0);   // z_C = forward
  const Eigen::Matrix3d R_WB = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()))
                                   .toRotationMatrix();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R_WB * R_BC;
  X.translation() = p_W;
  return X;
}

}  // namespace arcnav::test
