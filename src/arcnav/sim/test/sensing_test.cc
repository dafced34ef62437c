// The fast sensing models (sim/sensing.h) against the facts they model: Intel's RMS depth error
// formula, the disparity step, the occlusion band's width, dropout rates, thin-structure loss,
// flying pixels, seeded determinism, and the odometry error's statistics over many seeds.

#include "arcnav/sim/sensing.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <set>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/scene/depth_camera.h"
#include "arcnav/scene/scene_registry.h"
#include "arcnav/sim/sensing_hash.h"

namespace arcnav {
namespace {

// A frame of the default D455 intrinsics (424x240, fx 212.5) at constant depth.
DepthFrame PlanarFrame(float depth_m) {
  DepthFrame f;
  f.depth_m.assign(static_cast<std::size_t>(f.intrinsics.width_px) * f.intrinsics.height_px,
                   depth_m);
  return f;
}

// Only the named part of the depth model: no noise, steps, dropouts, flying pixels or
// occlusion unless a test turns them on.
StereoDepthOptions QuietDepth() {
  StereoDepthOptions o;
  o.subpixel_rms_px = 0.0;
  o.disparity_step_px = 0.0;
  o.occlusion = false;
  o.flying_pixel_probability = 0.0;
  o.dropout_probability = 0.0;
  o.dropout_probability_at_max_range = 0.0;
  return o;
}
ThinStructureOptions NoThin() {
  ThinStructureOptions t;
  t.enabled = false;
  return t;
}

double FB(const DepthFrame& f, const StereoDepthOptions& o) {
  return f.intrinsics.fx_px * o.baseline_m;
}

TEST(StereoDepthModel, RmsErrorFollowsIntelsFormulaAtEveryRange) {
  StereoDepthOptions o;  // the defaults: s = 0.08 px, 1/32 px steps, dropouts
  o.occlusion = false;   // a plane filling the view: only the left strip would be invalid
  o.flying_pixel_probability = 0.0;
  StereoDepthModel model(o, NoThin(), 7);
  for (const double z : {1.0, 2.0, 4.0, 6.0, 8.0}) {
    double sum_sq = 0.0;
    long valid = 0, total = 0;
    for (int k = 0; k < 4; ++k) {
      DepthFrame f = PlanarFrame(static_cast<float>(z));
      model.Apply(k, &f);
      for (float d : f.depth_m) {
        ++total;
        if (d == 0.0f) continue;
        ++valid;
        sum_sq += (d - z) * (d - z);
      }
    }
    const double rms = std::sqrt(sum_sq / valid);
    const double fb = FB(PlanarFrame(1), o);
    // Intel: z² s / (f B); the 1/32 px step adds its own variance step²/12 in disparity.
    const double s_eff = std::sqrt(o.subpixel_rms_px * o.subpixel_rms_px +
                                   o.disparity_step_px * o.disparity_step_px / 12.0);
    const double expected = z * z * s_eff / fb;
    EXPECT_NEAR(rms, expected, 0.05 * expected) << "z = " << z;
    const double p_drop = o.dropout_probability +
                          (o.dropout_probability_at_max_range - o.dropout_probability) * z / 10.0;
    EXPECT_NEAR(1.0 - static_cast<double>(valid) / total, p_drop, 0.004) << "z = " << z;
  }
}

TEST(StereoDepthModel, DisparitiesComeInThirtySecondsOfAPixel) {
  StereoDepthOptions o = QuietDepth();
  o.subpixel_rms_px = 0.08;
  o.disparity_step_px = 1.0 / 32.0;
  StereoDepthModel model(o, NoThin(), 3);
  DepthFrame f = PlanarFrame(3.7f);
  model.Apply(0, &f);
  const double fb = FB(f, o);
  std::set<long> steps;
  for (float z : f.depth_m) {
    ASSERT_GT(z, 0.0f);
    const double d_steps = fb / z * 32.0;
    EXPECT_NEAR(d_steps, std::round(d_steps), 2e-3);
    steps.insert(std::lround(d_steps));
  }
  // σ = 0.08 px = 2.6 steps: the ±3σ range holds about 16 distinct steps.
  EXPECT_GE(steps.size(), 12u);
  EXPECT_LE(steps.size(), 40u);
}

// Background at z_far, a foreground block over columns [u0, u1] (all rows) at z_near.
DepthFrame StepFrame(float z_near, float z_far, int u0, int u1) {
  DepthFrame f = PlanarFrame(z_far);
  const int w = f.intrinsics.width_px;
  for (int v = 0; v < f.intrinsics.height_px; ++v) {
    for (int u = u0; u <= u1; ++u) f.depth_m[static_cast<std::size_t>(v) * w + u] = z_near;
  }
  return f;
}

TEST(StereoDepthModel, OcclusionBandWidthFollowsTheDisparityJump) {
  StereoDepthOptions o = QuietDepth();
  o.occlusion = true;
  StereoDepthModel model(o, NoThin(), 1);
  for (const auto& [z_near, z_far] : std::vector<std::pair<float, float>>{
           {1.0f, 2.0f}, {1.5f, 6.0f}, {2.0f, 9.0f}, {3.0f, 4.0f}, {0.8f, 8.0f}}) {
    const int u0 = 200, u1 = 260;
    DepthFrame f = StepFrame(z_near, z_far, u0, u1);
    model.Apply(0, &f);
    const double fb = FB(f, o);
    const double jump_px = fb * (1.0 / z_near - 1.0 / z_far);
    const int w = f.intrinsics.width_px;
    for (int v = 0; v < f.intrinsics.height_px; v += 37) {
      const float* row = f.depth_m.data() + static_cast<std::size_t>(v) * w;
      int band = 0;
      for (int u = u0 - 1; u >= 0 && row[u] == 0.0f; --u) ++band;
      EXPECT_NEAR(band, jump_px, 1.0) << z_near << " m before " << z_far << " m";
      // The foreground, its right side and the background beyond the band are valid (apart
      // from the left strip, whose match falls left of the right image: u < f B / z).
      for (int u = u0; u < w; ++u) EXPECT_GT(row[u], 0.0f) << "u = " << u;
      const int strip = static_cast<int>(std::ceil(fb / z_far));
      for (int u = strip + 1; u < u0 - band; ++u) EXPECT_GT(row[u], 0.0f) << "u = " << u;
      for (int u = 0; u < static_cast<int>(fb / z_far); ++u) EXPECT_EQ(row[u], 0.0f) << u;
    }
  }
}

TEST(StereoDepthModel, DropoutRateGrowsWithRangeAsConfigured) {
  StereoDepthOptions o = QuietDepth();
  o.dropout_probability = 0.02;
  o.dropout_probability_at_max_range = 0.12;
  StereoDepthModel model(o, NoThin(), 5);
  for (const float z : {1.0f, 5.0f, 9.0f}) {
    long dropped = 0, total = 0;
    for (int k = 0; k < 3; ++k) {
      DepthFrame f = PlanarFrame(z);
      model.Apply(k, &f);
      for (float d : f.depth_m) dropped += d == 0.0f, ++total;
    }
    const double p = 0.02 + 0.10 * z / 10.0;
    const double sd = std::sqrt(p * (1 - p) / total);
    EXPECT_NEAR(static_cast<double>(dropped) / total, p, 5 * sd) << "z = " << z;
  }
}

TEST(StereoDepthModel, NothingOutsideTheRangeOrTheSearchRange) {
  StereoDepthOptions o = QuietDepth();
  o.subpixel_rms_px = 0.3;  // noise pushes pixels across the limits
  StereoDepthModel model(o, NoThin(), 2);
  for (const float z : {0.402f, 9.9f}) {
    DepthFrame f = PlanarFrame(z);
    model.Apply(0, &f);
    int zeros = 0;
    for (float d : f.depth_m) {
      zeros += d == 0.0f;
      if (d != 0.0f) {
        EXPECT_GE(d, f.intrinsics.min_range_m);
        EXPECT_LE(d, f.intrinsics.max_range_m);
      }
    }
    EXPECT_GT(zeros, 1000) << "some noisy pixels cross the limit at " << z << " m";
  }
  // The search range: 126 px at f B = 20.19 px·m is 0.16 m; with a 60 px search, 0.34 m.
  o.max_disparity_px = 30.0;  // nearer than 0.67 m: no match
  StereoDepthModel short_search(o, NoThin(), 2);
  DepthFrame f = PlanarFrame(0.6f);
  short_search.Apply(0, &f);
  for (float d : f.depth_m) ASSERT_EQ(d, 0.0f);
  f = PlanarFrame(0.8f);
  short_search.Apply(0, &f);
  EXPECT_GT(f.CountValid(), 0.9 * f.depth_m.size());
}

TEST(StereoDepthModel, ThinStructureNarrowerThanTheWindowIsLost) {
  StereoDepthOptions quiet = QuietDepth();
  quiet.enabled = false;  // the thin-structure part alone
  for (const int window : {2, 3, 5}) {
    ThinStructureOptions thin;
    thin.min_width_px = window;
    StereoDepthModel model(quiet, thin, 1);
    for (int width = 1; width <= 6; ++width) {
      // A vertical bar (lost in the row direction) and a horizontal one (columns).
      for (const bool vertical : {true, false}) {
        DepthFrame f = PlanarFrame(6.0f);
        const int w = f.intrinsics.width_px;
        const auto at = [&](int u, int v) -> float& {
          return f.depth_m[static_cast<std::size_t>(v) * w + u];
        };
        for (int a = 0; a < width; ++a) {
          for (int b = 40; b < 200; ++b) {
            (vertical ? at(150 + a, b) : at(b + 100, 100 + a)) = 2.0f;
          }
        }
        model.Apply(0, &f);
        const float centre = vertical ? at(150 + width / 2, 120) : at(200, 100 + width / 2);
        if (width < window) {
          EXPECT_NEAR(centre, 6.0f, 1e-3) << "width " << width << " window " << window;
        } else {
          EXPECT_NEAR(centre, 2.0f, 1e-3) << "width " << width << " window " << window;
        }
      }
    }
  }
  // Replaced by invalid instead of the background, and a 4 px bar at a 3 px window survives
  // the whole model with noise.
  ThinStructureOptions thin;
  thin.replacement = ThinReplacement::kInvalid;
  StereoDepthModel model(QuietDepth(), thin, 1);
  DepthFrame f = PlanarFrame(6.0f);
  const int w = f.intrinsics.width_px;
  for (int v = 20; v < 220; ++v) {
    f.depth_m[static_cast<std::size_t>(v) * w + 100] = 1.5f;
    f.depth_m[static_cast<std::size_t>(v) * w + 101] = 1.5f;
  }
  model.Apply(0, &f);
  for (int v = 20; v < 220; ++v) {
    EXPECT_EQ(f.depth_m[static_cast<std::size_t>(v) * w + 100], 0.0f);
    EXPECT_EQ(f.depth_m[static_cast<std::size_t>(v) * w + 101], 0.0f);
  }
}

TEST(StereoDepthModel, ThinStructureKeepsTheGroundAndWideObjects) {
  // A ground-like ramp (depth growing up the image) with a wide block: the opening keeps both.
  StereoDepthOptions quiet = QuietDepth();
  quiet.enabled = false;
  StereoDepthModel model(quiet, ThinStructureOptions{}, 1);
  DepthFrame f = PlanarFrame(1.0f);
  const CameraIntrinsics& k = f.intrinsics;
  for (int v = 0; v < k.height_px; ++v) {
    for (int u = 0; u < k.width_px; ++u) {
      float z = v > k.cy_px + 2 ? static_cast<float>(1.5 * k.fy_px / (v - k.cy_px)) : 0.0f;
      if (z > 10.0f) z = 0.0f;
      if (u >= 100 && u < 110 && v >= 60 && v < 200) z = 3.0f;
      f.depth_m[static_cast<std::size_t>(v) * k.width_px + u] = z;
    }
  }
  const std::vector<float> before = f.depth_m;
  model.Apply(0, &f);
  for (std::size_t i = 0; i < before.size(); ++i) {
    ASSERT_NEAR(f.depth_m[i], before[i], 1e-4 * before[i]) << "pixel " << i;
  }
}

TEST(StereoDepthModel, FlyingPixelsLieBetweenForegroundAndBackground) {
  StereoDepthOptions o = QuietDepth();
  o.flying_pixel_probability = 0.4;
  StereoDepthModel model(o, NoThin(), 9);
  const int u0 = 100, u1 = 300;
  DepthFrame f = StepFrame(2.0f, 8.0f, u0, u1);
  model.Apply(0, &f);
  const int w = f.intrinsics.width_px;
  int edge_pixels = 0, flying = 0;
  for (int v = 0; v < f.intrinsics.height_px; ++v) {
    for (const int u : {u0 - 1, u0, u1, u1 + 1}) {
      const float z = f.depth_m[static_cast<std::size_t>(v) * w + u];
      ++edge_pixels;
      if (std::abs(z - 2.0f) > 1e-3f && std::abs(z - 8.0f) > 1e-3f) {
        ++flying;
        EXPECT_GT(z, 2.0f);
        EXPECT_LT(z, 8.0f);
      }
    }
  }
  EXPECT_NEAR(static_cast<double>(flying) / edge_pixels, 0.4, 0.06);
  // Away from the edges nothing moves.
  for (int v = 0; v < f.intrinsics.height_px; ++v) {
    EXPECT_FLOAT_EQ(f.depth_m[static_cast<std::size_t>(v) * w + 200], 2.0f);
    EXPECT_FLOAT_EQ(f.depth_m[static_cast<std::size_t>(v) * w + 50], 8.0f);
  }
}

// A vertical pole (a capsule of `diameter_m`) `range_m` ahead of the camera, a wall 3 m behind
// it: the share of the pole's pixels (ideal depth on the pole) the full default model reports
// within 10 % of the pole's depth, and the share it reports at the wall's depth.
std::pair<double, double> PoleSurvival(double diameter_m, double range_m, std::uint64_t seed) {
  Scene scene;
  scene.SetGroundPlane(false);
  Box wall;
  wall.X_WO.translation() = Eigen::Vector3d(range_m + 4.0, 0.0, 1.5);
  wall.half_extents_m = Eigen::Vector3d(1.0, 100.0, 100.0);
  scene.AddBox(wall);
  Capsule pole;
  pole.a_W = Eigen::Vector3d(range_m, 0.2 * range_m, -5.0);
  pole.b_W = Eigen::Vector3d(range_m, 0.2 * range_m, 8.0);
  pole.radius_m = 0.5 * diameter_m;
  scene.AddCapsule(pole);
  scene.Commit();
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  X_WB.translation() = Eigen::Vector3d(0.0, 0.0, 1.5);
  const DepthFrame ideal = DepthCamera().Render(scene, X_WB, 0);
  DepthFrame sensed = ideal;
  StereoDepthModel(StereoDepthOptions{}, ThinStructureOptions{}, seed).Apply(0, &sensed);
  long on = 0, kept = 0, background = 0;
  for (std::size_t i = 0; i < ideal.depth_m.size(); ++i) {
    if (!(ideal.depth_m[i] > 0.0f && ideal.depth_m[i] < range_m + 0.5)) continue;
    ++on;
    const float z = sensed.depth_m[i];
    kept += z > 0.0f && std::abs(z - ideal.depth_m[i]) < 0.1 * range_m;
    background += z > range_m + 2.0;
  }
  EXPECT_GT(on, 50) << diameter_m << " m at " << range_m << " m";
  return {static_cast<double>(kept) / on, static_cast<double>(background) / on};
}

TEST(StereoDepthModel, AThinPoleBeyondTheWindowsRangeDisappears) {
  // 3 cm: 6.4 px wide at 1 m, 3.2 px at 2 m, 1.6 px at 4 m, 1.06 px at 6 m; the default
  // window is 3 px. Near, the pole is reported (less its dropouts and flying pixels at its edges);
  // beyond the window's range it is the wall behind it, as a matcher reports it.
  for (const double range : {1.0, 2.0}) {
    const auto [kept, background] = PoleSurvival(0.03, range, 5);
    EXPECT_GT(kept, 0.6) << range;
    EXPECT_LT(background, 0.1) << range;
  }
  for (const double range : {4.0, 6.0}) {
    const auto [kept, background] = PoleSurvival(0.03, range, 5);
    EXPECT_EQ(kept, 0.0) << range;
    EXPECT_GT(background, 0.9) << range;
  }
  // A 10 cm pole is 5.3 px at 4 m: kept.
  EXPECT_GT(PoleSurvival(0.10, 4.0, 5).first, 0.6);
}

TEST(StereoDepthModel, InvalidPixelsConcentrateAtDepthEdges) {
  // Forest frames (ρ = 0.1) along the first pair: the invalid share of the pixels with an
  // ideal return, within 2 px of a depth edge (a 4-neighbour more than 0.5 m away) and
  // elsewhere, right of the image's left strip (whose match would fall left of the right
  // image: up to f·B / 0.85 m ≈ 24 px for the ground below the camera). Occlusion bands and
  // flying pixels sit at the edges, dropouts everywhere.
  SceneOptions options;
  options.forest.density_per_m2 = 0.1;
  const SceneInstance forest = MakeScene("forest", options, 4);
  const StartGoalPair& p = forest.pairs.front();
  const Eigen::Vector3d dir = (p.goal_W - p.start_W).normalized();
  const DepthCamera camera;
  StereoDepthModel model(StereoDepthOptions{}, ThinStructureOptions{}, 8);
  long edge = 0, edge_invalid = 0, flat = 0, flat_invalid = 0;
  for (int k = 0; k < 12; ++k) {
    Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
    X_WB.translation() = p.start_W + 4.0 * k * dir;
    X_WB.linear() = Eigen::AngleAxisd(std::atan2(dir.y(), dir.x()), Eigen::Vector3d::UnitZ())
                        .toRotationMatrix();
    if (forest.scene.DistanceToSurface(X_WB.translation()) < 0.5) continue;
    const DepthFrame ideal = camera.Render(forest.scene, X_WB, 0);
    DepthFrame sensed = ideal;
    model.Apply(k, &sensed);
    const CameraIntrinsics& in = ideal.intrinsics;
    std::vector<std::uint8_t> near(ideal.depth_m.size(), 0);
    for (int v = 0; v < in.height_px; ++v) {
      for (int u = 0; u < in.width_px; ++u) {
        const float z = ideal.Depth(u, v);
        const bool jump = (u + 1 < in.width_px && std::abs(ideal.Depth(u + 1, v) - z) > 0.5f) ||
                          (v + 1 < in.height_px && std::abs(ideal.Depth(u, v + 1) - z) > 0.5f);
        if (!jump) continue;
        for (int dv = -2; dv <= 2; ++dv) {
          for (int du = -2; du <= 2; ++du) {
            const int uu = u + du, vv = v + dv;
            if (uu >= 0 && uu < in.width_px && vv >= 0 && vv < in.height_px) {
              near[static_cast<std::size_t>(vv) * in.width_px + uu] = 1;
            }
          }
        }
      }
    }
    for (std::size_t i = 0; i < ideal.depth_m.size(); ++i) {
      if (ideal.depth_m[i] <= 0.0f || static_cast<int>(i % in.width_px) < 24) continue;
      const bool invalid = sensed.depth_m[i] == 0.0f;
      if (near[i]) {
        ++edge, edge_invalid += invalid;
      } else {
        ++flat, flat_invalid += invalid;
      }
    }
  }
  ASSERT_GT(edge, 5000);
  ASSERT_GT(flat, 100000);
  const double at_edges = static_cast<double>(edge_invalid) / edge;
  const double elsewhere = static_cast<double>(flat_invalid) / flat;
  EXPECT_GT(at_edges, 3.0 * elsewhere) << at_edges << " vs " << elsewhere;  // measured 3.9x
  EXPECT_LT(elsewhere, 0.08);  // dropouts (1–5 %) and the image's left strip
}

TEST(StereoDepthModel, SeededAndDeterministicPerFrame) {
  const StereoDepthOptions o;
  const ThinStructureOptions t;
  const auto sensed = [&](std::uint64_t seed, long long index) {
    StereoDepthModel model(o, t, seed);
    DepthFrame f = StepFrame(1.7f, 5.0f, 150, 190);
    model.Apply(index, &f);
    return f.depth_m;
  };
  EXPECT_EQ(sensed(11, 3), sensed(11, 3));
  EXPECT_NE(sensed(11, 3), sensed(11, 4));
  EXPECT_NE(sensed(11, 3), sensed(12, 3));
  // A frame does not depend on the frames before it.
  StereoDepthModel model(o, t, 11);
  DepthFrame a = StepFrame(1.7f, 5.0f, 150, 190);
  model.Apply(0, &a);
  DepthFrame b = StepFrame(1.7f, 5.0f, 150, 190);
  model.Apply(3, &b);
  EXPECT_EQ(b.depth_m, sensed(11, 3));
}

// A straightforward, pixel-by-pixel statement of the fast model (the optimised passes stream
// rows, fuse loops and vectorise; this is what they compute), with the model's own hash keys.
// What the model reports: the depth and the beyond-range flags that survive (1 = flagged).
struct ReferenceFrame {
  std::vector<float> z;
  std::vector<std::uint8_t> beyond;
};

ReferenceFrame ReferenceStereoModel(const StereoDepthOptions& o, const ThinStructureOptions& t,
                                    std::uint64_t trial_seed, long long frame_index,
                                    const DepthFrame& frame) {
  using sensing_hash::Hash32;
  using sensing_hash::SplitMix64;
  const CameraIntrinsics& k = frame.intrinsics;
  const int W = k.width_px, H = k.height_px;
  const auto at = [W](int u, int v) { return static_cast<std::size_t>(v) * W + u; };
  const float fB = static_cast<float>(k.fx_px * o.baseline_m);
  const float min_z = static_cast<float>(k.min_range_m), max_z = static_cast<float>(k.max_range_m);
  std::vector<float> d(frame.depth_m.size()), invalid(d.size(), 0.0f), z(d.size());
  const std::uint64_t seed = SplitMix64(trial_seed ^ 0xD3E97F1A2B3C4D5EULL);
  // A flag survives where its pixel is valid, reports no return and passes a dropout draw of
  // its own (at the far range's probability when depth is enabled).
  const auto with_flags = [&]() {
    ReferenceFrame out{z, std::vector<std::uint8_t>(z.size(), 0)};
    const std::uint64_t key =
        SplitMix64(seed ^ 0xBE70ADULL ^ SplitMix64(static_cast<std::uint64_t>(frame_index)));
    const double p_drop = o.enabled ? o.dropout_probability_at_max_range : 0.0;
    for (std::size_t i = 0; i < z.size(); ++i) {
      const bool dropped = sensing_hash::UnitUniform(SplitMix64(key ^ i)) < p_drop;
      out.beyond[i] = frame.BeyondRange(i) && invalid[i] == 0.0f && z[i] == 0.0f && !dropped;
    }
    return out;
  };
  for (std::size_t i = 0; i < d.size(); ++i) {
    // A pixel flagged beyond the range is matched as a surface at 1.5 × the range.
    const float zi =
        frame.BeyondRange(i) ? static_cast<float>(1.5 * k.max_range_m) : frame.depth_m[i];
    d[i] = zi > 0.0f ? fB / zi : 0.0f;
  }
  // Occlusion: u − d right of the least u' − d' of the pixels to the right, or below 0.
  if (o.enabled && o.occlusion) {
    for (int v = 0; v < H; ++v) {
      for (int u = 0; u < W; ++u) {
        float m = std::numeric_limits<float>::infinity();
        for (int u2 = u + 1; u2 < W; ++u2) m = std::min(m, static_cast<float>(u2) - d[at(u2, v)]);
        const float x = static_cast<float>(u) - d[at(u, v)];
        invalid[at(u, v)] = d[at(u, v)] > 0.0f && (x > m || x < 0.0f) ? 1.0f : 0.0f;
      }
    }
  }
  // Thin structure: the opening along rows, then along columns (clamped at the borders):
  // out[i] = max_{j<w} min_{l<w} a[clamp(i − j + l)] with the erosion's index clamped first.
  if (t.enabled && t.min_width_px > 1) {
    const int w = t.min_width_px;
    const auto open = [w](const std::vector<float>& a) {
      const int n = static_cast<int>(a.size());
      std::vector<float> e(n), out(n);
      for (int i = 0; i < n; ++i) {
        e[i] = a[i];
        for (int l = 1; l < w; ++l) e[i] = std::min(e[i], a[std::min(i + l, n - 1)]);
      }
      for (int i = 0; i < n; ++i) {
        out[i] = e[i];
        for (int j = 1; j < w; ++j) out[i] = std::max(out[i], e[std::max(i - j, 0)]);
      }
      return out;
    };
    std::vector<float> rows(d.size()), opened(d.size());
    for (int v = 0; v < H; ++v) {
      const std::vector<float> r = open(std::vector<float>(&d[at(0, v)], &d[at(0, v)] + W));
      std::copy(r.begin(), r.end(), &rows[at(0, v)]);
    }
    for (int u = 0; u < W; ++u) {
      std::vector<float> c(H);
      for (int v = 0; v < H; ++v) c[v] = rows[at(u, v)];
      const std::vector<float> oc = open(c);
      for (int v = 0; v < H; ++v) opened[at(u, v)] = oc[v];
    }
    for (std::size_t i = 0; i < d.size(); ++i) {
      const float lost = d[i] - opened[i] > 0.25f ? 1.0f : 0.0f;
      if (t.replacement == ThinReplacement::kInvalid) invalid[i] = std::max(invalid[i], lost);
      d[i] += lost * (opened[i] - d[i]);
    }
  }
  if (!o.enabled) {
    for (std::size_t i = 0; i < d.size(); ++i) {
      const float zi = fB / (d[i] > 0.0f ? d[i] : 1.0f);
      z[i] = invalid[i] == 0.0f && d[i] > 0.0f && zi >= min_z && zi <= max_z ? zi : 0.0f;
    }
    return with_flags();
  }
  const std::uint64_t key = SplitMix64(seed ^ SplitMix64(static_cast<std::uint64_t>(frame_index)));
  const auto key_noise = static_cast<std::uint32_t>(key);
  const auto key_dropout = static_cast<std::uint32_t>(SplitMix64(key));
  const auto key_flying = static_cast<std::uint32_t>(key >> 32);
  const auto threshold =
      static_cast<std::uint32_t>(std::min(o.flying_pixel_probability, 1.0) * 4294967295.0);
  const float step = static_cast<float>(o.disparity_step_px);
  const float inv_step = step > 0.0f ? 1.0f / step : 0.0f;
  const float p0 = static_cast<float>(o.dropout_probability);
  const float dp_per_m = static_cast<float>(
      (o.dropout_probability_at_max_range - o.dropout_probability) / k.max_range_m);
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const std::size_t i = at(u, v);
      const auto ui = static_cast<std::uint32_t>(i);
      float di = d[i];
      // Flying pixels: the 4-neighbour (left, right, up, down; outside the image: itself) of
      // the largest disparity difference, if beyond the jump, mixed in with the probability.
      if (o.flying_pixel_probability > 0.0) {
        float best = 0.0f, other = di;
        const int nu[4] = {std::max(u - 1, 0), std::min(u + 1, W - 1), u, u};
        const int nv[4] = {v, v, std::max(v - 1, 0), std::min(v + 1, H - 1)};
        for (int q = 0; q < 4; ++q) {
          const float dj = d[at(nu[q], nv[q])];
          if (dj > 0.0f && std::abs(dj - di) > best) best = std::abs(dj - di), other = dj;
        }
        if (di <= 0.0f) best = 0.0f;
        const std::uint32_t h = Hash32(ui ^ key_flying);
        const float mix = static_cast<float>(static_cast<int>(h >> 8)) * 0x1.0p-24f;
        if (best > static_cast<float>(o.edge_jump_px) && Hash32(h) <= threshold) {
          di = di + mix * (other - di);
        }
      }
      // Noise (an Irwin–Hall sum of the hash's four bytes), the step, the search range, the
      // camera's range and the dropouts.
      const std::uint32_t h = Hash32(ui ^ key_noise), g = Hash32(ui ^ key_dropout);
      const bool had_return = di > 0.0f;
      const std::uint32_t sum = (h & 0xFFu) + ((h >> 8) & 0xFFu) + ((h >> 16) & 0xFFu) + (h >> 24);
      di += static_cast<float>(o.subpixel_rms_px) *
            ((static_cast<float>(static_cast<int>(sum)) - 510.0f) * 0.0067658f);
      if (step > 0.0f) di = static_cast<float>(static_cast<int>(di * inv_step + 0.5f)) * step;
      const float zi = fB / (di > 0.0f ? di : 1.0f);
      const float u01 = static_cast<float>(static_cast<int>(g >> 8)) * 0x1.0p-24f;
      const bool ok = invalid[i] == 0.0f && had_return && di > 0.0f &&
                      di <= static_cast<float>(o.max_disparity_px) && zi >= min_z && zi <= max_z &&
                      u01 >= p0 + dp_per_m * zi;
      z[i] = ok ? zi : 0.0f;
    }
  }
  return with_flags();
}

