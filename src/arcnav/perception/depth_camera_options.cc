#include "arcnav/perception/depth_camera_options.h"

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {

void DepthCameraOptions::Validate(const std::string& path) const {
  intrinsics.Validate(path + ".intrinsics");
  CheckPositive(path + ".rate_hz", rate_hz);
  CheckInRange(path + ".quantization_m", quantization_m, 0.0, 1.0);
  CheckFinite(path + ".far_returns_m", far_returns_m);
  ARCNAV_THROW_UNLESS(far_returns_m >= 0.0,
                      path << ".far_returns_m (" << far_returns_m << ") must be >= 0");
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

}  // namespace arcnav
