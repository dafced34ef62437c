#include "arcnav/perception/depth_frame.h"

#include <cmath>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {

void CameraIntrinsics::Validate(const std::string& path) const {
  CheckAtLeast(path + ".width_px", width_px, 1);
  CheckAtLeast(path + ".height_px", height_px, 1);
  CheckPositive(path + ".fx_px", fx_px);
  CheckPositive(path + ".fy_px", fy_px);
  CheckFinite(path + ".cx_px", cx_px);
  CheckFinite(path + ".cy_px", cy_px);
  CheckPositive(path + ".min_range_m", min_range_m);
  CheckPositive(path + ".max_range_m", max_range_m);
  ARCNAV_THROW_UNLESS(max_range_m > min_range_m, path << ".max_range_m (" << max_range_m
                                                      << ") must exceed min_range_m ("
                                                      << min_range_m << ")");
}

void ValidatePose(const Eigen::Isometry3d& X, const std::string& what) {
  ARCNAV_THROW_UNLESS(X.matrix().allFinite(), what << ": pose has non-finite entries");
  const Eigen::Matrix3d R = X.linear();
  const double orth_err = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
  ARCNAV_THROW_UNLESS(orth_err < 1e-6 && R.determinant() > 0.0,
                      what << ": rotation is not orthonormal (error " << orth_err << ")");
}

DepthFrame DepthFrame::FromMillimetres(const std::vector<std::uint16_t>& depth_mm,
                                       const CameraIntrinsics& intrinsics,
                                       const Eigen::Isometry3d& X_WC, TimeNs stamp_ns) {
  intrinsics.Validate();
  const std::size_t n = static_cast<std::size_t>(intrinsics.width_px) * intrinsics.height_px;
  ARCNAV_THROW_UNLESS(depth_mm.size() == n,
                      "depth image: " << depth_mm.size() << " pixels, intrinsics say "
                                      << intrinsics.width_px << "x" << intrinsics.height_px);
  DepthFrame f;
  f.stamp_ns = stamp_ns;
  f.intrinsics = intrinsics;
  f.X_WC = X_WC;
  f.depth_m.resize(n);
  const float lo = static_cast<float>(intrinsics.min_range_m);
  const float hi = static_cast<float>(intrinsics.max_range_m);
  f.beyond_range.resize(n);
  std::size_t beyond = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const float d = static_cast<float>(depth_mm[i]) * 1e-3f;
    f.depth_m[i] = (d >= lo && d <= hi) ? d : 0.0f;
    f.beyond_range[i] = d > hi ? 1 : 0;
    beyond += f.beyond_range[i];
  }
  if (beyond == 0) f.beyond_range.clear();
  f.Validate();
  return f;
}

DepthFrame DepthFrame::FromMetres(const std::vector<float>& depth_m,
                                  const CameraIntrinsics& intrinsics, const Eigen::Isometry3d& X_WC,
                                  TimeNs stamp_ns) {
  intrinsics.Validate();
  const std::size_t n = static_cast<std::size_t>(intrinsics.width_px) * intrinsics.height_px;
  ARCNAV_THROW_UNLESS(depth_m.size() == n,
                      "depth image: " << depth_m.size() << " pixels, intrinsics say "
                                      << intrinsics.width_px << "x" << intrinsics.height_px);
  DepthFrame f;
  f.stamp_ns = stamp_ns;
  f.intrinsics = intrinsics;
  f.X_WC = X_WC;
  f.depth_m.resize(n);
  const float lo = static_cast<float>(intrinsics.min_range_m);
  const float hi = static_cast<float>(intrinsics.max_range_m);
  f.beyond_range.resize(n);
  std::size_t beyond = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const float d = depth_m[i];
    f.depth_m[i] = (std::isfinite(d) && d >= lo && d <= hi) ? d : 0.0f;
    f.beyond_range[i] = d > hi ? 1 : 0;  // +inf too: a return beyond any range
    beyond += f.beyond_range[i];
  }
  if (beyond == 0) f.beyond_range.clear();
  f.Validate();
  return f;
}

void DepthFrame::Validate() const {
  intrinsics.Validate();
  const std::size_t n = static_cast<std::size_t>(intrinsics.width_px) * intrinsics.height_px;
  ARCNAV_THROW_UNLESS(!depth_m.empty(), "depth frame at t=" << stamp_ns << " ns: empty image");
  ARCNAV_THROW_UNLESS(depth_m.size() == n,
                      "depth frame at t=" << stamp_ns << " ns: " << depth_m.size()
                                          << " pixels, intrinsics say " << intrinsics.width_px
                                          << "x" << intrinsics.height_px);
  ValidatePose(X_WC, "depth frame X_WC");
  const float lo = static_cast<float>(intrinsics.min_range_m) - 1e-6f;
  const float hi = static_cast<float>(intrinsics.max_range_m) + 1e-6f;
  // A pixel is good when 0 (no return) or within [lo, hi]; NaN fails both comparisons and
  // +-inf the range. Counted branch-free (the loop vectorises: every frame is validated at
  // each planner's boundary, ~10x cheaper than a test per pixel), then the first bad one named.
  const float* depth = depth_m.data();
  std::size_t bad = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const float d = depth[i];
    bad += !((d == 0.0f) | ((d >= lo) & (d <= hi)));
  }
  if (!beyond_range.empty()) {
    ARCNAV_THROW_UNLESS(beyond_range.size() == n,
                        "depth frame at t=" << stamp_ns << " ns: " << beyond_range.size()
                                            << " beyond-range flags for " << n << " pixels");
    // A flag is 0, or 1 on a pixel without a return: counted branch-free as the depths are.
    const std::uint8_t* flag = beyond_range.data();
    std::size_t bad_flags = 0;
    for (std::size_t i = 0; i < n; ++i) {
      bad_flags += !((flag[i] == 0) | ((flag[i] == 1) & (depth[i] == 0.0f)));
    }
    for (std::size_t i = 0; bad_flags > 0 && i < n; ++i) {
      ARCNAV_THROW_UNLESS(flag[i] == 0 || (flag[i] == 1 && depth[i] == 0.0f),
                          "depth frame: pixel " << i << " is flagged beyond range but has depth "
                                                << depth[i] << " m (flag " << int{flag[i]} << ")");
    }
  }
  if (bad == 0) return;
  for (std::size_t i = 0; i < n; ++i) {
    const float d = depth[i];
    ARCNAV_THROW_UNLESS(d == 0.0f || (d >= lo && d <= hi),
                        "depth frame: pixel " << i << " has depth " << d
                                              << " m outside [min_range_m, max_range_m]");
  }
}

int DepthFrame::CountValid() const {
  int n = 0;
  for (float d : depth_m) n += d > 0.0f ? 1 : 0;
  return n;
}

}  // namespace arcnav