TEST(StereoDepthModel, EqualsAStraightforwardReferenceBitForBit) {
  // Forest frames with branches (every effect occurs), the defaults and variations of them,
  // through every compiled variant the CPU has: the model is exactly the reference above.
  SceneOptions options;
  options.forest.density_per_m2 = 0.1;
  options.forest.branches.per_trunk = 2.0;
  const SceneInstance forest = MakeScene("forest", options, 3);
  const StartGoalPair& p = forest.pairs.front();
  const Eigen::Vector3d dir = (p.goal_W - p.start_W).normalized();
  const DepthCamera camera;
  std::vector<std::pair<StereoDepthOptions, ThinStructureOptions>> variants(7);
  variants[1].second.replacement = ThinReplacement::kInvalid;
  variants[1].second.min_width_px = 4;
  variants[2].first.disparity_step_px = 0.0;
  variants[2].first.occlusion = false;
  variants[2].second.enabled = false;
  variants[3].first.enabled = false;  // thin structure alone
  variants[4].first.flying_pixel_probability = 1.0;
  variants[4].first.edge_jump_px = 0.2;
  variants[5].second.min_width_px = 3;  // the fixed widths' fused loops (2-6) and
  variants[6].second.min_width_px = 8;  // the runtime width's
  int compared = 0;
  int isas = 0;
  for (const auto isa : {StereoDepthModel::Isa::kDefault, StereoDepthModel::Isa::kAvx2,
                         StereoDepthModel::Isa::kAvx512}) {
    isas += StereoDepthModel::Supports(isa);
  }
  for (std::size_t vi = 0; vi < variants.size(); ++vi) {
    const auto& [o, t] = variants[vi];
    for (int k = 0, frames = 0; k < 12 && frames < 3; ++k) {
      Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
      X_WB.translation() = p.start_W + (3.0 + 5.0 * k) * dir;
      X_WB.linear() = Eigen::AngleAxisd(std::atan2(dir.y(), dir.x()), Eigen::Vector3d::UnitZ())
                          .toRotationMatrix();
      if (forest.scene.DistanceToSurface(X_WB.translation()) < 0.5) continue;
      const DepthFrame ideal = camera.Render(forest.scene, X_WB, 0);
      ++frames;
      const ReferenceFrame reference = ReferenceStereoModel(o, t, 17, k, ideal);
      const std::vector<float>& expected = reference.z;
      for (const auto isa : {StereoDepthModel::Isa::kDefault, StereoDepthModel::Isa::kAvx2,
                             StereoDepthModel::Isa::kAvx512}) {
        if (!StereoDepthModel::Supports(isa)) continue;
        StereoDepthModel model(o, t, 17);
        DepthFrame f = ideal;
        model.ApplyWith(isa, k, &f);
        ASSERT_EQ(f.depth_m.size(), expected.size());
        long differ = 0;
        for (std::size_t i = 0; i < expected.size(); ++i) {
          differ += std::memcmp(&f.depth_m[i], &expected[i], sizeof(float)) != 0;
        }
        EXPECT_EQ(differ, 0) << "variant " << vi << " frame " << k;
        // Beyond-range flags survive only where the input had one and no return is reported,
        // and exactly where the reference keeps them.
        long flagged_in = 0, flagged_out = 0, flags_differ = 0;
        for (std::size_t i = 0; i < expected.size(); ++i) {
          flagged_in += ideal.BeyondRange(i);
          flagged_out += f.BeyondRange(i);
          flags_differ += f.BeyondRange(i) != (reference.beyond[i] != 0);
          if (f.BeyondRange(i)) {
            ASSERT_TRUE(ideal.BeyondRange(i)) << i;
            ASSERT_EQ(f.depth_m[i], 0.0f) << i;
          }
        }
        EXPECT_EQ(flags_differ, 0) << "variant " << vi << " frame " << k;
        EXPECT_GT(flagged_in, 1000) << "the forest beyond the range";
        EXPECT_GT(flagged_out, 0.6 * flagged_in);  // most: dropouts, bands and mixes take some
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 7 * 3 * isas);
}

TEST(StereoDepthModel, VectorVariantsGiveTheSameBitsAsTheDefault) {
  // The model's passes are compiled three times (baseline x86-64, AVX2 and AVX-512, dispatched
  // once per process): each vector variant the CPU has, called explicitly, on forest frames
  // with branches (edges, thin structure, occlusion, flying pixels, every part at its defaults,
  // with thin structure made invalid, and with a width that takes the runtime-width loops),
  // must agree with the default bit for bit, depth and surviving beyond-range flags.
  using Isa = StereoDepthModel::Isa;
  if (!StereoDepthModel::Supports(Isa::kAvx2)) GTEST_SKIP() << "this CPU has no AVX2";
  SceneOptions options;
  options.forest.density_per_m2 = 0.1;
  options.forest.branches.per_trunk = 2.0;
  const SceneInstance forest = MakeScene("forest", options, 2);
  const StartGoalPair& p = forest.pairs.front();
  const Eigen::Vector3d dir = (p.goal_W - p.start_W).normalized();
  const DepthCamera camera;
  ThinStructureOptions invalid_thin, wide_thin;
  invalid_thin.replacement = ThinReplacement::kInvalid;
  wide_thin.min_width_px = 9;  // beyond the fixed widths (2-6): the runtime-width loops
  int frames = 0;
  long long flagged = 0;
  for (const ThinStructureOptions& thin : {ThinStructureOptions{}, invalid_thin, wide_thin}) {
    for (const Isa isa : {Isa::kAvx2, Isa::kAvx512}) {
      if (!StereoDepthModel::Supports(isa)) continue;
      StereoDepthModel a(StereoDepthOptions{}, thin, 21), b(StereoDepthOptions{}, thin, 21);
      for (int k = 0; k < 8; ++k) {
        Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
        X_WB.translation() = p.start_W + 5.0 * k * dir;
        X_WB.linear() = Eigen::AngleAxisd(std::atan2(dir.y(), dir.x()), Eigen::Vector3d::UnitZ())
                            .toRotationMatrix();
        if (forest.scene.DistanceToSurface(X_WB.translation()) < 0.5) continue;  // in a trunk
        const DepthFrame ideal = camera.Render(forest.scene, X_WB, 0);
        DepthFrame fa = ideal, fb = ideal;
        a.ApplyWith(Isa::kDefault, k, &fa);
        b.ApplyWith(isa, k, &fb);
        ASSERT_EQ(fa.depth_m.size(), fb.depth_m.size());
        EXPECT_EQ(std::memcmp(fa.depth_m.data(), fb.depth_m.data(), fa.depth_m.size() * 4), 0)
            << ToString(isa) << " frame " << k;
        EXPECT_EQ(fa.beyond_range, fb.beyond_range) << ToString(isa) << " frame " << k;
        flagged += std::count(fa.beyond_range.begin(), fa.beyond_range.end(), std::uint8_t{1});
        EXPECT_NE(fa.depth_m, ideal.depth_m);  // the model did something
        ++frames;
      }
    }
  }
  EXPECT_GE(frames, 15);
  EXPECT_GT(flagged, 1000);  // the floor beyond the range: the flags' pass was compared too
  // Apply runs the dispatched variant (the widest this CPU has): the default's bits.
  EXPECT_NE(StereoDepthModel::DispatchedIsa(), Isa::kDefault);
  EXPECT_EQ(StereoDepthModel::DispatchedIsa() == Isa::kAvx512,
            StereoDepthModel::Supports(Isa::kAvx512));
  const DepthFrame ideal = camera.Render(
      forest.scene, Eigen::Translation3d(p.start_W) * Eigen::Isometry3d::Identity(), 0);
  StereoDepthModel a(StereoDepthOptions{}, ThinStructureOptions{}, 3);
  StereoDepthModel b(StereoDepthOptions{}, ThinStructureOptions{}, 3);
  DepthFrame fa = ideal, fb = ideal;
  a.Apply(7, &fa);
  b.ApplyWith(Isa::kDefault, 7, &fb);
  EXPECT_EQ(std::memcmp(fa.depth_m.data(), fb.depth_m.data(), fa.depth_m.size() * 4), 0);
}

TEST(SensingOptions, LoadsValidatesAndNamesTheKey) {
  const auto load = [](const std::string& text) {
    return LoadOptions<SensingOptions>(YAML::Load(text), "sensing");
  };
  EXPECT_EQ(load("mode: realistic").mode, SensingMode::kRealistic);
  EXPECT_EQ(load("").mode, SensingMode::kIdeal);
  EXPECT_EQ(load("thin_structure: {replacement: invalid}").thin_structure.replacement,
            ThinReplacement::kInvalid);
  const auto fails = [&](const std::string& text, const std::string& key) {
    try {
      load(text);
      ADD_FAILURE() << text << " was accepted";
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), testing::HasSubstr(key)) << text;
    }
  };
  fails("mode: perfect", "sensing.mode");
  fails("depth: {subpixel_rms_px: .nan}", "sensing.depth.subpixel_rms_px");
  fails("depth: {baseline_m: -1}", "sensing.depth.baseline_m");
  fails("depth: {speckle: 1}", "sensing.depth.speckle");
  fails("thin_structure: {min_width_px: 0}", "sensing.thin_structure.min_width_px");
  fails("odometry: {latency_s: 5}", "sensing.odometry.latency_s");
  fails("odometry: {scale_error_rms: .nan}", "sensing.odometry.scale_error_rms");
  fails("colour: blue", "sensing.colour");
  EXPECT_THROW(ParseSensingMode("noisy", "--sensing"), InputError);
}

