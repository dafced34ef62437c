// `arcnav scene --sensing` and `arcnav fly --sensing` end to end with the real binary: the
// sensed and the ideal depth of the same frame as 16-bit millimetre PNGs, and result.json's
// sensing keys (sim/sensing.h, docs/sensing.md).
#include <cmath>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "arcnav/common/png.h"
#include "command_test_util.h"  // beside this file

namespace arcnav {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

test::Command Arcnav(const std::string& args, const std::string& scratch) {
  return test::RunShell(test::Arcnav() + " " + args, scratch);
}

TEST(SensingCommand, SceneWritesTheSensedAndTheIdealFrame) {
  const std::string dir = test::TempDir("sensing_scene");
  const test::Command ideal =
      Arcnav("scene forest --density 0.1 --seed 3 --out '" + dir + "/ideal'", dir);
  ASSERT_EQ(ideal.exit_code, 0) << ideal.err;
  EXPECT_TRUE(fs::exists(dir + "/ideal/depth.png"));
  EXPECT_FALSE(fs::exists(dir + "/ideal/depth_ideal.png"));  // only with realistic sensing

  const test::Command real = Arcnav(
      "scene forest --density 0.1 --seed 3 --sensing realistic --out '" + dir + "/real'", dir);
  ASSERT_EQ(real.exit_code, 0) << real.err;
  const Gray16Image rendered = ReadPngGray16(dir + "/ideal/depth.png");
  const Gray16Image same = ReadPngGray16(dir + "/real/depth_ideal.png");
  const Gray16Image sensed = ReadPngGray16(dir + "/real/depth.png");
  // depth_ideal.png is the frame an ideal `arcnav scene` writes, byte for byte.
  EXPECT_EQ(same.pixels, rendered.pixels);
  ASSERT_EQ(sensed.width, 424);
  ASSERT_EQ(sensed.height, 240);
  ASSERT_EQ(sensed.pixels.size(), rendered.pixels.size());
  long both = 0, lost = 0, gained = 0, gained_off_edge = 0, far_off = 0;
  const int w = sensed.width, h = sensed.height;
  for (std::size_t i = 0; i < sensed.pixels.size(); ++i) {
    const int z0 = rendered.pixels[i], z = sensed.pixels[i];
    if (z0 == 0) {
      // A return where the range shows none: a flying pixel between a foreground edge and the
      // surface beyond the range behind it (camera.far_returns_m), so beside a rendered pixel.
      if (z != 0) {
        ++gained;
        const int u = static_cast<int>(i) % w, v = static_cast<int>(i) / w;
        bool edge = false;
        for (const auto [du, dv] : {std::pair{-1, 0}, {1, 0}, {0, -1}, {0, 1}}) {
          const int uu = u + du, vv = v + dv;
          edge |= uu >= 0 && uu < w && vv >= 0 && vv < h && rendered.pixels[vv * w + uu] != 0;
        }
        gained_off_edge += !edge;
      }
      continue;
    }
    if (z == 0) {
      ++lost;
      continue;
    }
    ++both;
    // Within 5 σ of Intel's RMS (z² · 0.08 / (212.5 · 0.095) at the ideal depth) or a flying
    // pixel (between foreground and background: counted, a small share).
    const double z0_m = z0 * 1e-3;
    far_off += std::abs(z - z0) * 1e-3 > 5.0 * z0_m * z0_m * 0.08 / (212.5 * 0.095) + 0.002;
  }
  EXPECT_EQ(gained_off_edge, 0) << "no return away from a rendered edge";
  EXPECT_LT(gained, 0.01 * (both + lost)) << "flying pixels against the far background";
  EXPECT_GT(lost, 0.01 * (both + lost)) << "dropouts, occlusion bands, thin structure";
  EXPECT_LT(lost, 0.30 * (both + lost));
  EXPECT_LT(far_off, 0.05 * both);

  const test::Command bad = Arcnav("scene forest --sensing noisy --out '" + dir + "/bad'", dir);
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("--sensing: 'noisy' is not one of {ideal, realistic}"), std::string::npos)
      << bad.err;
}

TEST(SensingCommand, FlyRecordsSensingAndTheOdometryError) {
  const std::string dir = test::TempDir("sensing_fly");
  // A short forest flight (12 m).
  const std::string short_forest =
      "fly --scene forest --density 0.05 --seed 2 --no-plot --no-replay "
      "--set scene.forest.goal_distance_m=12 --set scene.forest.length_m=20 "
      "--set scene.forest.width_m=14 --set scene.forest.pair_spread_m=6 "
      "--set scene.forest.pair_count=2";
  for (const std::string mode : {"ideal", "realistic"}) {
    const test::Command c =
        Arcnav(short_forest + " --sensing " + mode + " --out '" + dir + "/" + mode + "'", dir);
    ASSERT_EQ(c.exit_code, 0) << c.err;
    const json r = json::parse(test::ReadText(dir + "/" + mode + "/result.json"));
    EXPECT_EQ(r.at("sensing"), mode);
    const double max_m = r.at("max_odometry_error_m"), mean_m = r.at("mean_odometry_error_m");
    const double final_m = r.at("final_odometry_drift_m");
    if (mode == "ideal") {
      EXPECT_EQ(max_m, 0.0);
      EXPECT_EQ(mean_m, 0.0);
      EXPECT_EQ(final_m, 0.0);
    } else {
      EXPECT_GT(mean_m, 0.0);
      EXPECT_GE(max_m, mean_m);
      EXPECT_GE(max_m, final_m);
      EXPECT_LT(max_m, 1.0) << "12 m of flight: VIO drifts centimetres, not metres";
    }
  }
  // The configuration's sensing section is validated with its key path.
  const test::Command bad = Arcnav(short_forest +
                                       " --sensing realistic --set "
                                       "sensing.depth.subpixel_rms_px=-1 --out '" +
                                       dir + "/bad'",
                                   dir);
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("sensing.depth.subpixel_rms_px"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace arcnav
