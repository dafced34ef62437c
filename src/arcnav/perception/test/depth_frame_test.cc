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

// A reading beyond the range is no return, flagged beyond_range: the sensor saw a surface there
// (16UC1 above max_range_m; 32FC1 above it or +inf, REP 118's "too far"). Nothing else is
// flagged: no reading, one nearer than min_range_m, NaN, -inf (REP 118's "too near").
TEST(DepthFrame, FlagsReadingsBeyondTheRange) {
  std::vector<std::uint16_t> mm(12, 0);
  std::vector<float> m(12, 0.0f);
  mm[1] = 65000;
  m[1] = std::numeric_limits<float>::infinity();
  mm[2] = 10001;
  m[2] = 10.001f;
  mm[3] = 300;  // nearer than 0.4 m
  m[3] = 0.3f;
  m[4] = std::numeric_limits<float>::quiet_NaN();
  m[7] = -std::numeric_limits<float>::infinity();
  mm[5] = 1234;
  m[5] = 1.234f;
  const auto I = Eigen::Isometry3d::Identity();
  for (const DepthFrame& f :
       {DepthFrame::FromMillimetres(mm, Small(), I, 7), DepthFrame::FromMetres(m, Small(), I, 7)}) {
    ASSERT_EQ(f.beyond_range.size(), 12u);
    for (std::size_t i = 0; i < 12; ++i) {
      EXPECT_EQ(f.BeyondRange(i), i == 1 || i == 2) << i;
      if (i != 5) EXPECT_EQ(f.depth_m[i], 0.0f) << i;
    }
    EXPECT_EQ(f.CountValid(), 1);
  }
  // Nothing beyond the range: no flags at all.
  mm[1] = mm[2] = 0;
  EXPECT_TRUE(DepthFrame::FromMillimetres(mm, Small(), I, 7).beyond_range.empty());
}

TEST(DepthFrame, RejectsBadBeyondRangeFlags) {
  DepthFrame f = DepthFrame::FromMetres(std::vector<float>(12, 2.0f), Small(),
                                        Eigen::Isometry3d::Identity(), 3);
  f.beyond_range.assign(11, 0);
  EXPECT_THAT([&] { f.Validate(); }, ::testing::ThrowsMessage<InputError>(
                                         HasSubstr("11 beyond-range flags for 12 pixels")));
  f.beyond_range.assign(12, 0);
  f.beyond_range[4] = 1;  // a pixel with a return
  EXPECT_THAT([&] { f.Validate(); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("pixel 4 is flagged beyond range")));
  f.depth_m[4] = 0.0f;
  EXPECT_NO_THROW(f.Validate());
  f.beyond_range[4] = 2;
  EXPECT_THAT([&] { f.Validate(); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("pixel 4 is flagged beyond range")));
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