TEST(SensingOptions, TheShippedFileHoldsTheDefaults) {
  const YAML::Node file = LoadYamlFile(std::string(ARCNAV_SOURCE_DIR) + "/config/sensing.yaml");
  ASSERT_TRUE(file["sensing"]);
  EXPECT_FALSE(file["sensing"]["mode"]) << "the flag's key: a file passed with --config must "
                                           "not fix it";
  const SensingOptions loaded = LoadOptions<SensingOptions>(file["sensing"], "sensing");
  EXPECT_EQ(CanonicalYaml(SaveOptions(loaded)), CanonicalYaml(SaveOptions(SensingOptions{})));
}

// ---- odometry ----

// A straight flight along +x at `speed` for `distance_m`, control ticks of 10 ms: the final
// error of each of `seeds` flights.
std::vector<Eigen::Vector3d> FinalErrors(const OdometryErrorOptions& o, double speed,
                                         double distance_m, int seeds, double* yaw_ms) {
  std::vector<Eigen::Vector3d> errors;
  double yaw_sum = 0.0;
  const TimeNs tick = 10'000'000;
  const long long ticks = std::llround(distance_m / speed / 0.01);
  for (int s = 0; s < seeds; ++s) {
    QuadrotorState truth;
    truth.p_WB = Eigen::Vector3d(0, 0, 1.5);
    truth.v_WB = Eigen::Vector3d(speed, 0, 0);
    OdometryErrorModel model(o, SensingSeed(s, 0, 0), truth);
    for (long long k = 1; k <= ticks; ++k) {
      truth.p_WB.x() = speed * 0.01 * k;
      model.Update(k * tick, truth);
    }
    errors.push_back(model.position_error_W());
    yaw_sum += model.yaw_error_rad() * model.yaw_error_rad();
  }
  if (yaw_ms) *yaw_ms = yaw_sum / seeds;
  return errors;
}

