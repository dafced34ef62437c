#pragma once
// Analytic synthetic depth frames for the RAPPIDS tests and benchmark: vertical cylinders,
// axis-aligned boxes and an optional ground plane, ray cast exactly per pixel.

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "arcnav/perception/depth_frame.h"

namespace arcnav::test {

struct Cylinder {
  Eigen::Vector2d c_W;  ///< axis position in the xy plane [m]
  double radius_m;
};
struct Box {
  Eigen::Vector3d lo_W, hi_W;
};
struct SyntheticScene {
  std::vector<Cylinder> cylinders;
  std::vector<Box> boxes;
  bool ground = false;  ///< the plane z = 0
};

/// Camera (optical, REP-103) on a level body at p_WB with yaw: z_C along the body's x.
inline Eigen::Isometry3d CameraPose(const Eigen::Vector3d& p_WB, double yaw) {
  Eigen::Matrix3d R_BC;
  R_BC << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  X_WC.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R_BC;
  X_WC.translation() = p_WB;
  return X_WC;
}

/// Smallest positive ray parameter of o + t·d hitting the scene (inf if none).
inline double CastRay(const SyntheticScene& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  double best = std::numeric_limits<double>::infinity();
  for (const Cylinder& c : s.cylinders) {
    const Eigen::Vector2d q = o.head<2>() - c.c_W;
    const Eigen::Vector2d dd = d.head<2>();
    const double A = dd.squaredNorm(), B = 2.0 * q.dot(dd),
                 C = q.squaredNorm() - c.radius_m * c.radius_m;
    if (A <= 0.0) continue;
    const double disc = B * B - 4 * A * C;
    if (disc < 0.0) continue;
    const double t = (-B - std::sqrt(disc)) / (2 * A);
    if (t > 0.0) best = std::min(best, t);
  }
  for (const Box& b : s.boxes) {
    double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
    bool hit = true;
    for (int i = 0; i < 3 && hit; ++i) {
      if (std::abs(d[i]) < 1e-15) {
        if (o[i] < b.lo_W[i] || o[i] > b.hi_W[i]) hit = false;
        continue;
      }
      double ta = (b.lo_W[i] - o[i]) / d[i], tb = (b.hi_W[i] - o[i]) / d[i];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
      if (t0 > t1) hit = false;
    }
    if (hit && t0 > 0.0) best = std::min(best, t0);
  }
  if (s.ground && d.z() < 0.0 && o.z() > 0.0) best = std::min(best, -o.z() / d.z());
  return best;
}

/// Renders depth along z_C (0 = no return beyond max range or nearer than min range).
inline DepthFrame Render(const SyntheticScene& s, const CameraIntrinsics& k,
                         const Eigen::Isometry3d& X_WC, TimeNs stamp_ns = 0) {
  DepthFrame f;
  f.intrinsics = k;
  f.X_WC = X_WC;
  f.stamp_ns = stamp_ns;
  f.depth_m.assign(static_cast<std::size_t>(k.width_px) * k.height_px, 0.0f);
  const Eigen::Matrix3d R_WC = X_WC.linear();
  for (int v = 0; v < k.height_px; ++v) {
    for (int u = 0; u < k.width_px; ++u) {
      const Eigen::Vector3d d_C((u - k.cx_px) / k.fx_px, (v - k.cy_px) / k.fy_px, 1.0);
      const double t = CastRay(s, X_WC.translation(), R_WC * d_C);
      if (t >= k.min_range_m && t <= k.max_range_m) {
        f.depth_m[static_cast<std::size_t>(v) * k.width_px + u] = static_cast<float>(t);
      }
    }
  }
  return f;
}

/// A small camera (same field of view as the D455 default, 1/4 the resolution).
inline CameraIntrinsics SmallCamera() {
  CameraIntrinsics k;
  k.width_px = 106;
  k.height_px = 60;
  k.fx_px = k.fy_px = 212.5 / 4.0;
  k.cx_px = 53.0;
  k.cy_px = 30.0;
  return k;
}

/// Random clutter in front of a camera at the origin looking along +x: cylinders and boxes
/// between 1 and 9 m, optionally a ground plane 1–2 m below.
inline SyntheticScene RandomScene(std::mt19937_64* rng, int n_cylinders, int n_boxes, bool ground) {
  auto U = [rng](double lo, double hi) {
    return lo + (hi - lo) * (static_cast<double>((*rng)() >> 11) * 0x1.0p-53);
  };
  SyntheticScene s;
  for (int i = 0; i < n_cylinders; ++i) {
    s.cylinders.push_back({Eigen::Vector2d(U(1.0, 9.0), U(-5.0, 5.0)), U(0.1, 0.5)});
  }
  for (int i = 0; i < n_boxes; ++i) {
    const Eigen::Vector3d c(U(1.5, 9.0), U(-5.0, 5.0), U(0.0, 3.0));
    const Eigen::Vector3d h(U(0.1, 0.8), U(0.1, 0.8), U(0.1, 0.8));
    s.boxes.push_back({c - h, c + h});
  }
  s.ground = ground;
  return s;
}

/// Poisson-like forest: trunks of 0.375 m radius at density rho [1/m^2] in [x0, x1] × [y0, y1],
/// with a clear disc of `clear_m` around the origin.
inline SyntheticScene Forest(std::uint64_t seed, double rho, double x0, double x1, double y0,
                             double y1, double clear_m) {
  std::mt19937_64 rng(seed);
  auto U = [&rng](double lo, double hi) {
    return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
  };
  SyntheticScene s;
  const int n = static_cast<int>(rho * (x1 - x0) * (y1 - y0));
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d c(U(x0, x1), U(y0, y1));
    if (c.norm() < clear_m) continue;
    s.cylinders.push_back({c, 0.375});
  }
  s.ground = true;
  return s;
}

}  // namespace arcnav::test
