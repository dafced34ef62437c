#include "arcnav/perception/depth_frame.h"

#include <cmath>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "arcnav/common/check.h"

namespace arcnav {
namespace {

using ::testing::HasSubstr;

CameraIntrinsics Small() {
  CameraIntrinsics k;
  k.width_px = 4;
  k.height_px = 3;
  k.fx_px = k.fy_px = 2.0;
  k.cx_px = 2.0;
  k.cy_px = 1.5;
  return k;
}

TEST(DepthFrame, MillimetresAndMetresAgree) {
  std::vector<std::uint16_t> mm(12, 0);
  std::vector<float> m(12, 0.0f);
  mm[5] = 1234;
  m[5] = 1.234f;
  mm[6] = 65000;  // beyond range -> no return
  m[6] = std::numeric_limits<float>::quiet_NaN();
  const auto a = DepthFrame::FromMillimetres(mm, Small(), Eigen::Isometry3d::Identity(), 7);
  const auto b = DepthFrame::FromMetres(m, Small(), Eigen::Isometry3d::Identity(), 7);
  EXPECT_NEAR(a.Depth(1, 1), 1.234f, 1e-6);
  EXPECT_NEAR(b.Depth(1, 1), 1.234f, 1e-6);
  EXPECT_EQ(a.Depth(2, 1), 0.0f);
  EXPECT_EQ(b.Depth(2, 1), 0.0f);
  EXPECT_EQ(a.CountValid(), 1);
}

TEST(DepthFrame, RejectsBadInput) {
  const auto I = Eigen::Isometry3d::Identity();
  EXPECT_THROW(DepthFrame::FromMetres(std::vector<float>(11, 1.0f), Small(), I, 0), InputError);
  EXPECT_THROW(DepthFrame::FromMetres({}, Small(), I, 0), InputError);
  CameraIntrinsics bad = Small();
  bad.fx_px = 0.0;
  try {
    DepthFrame::FromMetres(std::vector<float>(12, 1.0f), bad, I, 0);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("camera.fx_px"));
  }
  Eigen::Isometry3d nan_pose = I;
  nan_pose.translation().x() = std::nan("");
  EXPECT_THROW(DepthFrame::FromMetres(std::vector<float>(12, 1.0f), Small(), nan_pose, 0),
               InputError);
  Eigen::Isometry3d sheared = I;
  sheared.linear()(0, 1) = 0.3;
  EXPECT_THROW(DepthFrame::FromMetres(std::vector<float>(12, 1.0f), Small(), sheared, 0),
               InputError);
}

}  // namespace
}  // namespace arcnav
