#include "arcnav/scene/depth_camera.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <embree3/rtcore.h>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {

DepthCamera::DepthCamera(const DepthCameraOptions& options)
    : options_(options), X_BC_(Eigen::Isometry3d::Identity()) {
  options_.Validate();
  X_BC_ = options_.X_BC();
  const CameraIntrinsics& k = options_.intrinsics;
  for (int u = 0; u < k.width_px; ++u) {
    x_C_of_u_.push_back(static_cast<float>((u - k.cx_px) / k.fx_px));
  }
  for (int v = 0; v < k.height_px; ++v) {
    y_C_of_v_.push_back(static_cast<float>((v - k.cy_px) / k.fy_px));
  }
  // Tile-major layout: tile t's 16 lanes (4 rows of 4 pixels) are contiguous, so per-frame
  // set-up and read-back are straight vector loops.
  const int tiles_x = (k.width_px + 3) / 4, tiles_y = (k.height_px + 3) / 4;
  const std::size_t n = static_cast<std::size_t>(tiles_x) * tiles_y * 16;
  tile_x_C_.assign(n, 0.0f);
  tile_y_C_.assign(n, 0.0f);
  tile_pixel_.assign(n, -1);
  for (int ty = 0; ty < tiles_y; ++ty) {
    for (int tx = 0; tx < tiles_x; ++tx) {
      for (int lane = 0; lane < 16; ++lane) {
        const int u = 4 * tx + (lane & 3), v = 4 * ty + (lane >> 2);
        const std::size_t i = (static_cast<std::size_t>(ty) * tiles_x + tx) * 16 + lane;
        if (u >= k.width_px || v >= k.height_px) continue;
        tile_x_C_[i] = x_C_of_u_[u];
        tile_y_C_[i] = y_C_of_v_[v];
        tile_pixel_[i] = v * k.width_px + u;
      }
    }
  }
  // The inward normals of the four side planes of the view (through the optical centre and
  // the outer pixel edges): p_C is in view iff n · p_C >= 0 for all four.
  const double x_l = (-0.5 - k.cx_px) / k.fx_px, x_r = (k.width_px - 0.5 - k.cx_px) / k.fx_px;
  const double y_t = (-0.5 - k.cy_px) / k.fy_px, y_b = (k.height_px - 0.5 - k.cy_px) / k.fy_px;
  side_planes_C_ = {
      Eigen::Vector3d(1.0, 0.0, -x_l).normalized(), Eigen::Vector3d(-1.0, 0.0, x_r).normalized(),
      Eigen::Vector3d(0.0, 1.0, -y_t).normalized(), Eigen::Vector3d(0.0, -1.0, y_b).normalized()};
}

DepthFrame DepthCamera::Render(const Scene& scene, const Eigen::Isometry3d& X_WB,
                               TimeNs stamp_ns) const {
  DepthFrame frame;
  RenderInto(scene, X_WB, stamp_ns, &frame);
  return frame;
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr float kInfF = std::numeric_limits<float>::infinity();
// Length of the pieces a capsule is cut into for its pixel rectangles [m].
constexpr double kCapsulePieceM = 0.2;

// The inclusive pixel rectangle that may see the box [lo, hi] (world frame); empty (u0 > u1)
// when no part of the box lies in front of the camera within max range. The box is clipped
// to the half-space z_C >= eps (its corners there, and where its edges cross z_C = eps); the
// projection of the clipped box is the convex hull of those points' projections, so their
// bounding rectangle, widened by a pixel for rounding, holds every ray that can meet the box.
struct PixelRect {
  int u0 = 0, u1 = -1, v0 = 0, v1 = -1;
};

PixelRect ProjectBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                     const Eigen::Matrix3d& R_CW, const Eigen::Vector3d& p_WC,
                     const CameraIntrinsics& k, double far_m) {
  constexpr double kEps = 1e-3;
  Eigen::Vector3d p_C[8];
  double z_min = kInf;
  for (int corner = 0; corner < 8; ++corner) {
    const Eigen::Vector3d p_W((corner & 1) ? hi.x() : lo.x(), (corner & 2) ? hi.y() : lo.y(),
                              (corner & 4) ? hi.z() : lo.z());
    p_C[corner] = R_CW * (p_W - p_WC);
    z_min = std::min(z_min, p_C[corner].z());
  }
  PixelRect rect;
  if (z_min > far_m) return rect;
  double u_min = kInf, u_max = -kInf, v_min = kInf, v_max = -kInf;
  const auto add = [&](const Eigen::Vector3d& p) {
    const double u = k.cx_px + k.fx_px * p.x() / p.z(), v = k.cy_px + k.fy_px * p.y() / p.z();
    u_min = std::min(u_min, u);
    u_max = std::max(u_max, u);
    v_min = std::min(v_min, v);
    v_max = std::max(v_max, v);
  };
  for (int a = 0; a < 8; ++a) {
    if (p_C[a].z() >= kEps) add(p_C[a]);
    for (const int bit : {1, 2, 4}) {  // the box's 12 edges, each once (a without bit)
      const int b = a | bit;
      if (b == a) continue;
      const double za = p_C[a].z(), zb = p_C[b].z();
      if ((za < kEps) != (zb < kEps)) add(p_C[a] + (kEps - za) / (zb - za) * (p_C[b] - p_C[a]));
    }
  }
  if (!(u_min <= u_max)) return rect;  // wholly behind the camera
  const auto lower = [](double x, int n) {
    return static_cast<int>(std::clamp(std::floor(x) - 1.0, 0.0, static_cast<double>(n)));
  };
  const auto upper = [](double x, int n) {
    return static_cast<int>(std::clamp(std::ceil(x) + 1.0, -1.0, static_cast<double>(n - 1)));
  };
  rect.u0 = lower(u_min, k.width_px);
  rect.u1 = upper(u_max, k.width_px);
  rect.v0 = lower(v_min, k.height_px);
  rect.v1 = upper(v_max, k.height_px);
  return rect;
}