TEST(OdometryErrorModel, DriftStatisticsOverManySeedsMatchTheModel) {
  const OdometryErrorOptions o;  // the defaults
  const double v = 3.0, s = 70.0, t = s / v;
  double yaw_ms = 0.0;
  const auto errors = FinalErrors(o, v, s, 400, &yaw_ms);
  double along = 0.0, across = 0.0, up = 0.0;
  for (const auto& e : errors) {
    along += e.x() * e.x();
    across += e.y() * e.y();
    up += e.z() * e.z();
  }
  along /= errors.size();
  across /= errors.size();
  up /= errors.size();
  const double rw = o.position_random_walk_m_per_sqrt_m * o.position_random_walk_m_per_sqrt_m * s +
                    o.position_random_walk_m_per_sqrt_s * o.position_random_walk_m_per_sqrt_s * t;
  // Along: scale error · s plus the walk; across: the integral of the yaw walk, σ_ψ² s³ / 3,
  // plus the walk; up: the walk times the vertical factor (no stops: no altitude steps).
  const double yaw_per_m = o.yaw_random_walk_rad_per_sqrt_m * o.yaw_random_walk_rad_per_sqrt_m +
                           o.yaw_random_walk_rad_per_sqrt_s * o.yaw_random_walk_rad_per_sqrt_s / v;
  EXPECT_NEAR(along, std::pow(o.scale_error_rms * s, 2) + rw, 0.2 * (along + 1e-9));
  EXPECT_NEAR(across, yaw_per_m * s * s * s / 3.0 + rw, 0.2 * across);
  EXPECT_NEAR(up, o.vertical_factor * o.vertical_factor * rw, 0.2 * up);
  EXPECT_NEAR(yaw_ms, yaw_per_m * s, 0.2 * yaw_ms);
  // DESIGN §12: 0.5–2 % of the distance flown.
  const double rms = std::sqrt(along + across + up);
  EXPECT_GT(rms, 0.005 * s);
  EXPECT_LT(rms, 0.02 * s);
}

