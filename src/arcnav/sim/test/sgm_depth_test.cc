// The high-fidelity stereo mode (sim/sgm_depth.h): the IR pair's projector pattern is the same
// on the surface in both views, cv::StereoSGBM on it gives the wall's depth with an error of
// the order of Intel's formula, invalid is 0, a foreground edge leaves its occlusion band on
// the left (the depth image is the left imager's), the output is seeded and deterministic, and
// its options are validated with the key's path.

#include "arcnav/sim/sgm_depth.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/scene/depth_camera.h"
#include "arcnav/scene/scene_registry.h"
#include "arcnav/sim/simulator.h"

namespace arcnav {
namespace {

// The body looking along +x from (0, 0, 1.5); the camera's default mounting (C at B's origin).
Eigen::Isometry3d BodyAt(double y = 0.0) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(0.0, y, 1.5);
  return X;
}

Box WallBox(double distance_m) {
  Box wall;
  wall.X_WO.translation() = Eigen::Vector3d(distance_m + 1.0, 0.0, 1.5);
  wall.half_extents_m = Eigen::Vector3d(1.0, 100.0, 100.0);
  return wall;
}

// A plain wall facing the camera at `distance_m`, filling the view; no ground.
Scene Wall(double distance_m) {
  Scene s;
  s.SetGroundPlane(false);
  s.AddBox(WallBox(distance_m));
  s.Commit();
  return s;
}

double Median(std::vector<double> x) {
  std::nth_element(x.begin(), x.begin() + x.size() / 2, x.end());
  return x[x.size() / 2];
}

TEST(SgmDepthModel, TheDotPatternIsTheSameOnTheSurfaceInBothViews) {
  // A wall at the depth of exactly 10 px of disparity, no noise, no texture: the right image
  // is the left one shifted by 10 px (up to the 8-bit rounding), so the pattern lies on the
  // surface, not on the imagers.
  SgmOptions o;
  o.noise_rms_grey = 0.0;
  const DepthCameraOptions camera;
  const double B = 0.095, d = 10.0;
  const double z = camera.intrinsics.fx_px * B / d;
  SgmDepthModel model(o, camera, B, 1);
  const IrStereoPair pair = model.RenderPair(Wall(z), BodyAt(), 0);
  ASSERT_EQ(pair.left.width_px, 424);
  ASSERT_EQ(pair.right.height_px, 240);
  long compared = 0, differ = 0;
  double left_sum = 0.0, left_sq = 0.0;
  for (int v = 0; v < 240; ++v) {
    for (int u = 20; u < 424; ++u) {
      const int a = pair.left.At(u, v), b = pair.right.At(u - 10, v);
      ++compared;
      differ += std::abs(a - b) > 1;
      left_sum += a;
      left_sq += a * a;
    }
  }
  EXPECT_EQ(differ, 0) << "of " << compared;
  // ... and there is a pattern to match: the dots' contrast.
  const double mean = left_sum / compared;
  const double sd = std::sqrt(left_sq / compared - mean * mean);
  EXPECT_GT(sd, 3.0) << "mean " << mean;
  // The dots fade as 1 / r²: at twice the range, a quarter of the contrast.
  const IrStereoPair far = model.RenderPair(Wall(2.0 * z), BodyAt(), 0);
  double far_sum = 0.0, far_sq = 0.0;
  for (int v = 0; v < 240; ++v) {
    for (int u = 20; u < 424; ++u) {
      far_sum += far.left.At(u, v);
      far_sq += far.left.At(u, v) * far.left.At(u, v);
    }
  }
  const double far_mean = far_sum / compared;
  const double far_sd = std::sqrt(far_sq / compared - far_mean * far_mean);
  EXPECT_NEAR(far_sd / sd, 0.25, 0.03);
}

TEST(SgmDepthModel, FlatWallAt2mMedianWithinCentimetresRmsOfTheOrderOfIntel) {
  const SgmOptions o;  // the defaults: the projector on a plain wall
  const DepthCameraOptions camera;
  const double B = 0.095, z0 = 2.0;
  SgmDepthModel model(o, camera, B, 3);
  const Scene wall = Wall(z0);
  std::vector<double> depths;
  double sum_sq = 0.0;
  long total = 0;
  for (int k = 0; k < 3; ++k) {
    const DepthFrame f = model.Sense(wall, BodyAt(0.37 * k), 0, k);
    // Away from the image border and the left strip (f·B / z = 10 px, plus half a block).
    for (int v = 10; v < 230; ++v) {
      for (int u = 30; u < 414; ++u) {
        ++total;
        const float z = f.Depth(u, v);
        if (z <= 0.0f) continue;
        depths.push_back(z);
        sum_sq += (z - z0) * (z - z0);
      }
    }
  }
  const double valid = static_cast<double>(depths.size()) / total;
  EXPECT_GT(valid, 0.9);
  EXPECT_NEAR(Median(depths), z0, 0.03);
  const double rms = std::sqrt(sum_sq / depths.size());
  const double intel = z0 * z0 * 0.08 / (camera.intrinsics.fx_px * B);  // 1.6 cm
  EXPECT_LT(rms, 4.0 * intel) << "rms " << rms << " Intel " << intel;
  EXPECT_GT(rms, 0.25 * intel) << "rms " << rms << " Intel " << intel;
}

TEST(SgmDepthModel, InvalidIsZeroInTheOutput) {
  // A forest frame with sky above the trees: the matcher leaves pixels unmatched, and those are
  // 0; every other value is a depth within the camera's range, finite.
  SceneOptions options;
  options.forest.density_per_m2 = 0.1;
  options.forest.branches.per_trunk = 2.0;
  const SceneInstance forest = MakeScene("forest", options, 1);
  const StartGoalPair& p = forest.pairs.front();
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  X_WB.translation() = p.start_W;
  const Eigen::Vector3d to_goal = p.goal_W - p.start_W;
  X_WB.linear() = Eigen::AngleAxisd(std::atan2(to_goal.y(), to_goal.x()), Eigen::Vector3d::UnitZ())
                      .toRotationMatrix();
  const DepthCameraOptions camera;
  SgmDepthModel model(SgmOptions{}, camera, 0.095, 5);
  const DepthFrame f = model.Sense(forest.scene, X_WB, 123, 0);
  EXPECT_EQ(f.stamp_ns, 123);
  EXPECT_TRUE(f.X_WC.isApprox(X_WB * DepthCamera(camera).X_BC()));
  EXPECT_NO_THROW(f.Validate());
  long zeros = 0, returns = 0;
  for (const float z : f.depth_m) {
    ASSERT_TRUE(std::isfinite(z));
    if (z == 0.0f) {
      ++zeros;
    } else {
      ++returns;
      ASSERT_GE(z, camera.intrinsics.min_range_m);
      ASSERT_LE(z, camera.intrinsics.max_range_m);
    }
  }
  EXPECT_GT(zeros, 1000);
  EXPECT_GT(returns, 20000);
}

TEST(SgmDepthModel, ForegroundEdgeLeavesAnOcclusionBandOnItsLeft) {
  // A box 1.5 m away before a wall at 4 m. The right imager sits to the right: left of the
  // box's left edge it sees the box where the left imager sees the wall, a band
  // f·B·(1/1.5 − 1/4) = 8.4 px wide that cannot be matched; right of the box's right edge both
  // see the wall.
  const double z_near = 1.5, z_far = 4.0;
  Scene scene;
  scene.SetGroundPlane(false);
  scene.AddBox(WallBox(z_far));
  Box box;
  box.X_WO.translation() = Eigen::Vector3d(z_near + 0.5, 0.0, 1.5);
  box.half_extents_m = Eigen::Vector3d(0.5, 0.4, 0.4);  // columns ≈ 155–269
  scene.AddBox(box);
  scene.Commit();
  const DepthCameraOptions camera;
  const double B = 0.095, fB = camera.intrinsics.fx_px * B;
  const DepthFrame ideal = DepthCamera(camera).Render(scene, BodyAt(), 0);
  SgmDepthModel model(SgmOptions{}, camera, B, 9);
  const double band_px = fB * (1.0 / z_near - 1.0 / z_far);
  const int width = static_cast<int>(band_px);
  // Per side of the box: pixels the ideal render puts on the wall within `width` of the box's
  // edge, and of them the unmatched ones and those matched at the wall's depth (the rest carry
  // the box's: the matcher's window fattens a foreground by about half a block).
  struct Side {
    long n = 0, invalid = 0, wall = 0;
    void Add(float z, double z_wall) {
      ++n;
      invalid += z == 0.0f;
      wall += z > 0.0f && std::abs(z - z_wall) < 0.3;
    }
    double invalid_share() const { return static_cast<double>(invalid) / n; }
    double wall_share() const { return static_cast<double>(wall) / n; }
  };
  Side left, right;
  for (int k = 0; k < 3; ++k) {
    const DepthFrame f = model.Sense(scene, BodyAt(), 0, k);
    for (int v = 80; v < 160; ++v) {
      // The box's columns in this row from the ideal render.
      int first = -1, last = -1;
      for (int u = 0; u < 424; ++u) {
        if (std::abs(ideal.Depth(u, v) - z_near) < 0.05) {
          if (first < 0) first = u;
          last = u;
        }
      }
      ASSERT_GT(first, 100);
      ASSERT_LT(last, 330);
      for (int u = first - width; u < first; ++u) left.Add(f.Depth(u, v), z_far);
      for (int u = last + 1; u <= last + width; ++u) right.Add(f.Depth(u, v), z_far);
    }
  }
  ASSERT_GT(left.n, 1000);
  // Left of the box: the band; nothing of it is reported at the wall's depth (what the right
  // imager cannot see is never matched to the background), a large part is invalid.
  EXPECT_LT(left.wall_share(), 0.05) << "band " << band_px << " px";
  EXPECT_GT(left.invalid_share(), 0.3);
  // Right of the box: no band; the wall is matched beyond the fattened edge.
  EXPECT_LT(right.invalid_share(), 0.05);
  EXPECT_GT(right.wall_share(), 0.4);
  EXPECT_GT(left.invalid_share(), right.invalid_share() + 0.25);
}

TEST(SgmDepthModel, SeededAndDeterministic) {
  const Scene wall = Wall(3.0);
  const DepthCameraOptions camera;
  const auto sense = [&](std::uint64_t seed, long long k) {
    SgmDepthModel model(SgmOptions{}, camera, 0.095, seed);
    return model.Sense(wall, BodyAt(), 0, k).depth_m;
  };
  const auto pair = [&](std::uint64_t seed, long long k) {
    SgmDepthModel model(SgmOptions{}, camera, 0.095, seed);
    return model.RenderPair(wall, BodyAt(), k).left.grey;
  };
  EXPECT_EQ(sense(4, 2), sense(4, 2));
  EXPECT_EQ(pair(4, 2), pair(4, 2));
  EXPECT_NE(pair(4, 2), pair(4, 3));  // the sensor noise is the frame's
  EXPECT_NE(pair(4, 2), pair(5, 2));  // and the trial's
}

TEST(SgmDepthModel, TheSimulatorSensesWithItWhenSelected) {
  // sensing.depth.model: sgm (odometry off): the simulator's first frame is the SGM mode's
  // frame of the true pose, the trial's sensing seed and frame index 0, bit for bit, and not
  // the fast model's.
  const Scene wall = Wall(3.0);
  SimulatorSetup setup;
  setup.scene = &wall;
  setup.start_W = Eigen::Vector3d(0, 0, 1.5);
  setup.goal_W = Eigen::Vector3d(2, 0, 1.5);
  setup.speed_mps = 2.0;
  setup.sensing.mode = SensingMode::kRealistic;
  setup.sensing.depth.model = DepthModelKind::kSgm;
  setup.sensing.odometry.enabled = false;
  setup.sensing_seed = 77;
  ASSERT_TRUE(setup.sensing.sgm_depth_model());
  ASSERT_FALSE(setup.sensing.fast_depth_model());
  Simulator sim(setup);
  ASSERT_TRUE(sim.FrameDue());
  const QuadrotorState truth = sim.state();
  const Eigen::Isometry3d X_WB = Eigen::Translation3d(truth.p_WB) * truth.q_WB;
  const DepthFrame f = sim.RenderFrame();
  SgmDepthModel model(setup.sensing.sgm, setup.camera, setup.sensing.depth.baseline_m, 77);
  const DepthFrame expected = model.Sense(wall, X_WB, 0, 0);
  ASSERT_EQ(f.depth_m.size(), expected.depth_m.size());
  EXPECT_EQ(f.depth_m, expected.depth_m);
  EXPECT_TRUE(f.X_WC.isApprox(expected.X_WC));
  DepthFrame fast = DepthCamera(setup.camera).Render(wall, X_WB, 0);
  StereoDepthModel(setup.sensing.depth, setup.sensing.thin_structure, 77).Apply(0, &fast);
  EXPECT_NE(f.depth_m, fast.depth_m);
}

TEST(SgmDepthModel, OptionsAreValidatedNamingTheKey) {
  const auto load = [](const std::string& text) {
    return LoadOptions<SensingOptions>(YAML::Load(text), "sensing");
  };
  EXPECT_EQ(load("depth: {model: sgm}").depth.model, DepthModelKind::kSgm);
  EXPECT_EQ(load("").depth.model, DepthModelKind::kFast);
  EXPECT_EQ(load("sgm: {matcher: {mode: hh}}").sgm.matcher.mode, SgbmMode::kHh);
  const auto fails = [&](const std::string& text, const std::string& key) {
    try {
      load(text);
      ADD_FAILURE() << text << " was accepted";
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), testing::HasSubstr(key)) << text;
    }
  };
  fails("depth: {model: census}", "sensing.depth.model");
  fails("sgm: {noise_rms_grey: .nan}", "sensing.sgm.noise_rms_grey");
  fails("sgm: {texture_contrast: 2}", "sensing.sgm.texture_contrast");
  fails("sgm: {supersample: 0}", "sensing.sgm.supersample");
  fails("sgm: {projector: {dot_sigma_px: 5}}", "sensing.sgm.projector.dot_sigma_px");
  fails("sgm: {projector: {power_grey_at_1m: .nan}}", "sensing.sgm.projector.power_grey_at_1m");
  fails("sgm: {projector: {dots: 5}}", "sensing.sgm.projector.dots");
  fails("sgm: {matcher: {block_size_px: 8}}", "sensing.sgm.matcher.block_size_px");
  fails("sgm: {matcher: {num_disparities: 100}}", "sensing.sgm.matcher.num_disparities");
  fails("sgm: {matcher: {p2_per_pixel: 4}}", "sensing.sgm.matcher.p2_per_pixel");
  fails("sgm: {matcher: {mode: fast}}", "sensing.sgm.matcher.mode");
  fails("sgm: {census: true}", "sensing.sgm.census");
  // The model's constructor checks what it is given directly, too.
  SgmOptions bad;
  bad.noise_rms_grey = std::nan("");
  EXPECT_THROW(SgmDepthModel(bad, DepthCameraOptions{}, 0.095, 1), InputError);
  EXPECT_THROW(SgmDepthModel(SgmOptions{}, DepthCameraOptions{}, std::nan(""), 1), InputError);
}

}  // namespace
}  // namespace arcnav
