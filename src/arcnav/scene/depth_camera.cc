#include "arcnav/scene/depth_camera.h"

#include <cmath>
#include <limits>

#include <embree3/rtcore.h>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {

void DepthCameraOptions::Validate(const std::string& path) const {
  intrinsics.Validate(path + ".intrinsics");
  CheckPositive(path + ".rate_hz", rate_hz);
  CheckInRange(path + ".quantization_m", quantization_m, 0.0, 1.0);
  ARCNAV_THROW_UNLESS(p_BC_m.allFinite(), path << ".p_BC_m: must be finite");
  ARCNAV_THROW_UNLESS(rpy_BM_rad.allFinite(), path << ".rpy_BM_rad: must be finite");
}

Eigen::Matrix3d OpticalRotation() {
  Eigen::Matrix3d R_MC;
  // Columns: x_C = -y_M, y_C = -z_M, z_C = x_M.
  R_MC.col(0) = -Eigen::Vector3d::UnitY();
  R_MC.col(1) = -Eigen::Vector3d::UnitZ();
  R_MC.col(2) = Eigen::Vector3d::UnitX();
  return R_MC;
}

Eigen::Isometry3d DepthCameraOptions::X_BC() const {
  const Eigen::Matrix3d R_BM = (Eigen::AngleAxisd(rpy_BM_rad.z(), Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(rpy_BM_rad.y(), Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(rpy_BM_rad.x(), Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R_BM * OpticalRotation();
  X.translation() = p_BC_m;
  return X;
}

DepthCamera::DepthCamera(const DepthCameraOptions& options)
    : options_(options), X_BC_(Eigen::Isometry3d::Identity()) {
  options_.Validate();
  X_BC_ = options_.X_BC();
  const CameraIntrinsics& k = options_.intrinsics;
  // Tile-major layout: tile t's 16 lanes (4 rows of 4 pixels) are contiguous, so per-frame
  // set-up and read-back are straight vector loops.
  const int tiles_x = (k.width_px + 3) / 4, tiles_y = (k.height_px + 3) / 4;
  const std::size_t n = static_cast<std::size_t>(tiles_x) * tiles_y * 16;
  dir_x_C_.assign(n, 0.0f);
  dir_y_C_.assign(n, 0.0f);
  dir_z_C_.assign(n, 1.0f);
  t_max_.assign(n, 0.0f);
  pixel_.assign(n, -1);
  for (int ty = 0; ty < tiles_y; ++ty) {
    for (int tx = 0; tx < tiles_x; ++tx) {
      for (int lane = 0; lane < 16; ++lane) {
        const int u = 4 * tx + (lane & 3), v = 4 * ty + (lane >> 2);
        const std::size_t i = (static_cast<std::size_t>(ty) * tiles_x + tx) * 16 + lane;
        if (u >= k.width_px || v >= k.height_px) continue;
        // Unit length: Embree and the cylinder callback expect t to be a distance.
        const Eigen::Vector3d d =
            Eigen::Vector3d((u - k.cx_px) / k.fx_px, (v - k.cy_px) / k.fy_px, 1.0).normalized();
        dir_x_C_[i] = static_cast<float>(d.x());
        dir_y_C_[i] = static_cast<float>(d.y());
        dir_z_C_[i] = static_cast<float>(d.z());
        t_max_[i] = static_cast<float>(k.max_range_m) / dir_z_C_[i];
        pixel_[i] = v * k.width_px + u;
      }
    }
  }
  // Frustum through the outer pixel edges (half a pixel beyond the outermost ray), and the
  // far plane z_C = max range.
  const double x0 = (-0.5 - k.cx_px) / k.fx_px, x1 = (k.width_px - 0.5 - k.cx_px) / k.fx_px;
  const double y0 = (-0.5 - k.cy_px) / k.fy_px, y1 = (k.height_px - 0.5 - k.cy_px) / k.fy_px;
  frustum_C_ = {
      {1, 0, -x0, 0}, {-1, 0, x1, 0}, {0, 1, -y0, 0}, {0, -1, y1, 0}, {0, 0, -1, k.max_range_m}};
}

DepthFrame DepthCamera::Render(const Scene& scene, const Eigen::Isometry3d& X_WB,
                               TimeNs stamp_ns) const {
  DepthFrame frame;
  RenderInto(scene, X_WB, stamp_ns, &frame);
  return frame;
}

void DepthCamera::RenderInto(const Scene& scene, const Eigen::Isometry3d& X_WB, TimeNs stamp_ns,
                             DepthFrame* frame) const {
  ValidatePose(X_WB, "DepthCamera::Render X_WB");
  auto* rtc_scene = static_cast<RTCScene>(scene.embree_scene());
  const Eigen::Isometry3d X_WC = X_WB * X_BC_;
  CulledView view;
  if (options_.frustum_culling) {
    std::vector<Eigen::Vector4d> planes_W;
    for (const Eigen::Vector4d& pl : frustum_C_) {
      const Eigen::Vector3d n_W = X_WC.linear() * pl.head<3>();
      planes_W.emplace_back(n_W.x(), n_W.y(), n_W.z(), pl.w() - n_W.dot(X_WC.translation()));
    }
    view = scene.Cull(planes_W);
    rtc_scene = static_cast<RTCScene>(view.embree_scene());
  }
  const CameraIntrinsics& k = options_.intrinsics;
  const int width = k.width_px, height = k.height_px;
  frame->stamp_ns = stamp_ns;
  frame->intrinsics = k;
  frame->X_WC = X_WC;
  frame->depth_m.resize(static_cast<std::size_t>(width) * height);

  const Eigen::Matrix3f R_WC = frame->X_WC.linear().cast<float>();
  const Eigen::Vector3d p_WC = frame->X_WC.translation();
  const float oz = static_cast<float>(p_WC.z());
  const bool ground = scene.has_ground_plane();
  const float min_depth = static_cast<float>(k.min_range_m);
  const float max_depth = static_cast<float>(k.max_range_m);
  const float q = static_cast<float>(options_.quantization_m);
  const float inv_q = q > 0.0f ? 1.0f / q : 0.0f;
  const float inf = std::numeric_limits<float>::infinity();

  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) int valid[16];
  alignas(64) RTCRayHit16 rh;
  alignas(64) float t_ground[16];
  alignas(64) float depth[16];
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
  float* out = frame->depth_m.data();
  const std::size_t n = pixel_.size();
  for (std::size_t base = 0; base < n; base += 16) {
    const float* dx = &dir_x_C_[base];
    const float* dy = &dir_y_C_[base];
    const float* dz = &dir_z_C_[base];
    const float* tm = &t_max_[base];
    const int* px = &pixel_[base];
    for (int l = 0; l < 16; ++l) {
      const float wx = R_WC(0, 0) * dx[l] + R_WC(0, 1) * dy[l] + R_WC(0, 2) * dz[l];
      const float wy = R_WC(1, 0) * dx[l] + R_WC(1, 1) * dy[l] + R_WC(1, 2) * dz[l];
      const float wz = R_WC(2, 0) * dx[l] + R_WC(2, 1) * dy[l] + R_WC(2, 2) * dz[l];
      rh.ray.dir_x[l] = wx;
      rh.ray.dir_y[l] = wy;
      rh.ray.dir_z[l] = wz;
      const float tg = -oz / wz;  // NaN or negative when the ray never meets z = 0
      t_ground[l] = (ground && tg >= 0.0f) ? tg : inf;
      rh.ray.tfar[l] = std::min(tm[l], t_ground[l]);
      rh.hit.geomID[l] = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0][l] = RTC_INVALID_GEOMETRY_ID;
      valid[l] = px[l] >= 0 ? -1 : 0;
    }
    rtcIntersect16(valid, rtc_scene, &context, &rh);
    for (int l = 0; l < 16; ++l) {
      const bool hit = rh.hit.geomID[l] != RTC_INVALID_GEOMETRY_ID;
      const float t = hit ? rh.ray.tfar[l] : (t_ground[l] <= tm[l] ? t_ground[l] : inf);
      float d = std::min(t * dz[l], 2.0f * max_depth);  // finite before the integer rounding
      if (q > 0.0f) d = static_cast<float>(static_cast<int>(d * inv_q + 0.5f)) * q;
      depth[l] = (d >= min_depth && d <= max_depth) ? d : 0.0f;
    }
    for (int l = 0; l < 16; ++l) {
      if (px[l] >= 0) out[px[l]] = depth[l];
    }
  }
}

}  // namespace arcnav