TEST(OdometryErrorModel, ErrorGrowsWithTheDistanceFlown) {
  // RMS over 200 seeds of the final error after straight flights of 10, 30 and 70 m at 3 m/s:
  // growing with the distance, and within DESIGN §12's 0.5–2 % of it once the distance
  // terms dominate the jitter.
  const OdometryErrorOptions o;
  double previous = 0.0;
  for (const double distance : {10.0, 30.0, 70.0}) {
    const auto errors = FinalErrors(o, 3.0, distance, 200, nullptr);
    double sum_sq = 0.0;
    for (const auto& e : errors) sum_sq += e.squaredNorm();
    const double rms = std::sqrt(sum_sq / errors.size());
    EXPECT_GT(rms, 1.3 * previous) << distance;
    EXPECT_LT(rms, 0.02 * distance) << distance;
    if (distance >= 30.0) {
      EXPECT_GT(rms, 0.005 * distance) << distance;
    }
    previous = rms;
  }
  // Disabled, as with ideal sensing: no error at all.
  OdometryErrorOptions off = o;
  off.scale_error_rms = off.position_random_walk_m_per_sqrt_m = 0.0;
  off.position_random_walk_m_per_sqrt_s = off.yaw_random_walk_rad_per_sqrt_m = 0.0;
  off.yaw_random_walk_rad_per_sqrt_s = off.altitude_step_m = 0.0;
  off.jitter_position_m = off.jitter_yaw_rad = off.jitter_velocity_mps = 0.0;
  for (const auto& e : FinalErrors(off, 3.0, 30.0, 5, nullptr)) EXPECT_EQ(e.norm(), 0.0);
}