// Lowers depth[u] for u in [u0, u1] of one image row to the depth at which the row's rays meet
// the solid vertical cylinder (axis through the origin of the offset frame, radius² r2, z in
// [z0, z1]); o is the camera origin relative to the axis, and the ray of pixel u has the world
// direction base + x_C[u]·c0 (depth-parameterised). The side uses the closest-approach form
// t = t_c ∓ sqrt(h²/a), which keeps precision for rays far from the axis; a ray from inside
// sees the wall (second root); caps are flat discs.
struct CylinderInRow {
  float c0x, c0y, c0z;  // pixel u's direction is base + x_C[u]·c0
  float base_x, base_y, base_z;
  float ox, oy, oz;  // the camera origin relative to the axis (z absolute)
  float r2, z0, z1;
};

void CylinderRow(const CylinderInRow& k, const float* __restrict x_C, int u0, int u1,
                 float* __restrict depth) {
  const CylinderInRow c = k;  // by value: no aliasing with depth
  for (int u = u0; u <= u1; ++u) {
    const float dx = c.base_x + x_C[u] * c.c0x;
    const float dy = c.base_y + x_C[u] * c.c0y;
    const float dz = c.base_z + x_C[u] * c.c0z;
    const float inv_a = 1.0f / std::max(dx * dx + dy * dy, 1e-30f);
    const float tc = -(c.ox * dx + c.oy * dy) * inv_a;
    const float qx = c.ox + tc * dx, qy = c.oy + tc * dy;
    const float h2 = c.r2 - (qx * qx + qy * qy);
    const float sq = std::sqrt(std::max(h2, 0.0f) * inv_a);
    const float t1 = tc - sq, t2 = tc + sq;
    const float zt1 = c.oz + t1 * dz, zt2 = c.oz + t2 * dz;
    const bool ok1 = (h2 >= 0.0f) & (t1 >= 0.0f) & (zt1 >= c.z0) & (zt1 <= c.z1);
    const bool ok2 = (h2 >= 0.0f) & (t2 >= 0.0f) & (zt2 >= c.z0) & (zt2 <= c.z1);
    const float t_side = ok1 ? t1 : (ok2 ? t2 : kInfF);
    const float inv_dz = 1.0f / dz;
    const float tb = (c.z0 - c.oz) * inv_dz, tt = (c.z1 - c.oz) * inv_dz;
    const float xb = c.ox + tb * dx, yb = c.oy + tb * dy;
    const float xt = c.ox + tt * dx, yt = c.oy + tt * dy;
    const bool okb = (tb >= 0.0f) & (xb * xb + yb * yb <= c.r2);
    const bool okt = (tt >= 0.0f) & (xt * xt + yt * yt <= c.r2);
    const float t_cap = std::min(okb ? tb : kInfF, okt ? tt : kInfF);
    depth[u] = std::min(depth[u], std::min(t_side, t_cap));
  }
}

}  // namespace

