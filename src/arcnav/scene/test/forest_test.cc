#include "arcnav/scene/forest.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/scene/scene_registry.h"

namespace arcnav {
namespace {

double MinSpacing(const std::vector<Obstacle2d>& trunks) {
  double best = INFINITY;
  for (std::size_t i = 0; i < trunks.size(); ++i) {
    for (std::size_t j = i + 1; j < trunks.size(); ++j) {
      best =
          std::min(best, std::hypot(trunks[i].x_m - trunks[j].x_m, trunks[i].y_m - trunks[j].y_m));
    }
  }
  return best;
}

TEST(Forest, DensityIsRhoOverTheFreeAreaAndInALargeInteriorWindow) {
  for (const double rho : {0.05, 0.075, 0.1}) {
    ForestOptions o;
    o.density_per_m2 = rho;
    o.length_m = 300.0;
    o.width_m = 300.0;
    o.goal_distance_m = 280.0;
    o.pair_spread_m = 100.0;
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      const Forest f = GenerateForest(o, seed);
      const double measured = f.trunks.size() / f.free_area_m2;
      EXPECT_NEAR(measured / rho, 1.0, 0.02) << "rho " << rho;
      // The central 200 m x 200 m, away from the edges and the clear zones.
      int inside = 0;
      for (const auto& t : f.trunks) {
        inside += std::abs(t.x_m - 150.0) < 100.0 && std::abs(t.y_m) < 100.0;
      }
      EXPECT_NEAR(inside / (200.0 * 200.0) / rho, 1.0, 0.02) << "rho " << rho << " seed " << seed;
    }
  }
}

TEST(Forest, MinimumSpacingTrunkSizeAndBounds) {
  ForestOptions o;
  for (const double rho : {0.05, 0.1}) {
    o.density_per_m2 = rho;
    const Forest f = GenerateForest(o, 42);
    ASSERT_FALSE(f.trunks.empty());
    EXPECT_GE(MinSpacing(f.trunks), o.EffectiveMinSpacing());
    EXPECT_GT(o.EffectiveMinSpacing(), o.trunk_diameter_m);
    for (const auto& t : f.trunks) {
      EXPECT_EQ(t.radius_m, 0.375);
      EXPECT_GE(t.x_m, 0.0);
      EXPECT_LE(t.x_m, o.length_m);
      EXPECT_LE(std::abs(t.y_m), 0.5 * o.width_m);
    }
  }
}

TEST(Forest, StartAndGoalZonesAreClearAndPairsAre70mApart) {
  ForestOptions o;
  for (std::uint64_t seed = 0; seed < 5; ++seed) {
    const SceneInstance s = MakeScene("forest", SceneOptions{o}, seed);
    ASSERT_EQ(s.pairs.size(), 10u);
    for (std::size_t i = 0; i < s.pairs.size(); ++i) {
      const StartGoalPair& p = s.pairs[i];
      EXPECT_NEAR((p.goal_W - p.start_W).norm(), 70.0, 1e-12);
      EXPECT_EQ(p.start_W.z(), o.altitude_m);
      EXPECT_EQ(p.start_yaw_rad, 0.0);
      if (i > 0) {  // evenly spaced
        EXPECT_NEAR(p.start_W.y() - s.pairs[i - 1].start_W.y(), o.pair_spread_m / 9.0, 1e-12);
      }
      for (const Eigen::Vector3d& q : {p.start_W, p.goal_W}) {
        // Ground truth: the nearest surface at the zone's edge in the horizontal plane.
        for (const auto& t : s.obstacles) {
          EXPECT_GE(std::hypot(t.x_m - q.x(), t.y_m - q.y()) - t.radius_m, o.clear_radius_m);
        }
        EXPECT_NEAR(s.scene.DistanceToSurface(q), o.altitude_m, 1e-12);  // only the ground
      }
    }
  }
}

TEST(Forest, DeterministicBySeed) {
  ForestOptions o;
  const Forest a = GenerateForest(o, 123), b = GenerateForest(o, 123), c = GenerateForest(o, 124);
  ASSERT_EQ(a.trunks.size(), b.trunks.size());
  for (std::size_t i = 0; i < a.trunks.size(); ++i) {
    EXPECT_EQ(a.trunks[i].x_m, b.trunks[i].x_m);
    EXPECT_EQ(a.trunks[i].y_m, b.trunks[i].y_m);
  }
  EXPECT_NE(a.trunks.front().x_m, c.trunks.front().x_m);
  // Pinned values: the generator must give these on every machine and compiler.
  EXPECT_EQ(UniformFromBits(0), 0.0);
  EXPECT_EQ(UniformFromBits(~0ULL), 1.0 - 0x1.0p-53);
  std::mt19937_64 rng(5489);
  EXPECT_EQ(rng(), 14514284786278117030ULL);  // the standard's first mt19937_64 output
}

TEST(Forest, OptionsValidateAndRoundTrip) {
  ForestOptions o;
  o.density_per_m2 = 0.08;
  const YAML::Node node = SaveOptions(o);
  const ForestOptions back = LoadOptions<ForestOptions>(node, "forest");
  EXPECT_EQ(back.density_per_m2, 0.08);
  ForestOptions bad;
  bad.density_per_m2 = -0.1;
  EXPECT_THROW(bad.Validate(), InputError);
  bad = ForestOptions{};
  bad.min_spacing_m = 5.0;  // too dense for that spacing
  try {
    bad.Validate();
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("forest.density_per_m2"), std::string::npos);
  }
  bad = ForestOptions{};
  bad.length_m = 50.0;
  EXPECT_THROW(bad.Validate(), InputError);
  EXPECT_THROW(LoadOptions<ForestOptions>(ParseYaml("density: 0.1", "t"), "forest"), InputError);
  // Extents beyond what can be built are refused by name, not attempted until bad_alloc.
  for (const char* text : {"length_m: 1e12", "width_m: 1e9\npair_spread_m: 1e9",
                           "pair_count: 1000000", "length_m: 9000\nwidth_m: 9000"}) {
    try {
      LoadOptions<ForestOptions>(ParseYaml(text, "t"), "forest");
      ADD_FAILURE() << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("forest."), std::string::npos) << e.what();
    }
  }
}

TEST(SceneRegistry, NamesEmptySceneAndUnknownName) {
  const auto names = SceneNames();
  EXPECT_NE(std::find(names.begin(), names.end(), "forest"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "empty"), names.end());
  const SceneInstance e = MakeScene("empty", SceneOptions{}, 1);
  EXPECT_TRUE(e.obstacles.empty());
  EXPECT_EQ(e.pairs.size(), 10u);
  EXPECT_NEAR(e.scene.DistanceToSurface({10, 3, 2}), 2.0, 1e-12);
  try {
    MakeScene("nowhere", SceneOptions{}, 1);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("forest"), std::string::npos);
  }
  RegisterScene("test_one_box", [](const SceneOptions&, std::uint64_t seed) {
    SceneInstance s;
    s.name = "test_one_box";
    s.seed = seed;
    s.scene.AddBox(Box{});
    s.scene.Commit();
    return s;
  });
  EXPECT_EQ(MakeScene("test_one_box", SceneOptions{}, 9).scene.boxes().size(), 1u);
}

}  // namespace
}  // namespace arcnav