TEST(OdometryErrorModel, AltitudeStepsWhileStoppedAndOnlyThen) {
  OdometryErrorOptions o;
  o.position_random_walk_m_per_sqrt_s = 0.0;  // the steps alone
  o.altitude_step_rate_hz = 0.5;              // 10 steps in 20 s on average
  const TimeNs tick = 10'000'000;
  double hover_z2 = 0.0, cruise_z2 = 0.0;
  const int seeds = 300;
  for (int s = 0; s < seeds; ++s) {
    for (const bool hover : {true, false}) {
      QuadrotorState truth;
      truth.v_WB = hover ? Eigen::Vector3d::Zero() : Eigen::Vector3d(1.0, 0, 0);
      OdometryErrorModel model(o, SensingSeed(s, 1, 0), truth);
      QuadrotorState at = truth;
      for (int k = 1; k <= 2000; ++k) {  // 20 s
        if (!hover) at.p_WB.x() = 0.01 * k;
        model.Update(k * tick, at);
      }
      (hover ? hover_z2 : cruise_z2) += std::pow(model.position_error_W().z(), 2);
    }
  }
  hover_z2 /= seeds;
  cruise_z2 /= seeds;
  // 20 s at 0.5 steps/s of RMS 0.15 m: variance 10 · 0.0225 (the estimate's relative standard
  // deviation over 300 flights is 9 %).
  const double expected = 20.0 * o.altitude_step_rate_hz * o.altitude_step_m * o.altitude_step_m;
  EXPECT_NEAR(hover_z2, expected, 0.25 * expected);
  // In cruise the vertical error is the distance walk only (20 m): far below the steps'.
  const double walk = std::pow(o.vertical_factor * o.position_random_walk_m_per_sqrt_m, 2) * 20;
  EXPECT_NEAR(cruise_z2, walk, 0.3 * walk);
}