void DepthCamera::RenderInto(const Scene& scene, const Eigen::Isometry3d& X_WB, TimeNs stamp_ns,
                             DepthFrame* frame) const {
  ValidatePose(X_WB, "DepthCamera::Render X_WB");
  ARCNAV_THROW_UNLESS(scene.committed(), "DepthCamera::Render: the scene is not committed");
  const CameraIntrinsics& k = options_.intrinsics;
  const int width = k.width_px, height = k.height_px;
  frame->stamp_ns = stamp_ns;
  frame->intrinsics = k;
  frame->X_WC = X_WB * X_BC_;
  frame->depth_m.resize(static_cast<std::size_t>(width) * height);
  float* depth = frame->depth_m.data();  // the nearest hit so far, +inf for none

  const Eigen::Matrix3d R_WC = frame->X_WC.linear();
  const Eigen::Vector3d p_WC = frame->X_WC.translation();
  float c0[3], c1[3], c2[3];  // the columns of R_WC: pixel (x, y) looks along x·c0 + y·c1 + c2
  for (int i = 0; i < 3; ++i) {
    c0[i] = static_cast<float>(R_WC(i, 0));
    c1[i] = static_cast<float>(R_WC(i, 1));
    c2[i] = static_cast<float>(R_WC(i, 2));
  }
  const float oz = static_cast<float>(p_WC.z());
  const float* x_C = x_C_of_u_.data();

  // Ground plane z = 0: t = -oz / dz, a hit when t >= 0 (NaN when the ray is level).
  const bool ground = scene.has_ground_plane();
  for (int v = 0; v < height; ++v) {
    const float base_z = y_C_of_v_[v] * c1[2] + c2[2];
    float* row = depth + static_cast<std::size_t>(v) * width;
    for (int u = 0; u < width; ++u) {
      const float tg = -oz / (base_z + x_C[u] * c0[2]);
      row[u] = (ground && tg >= 0.0f) ? tg : kInfF;
    }
  }

  // Geometry is rendered out to far_m: what lies between the range and it flags beyond_range.
  const double far_m = std::max(k.max_range_m, options_.far_returns_m);

  // Cylinders, each over its projected bounding rectangle.
  const Eigen::Matrix3d R_CW = R_WC.transpose();
  for (const Cylinder& c : scene.cylinders()) {
    const Eigen::Vector3d lo(c.x_m - c.radius_m, c.y_m - c.radius_m, c.z_min_m);
    const Eigen::Vector3d hi(c.x_m + c.radius_m, c.y_m + c.radius_m, c.z_max_m);
    const PixelRect rect = ProjectBox(lo, hi, R_CW, p_WC, k, far_m);
    if (rect.u0 > rect.u1 || rect.v0 > rect.v1) continue;  // also off-image rectangles
    CylinderInRow row{c0[0],
                      c0[1],
                      c0[2],
                      0.0f,
                      0.0f,
                      0.0f,
                      static_cast<float>(p_WC.x() - c.x_m),
                      static_cast<float>(p_WC.y() - c.y_m),
                      oz,
                      static_cast<float>(c.radius_m * c.radius_m),
                      static_cast<float>(c.z_min_m),
                      static_cast<float>(c.z_max_m)};
    for (int v = rect.v0; v <= rect.v1; ++v) {
      const float y = y_C_of_v_[v];
      row.base_x = y * c1[0] + c2[0];
      row.base_y = y * c1[1] + c2[1];
      row.base_z = y * c1[2] + c2[2];
      CylinderRow(row, x_C, rect.u0, rect.u1, depth + static_cast<std::size_t>(v) * width);
    }
  }

  // Capsules (branches), each culled by its bounding sphere against the view, then cut into
  // pieces whose projected bounding rectangles are tested pixel by pixel in double precision
  // (thin and oblique: one rectangle for a whole branch would hold mostly empty pixels).
  if (!scene.capsules().empty()) {
    const double max_range = far_m;
    const Eigen::Vector3d d0 = R_WC.col(0), d1 = R_WC.col(1), d2 = R_WC.col(2);
    for (const Capsule& c : scene.capsules()) {
      const Eigen::Vector3d ab = c.b_W - c.a_W;
      const double length = ab.norm();
      const double bound = 0.5 * length + c.radius_m;
      const Eigen::Vector3d mid_C = R_CW * (0.5 * (c.a_W + c.b_W) - p_WC);
      if (mid_C.z() + bound < 0.0 || mid_C.z() - bound > max_range) continue;
      bool outside = false;
      for (const Eigen::Vector3d& plane : side_planes_C_) outside |= plane.dot(mid_C) < -bound;
      if (outside) continue;
      const int pieces = std::max(1, static_cast<int>(std::ceil(length / kCapsulePieceM)));
      for (int j = 0; j < pieces; ++j) {
        const Eigen::Vector3d a = c.a_W + (static_cast<double>(j) / pieces) * ab;
        const Eigen::Vector3d b = c.a_W + (static_cast<double>(j + 1) / pieces) * ab;
        const Eigen::Vector3d lo = a.cwiseMin(b).array() - c.radius_m;
        const Eigen::Vector3d hi = a.cwiseMax(b).array() + c.radius_m;
        const PixelRect rect = ProjectBox(lo, hi, R_CW, p_WC, k, far_m);
        for (int v = rect.v0; v <= rect.v1; ++v) {
          const Eigen::Vector3d base = static_cast<double>(y_C_of_v_[v]) * d1 + d2;
          float* row = depth + static_cast<std::size_t>(v) * width;
          for (int u = rect.u0; u <= rect.u1; ++u) {
            const double t = RayCapsuleHit(c, p_WC, base + static_cast<double>(x_C_of_u_[u]) * d0);
            if (t < row[u]) row[u] = static_cast<float>(t);
          }
        }
      }
    }
  }

  // Boxes and meshes: Embree packets, each ray cut off at the nearest hit so far.
  if (auto* rtc_scene = static_cast<RTCScene>(scene.embree_triangle_scene())) {
    const float max_depth = static_cast<float>(far_m);
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    alignas(64) int valid[16];
    alignas(64) RTCRayHit16 rh;
    // Embree writes only tfar and the hit; the rest of the packet is set once.
    for (int lane = 0; lane < 16; ++lane) {
      rh.ray.org_x[lane] = static_cast<float>(p_WC.x());
      rh.ray.org_y[lane] = static_cast<float>(p_WC.y());
      rh.ray.org_z[lane] = oz;
      rh.ray.tnear[lane] = 0.0f;
      rh.ray.time[lane] = 0.0f;
      rh.ray.mask[lane] = 0xFFFFFFFFu;
      rh.ray.id[lane] = static_cast<unsigned>(lane);
      rh.ray.flags[lane] = 0;
    }
    const std::size_t n = tile_pixel_.size();
    for (std::size_t b = 0; b < n; b += 16) {
      const float* tx = &tile_x_C_[b];
      const float* ty = &tile_y_C_[b];
      const int* px = &tile_pixel_[b];
      for (int l = 0; l < 16; ++l) {
        rh.ray.dir_x[l] = tx[l] * c0[0] + ty[l] * c1[0] + c2[0];
        rh.ray.dir_y[l] = tx[l] * c0[1] + ty[l] * c1[1] + c2[1];
        rh.ray.dir_z[l] = tx[l] * c0[2] + ty[l] * c1[2] + c2[2];
        rh.ray.tfar[l] = px[l] >= 0 ? std::min(depth[px[l]], max_depth) : 0.0f;
        rh.hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][l] = RTC_INVALID_GEOMETRY_ID;
        valid[l] = px[l] >= 0 ? -1 : 0;
      }
      rtcIntersect16(valid, rtc_scene, &context, &rh);
      for (int l = 0; l < 16; ++l) {
        if (px[l] >= 0 && rh.hit.geomID[l] != RTC_INVALID_GEOMETRY_ID) {
          depth[px[l]] = rh.ray.tfar[l];
        }
      }
    }
  }

  // Quantise and apply the range limits.
  const float min_depth = static_cast<float>(k.min_range_m);
  const float max_depth = static_cast<float>(k.max_range_m);
  const float q = static_cast<float>(options_.quantization_m);
  const float inv_q = q > 0.0f ? 1.0f / q : 0.0f;
  const float far_depth = static_cast<float>(options_.far_returns_m);
  const std::size_t n = frame->depth_m.size();
  frame->beyond_range.resize(n);  // keeps its storage when cleared below
  std::uint8_t* beyond = frame->beyond_range.data();
  std::size_t beyond_count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const float hit = depth[i];                                    // +inf: nothing out to far_m
    float d = std::min(hit, 2.0f * far_depth + 2.0f * max_depth);  // finite before rounding
    if (q > 0.0f) d = static_cast<float>(static_cast<int>(d * inv_q + 0.5f)) * q;
    depth[i] = (d >= min_depth && d <= max_depth) ? d : 0.0f;
    beyond[i] = (d > max_depth) & (hit <= far_depth) ? 1 : 0;
    beyond_count += beyond[i];
  }
  if (beyond_count == 0) frame->beyond_range.clear();
}

}  // namespace arcnav