TEST(OdometryErrorModel, EstimateJitterLatencyAndStats) {
  OdometryErrorOptions o;
  o.latency_s = 0.03;
  QuadrotorState truth;
  truth.p_WB = Eigen::Vector3d(1, 2, 1.5);
  OdometryErrorModel model(o, 77, truth);
  const TimeNs tick = 10'000'000;
  for (int k = 1; k <= 500; ++k) {
    truth.p_WB.x() = 1 + 0.02 * k;
    truth.v_WB.x() = 2.0;
    model.Update(k * tick, truth);
    const Odometry seen = model.Observe(k * tick, truth);
    EXPECT_EQ(seen.stamp_ns, std::max<TimeNs>(tick, (k - 3) * tick)) << k;
  }
  const QuadrotorState est = model.Estimate(truth);
  EXPECT_GT((est.p_WB - truth.p_WB).norm(), 0.0);
  EXPECT_EQ(est.w_B, truth.w_B);
  EXPECT_EQ(model.stats().samples, 500);
  EXPECT_GE(model.stats().max_m, model.stats().mean_m);
  EXPECT_NEAR(model.stats().final_m, (est.p_WB - truth.p_WB).norm(), 1e-12);
  // The pose estimate is the state estimate's.
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = truth.p_WB;
  const Eigen::Isometry3d Xe = model.EstimatePose(X);
  EXPECT_TRUE(Xe.translation().isApprox(est.p_WB, 1e-12));
  EXPECT_TRUE(Xe.linear().isApprox(est.q_WB.toRotationMatrix(), 1e-12));
  // Without latency the odometry is the estimate now.
  OdometryErrorOptions now = o;
  now.latency_s = 0.0;
  OdometryErrorModel current(now, 77, truth);
  current.Update(tick, truth);
  EXPECT_EQ(current.Observe(tick + 1, truth).stamp_ns, tick + 1);
  // Seeded: the same seed, the same errors.
  OdometryErrorModel again(o, 77, QuadrotorState{});
  OdometryErrorModel same(o, 77, QuadrotorState{});
  QuadrotorState moving;
  for (int k = 1; k <= 100; ++k) {
    moving.p_WB.x() = 0.03 * k;
    again.Update(k * tick, moving);
    same.Update(k * tick, moving);
  }
  EXPECT_EQ(again.position_error_W(), same.position_error_W());
  EXPECT_EQ(again.yaw_error_rad(), same.yaw_error_rad());
}

}  // namespace
}  // namespace arcnav
