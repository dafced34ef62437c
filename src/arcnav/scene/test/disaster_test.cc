#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "arcnav/common/check.h"
#include "arcnav/scene/depth_camera.h"
#include "arcnav/scene/disaster_mesh.h"
#include "arcnav/scene/disaster_reachability.h"
#include "arcnav/scene/disaster_scenes.h"
#include "arcnav/scene/scene_registry.h"

namespace arcnav {
namespace {

using Eigen::Vector3d;

TEST(MarchingTetrahedra, SphereIsClosedManifoldWithExactRadius) {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 6; ++trial) {
    const double r = 1.0 + 2.0 * UniformFromBits(rng());
    const Vector3d c(UniformFromBits(rng()), UniformFromBits(rng()), UniformFromBits(rng()));
    SdfGrid g = SdfGrid::Covering(Eigen::AlignedBox3d(c.array() - r - 1.0, c.array() + r + 1.0),
                                  0.2 + 0.1 * UniformFromBits(rng()), 1.0f);
    // Air inside the sphere (a closed cavity), as for a cave.
    g.ForEachIn(Eigen::AlignedBox3d(c.array() - r - 1.0, c.array() + r + 1.0),
                [&](int i, int j, int k, const Vector3d& p) {
                  g.at(i, j, k) = static_cast<float>((p - c).norm() - r);
                });
    g.SealBoundary();
    const TriangleMesh m = MarchingTetrahedra(g);
    ASSERT_GT(m.triangles.size(), 100u);
    // Every edge is shared by exactly two triangles with opposite directions (closed,
    // consistently oriented), and V - E + F = 2 (a sphere).
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
    for (const auto& t : m.triangles) {
      for (int e = 0; e < 3; ++e) ++directed[{t[e], t[(e + 1) % 3]}];
    }
    for (const auto& [e, n] : directed) {
      ASSERT_EQ(n, 1);
      ASSERT_EQ(directed.count({e.second, e.first}), 1u);
    }
    const long long V = static_cast<long long>(m.vertices.size());
    const long long E = static_cast<long long>(directed.size()) / 2;
    const long long F = static_cast<long long>(m.triangles.size());
    EXPECT_EQ(V - E + F, 2);
    for (const Vector3d& v : m.vertices) EXPECT_NEAR((v - c).norm(), r, 0.05 * g.cell_m + 0.02);
    // Normals point into the air (toward the centre).
    for (const auto& t : m.triangles) {
      const Vector3d n =
          (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
      ASSERT_LT(n.dot(m.vertices[t[0]] - c), 0.0);
    }
  }
}

TEST(ValueNoise, DeterministicBoundedAndSeeded) {
  std::mt19937_64 rng(3);
  int differ = 0;
  for (int i = 0; i < 1000; ++i) {
    const Vector3d p(20 * UniformFromBits(rng()) - 10, 20 * UniformFromBits(rng()) - 10,
                     20 * UniformFromBits(rng()) - 10);
    const double a = ValueNoise3(p, 5), b = ValueNoise3(p, 5), c = ValueNoise3(p, 6);
    EXPECT_EQ(a, b);
    EXPECT_LE(std::abs(a), 1.0);
    differ += a != c;
  }
  EXPECT_GT(differ, 990);
}

TEST(ClearanceGrid, FindsPathThroughGapOnlyWhenWideEnough) {
  for (double gap : {0.8, 2.0}) {
    Scene s;
    s.SetGroundPlane(true);
    // A wall across y at x = 5 with a gap of `gap` metres centred on y = 0.
    Box left, right;
    left.X_WO.translation() = Vector3d(5, -5.0 - 0.5 * gap, 2.5);
    left.half_extents_m = Vector3d(0.2, 5.0, 2.5);
    right.X_WO.translation() = Vector3d(5, 5.0 + 0.5 * gap, 2.5);
    right.half_extents_m = Vector3d(0.2, 5.0, 2.5);
    s.AddBox(left);
    s.AddBox(right);
    s.Commit();
    const ClearanceGrid g(s, Eigen::AlignedBox3d(Vector3d(0, -10, 0), Vector3d(10, 10, 5)));
    const auto path = g.FindPath(Vector3d(2, 3, 1.5), Vector3d(8, -3, 1.5));
    ASSERT_EQ(path.has_value(), gap > 1.5) << gap;
    if (path) {
      EXPECT_GE(PolylineLength(*path), (Vector3d(6, -6, 0)).norm());
      for (std::size_t i = 1; i < path->size(); ++i) {
        for (double t = 0; t <= 1.0; t += 0.1) {
          EXPECT_GT(s.DistanceToSurface((*path)[i - 1] + t * ((*path)[i] - (*path)[i - 1])), 0.3);
        }
      }
    }
    EXPECT_FALSE(
        g.FindPath(Vector3d(2, 3, 0.1), Vector3d(8, -3, 1.5)).has_value());  // start too low
  }
}

TEST(ClearanceGrid, SearchSaysWhetherThereIsNoPathOrItGaveUp) {
  // A closed 4 m cube (boxes as walls) with the start inside and the goal outside.
  Scene s;
  auto wall = [&](const Vector3d& centre, const Vector3d& half) {
    Box b;
    b.X_WO.translation() = centre;
    b.half_extents_m = half;
    s.AddBox(b);
  };
  wall(Vector3d(0, 0, 0), Vector3d(2.2, 2.2, 0.2));
  wall(Vector3d(0, 0, 4), Vector3d(2.2, 2.2, 0.2));
  wall(Vector3d(-2, 0, 2), Vector3d(0.2, 2.2, 2.2));
  wall(Vector3d(2, 0, 2), Vector3d(0.2, 2.2, 2.2));
  wall(Vector3d(0, -2, 2), Vector3d(2.2, 0.2, 2.2));
  wall(Vector3d(0, 2, 2), Vector3d(2.2, 0.2, 2.2));
  s.Commit();
  const Eigen::AlignedBox3d region(Vector3d(-6, -6, -3), Vector3d(6, 6, 7));
  const Vector3d inside(0, 0, 2), outside(4, 0, 2), outside2(-4, 3, 5);
  const ClearanceGrid grid(s, region);
  using Status = ClearanceGrid::SearchStatus;
  EXPECT_EQ(grid.SearchPath(inside, outside).status, Status::kNoPath);
  EXPECT_EQ(grid.SearchPath(outside, inside).status, Status::kNoPath);
  const ClearanceGrid::Search around = grid.SearchPath(outside, outside2);
  ASSERT_EQ(around.status, Status::kFound);
  EXPECT_EQ(around.path.front(), outside);
  EXPECT_EQ(around.path.back(), outside2);
  EXPECT_GT(around.expansions, 0);
  EXPECT_TRUE(grid.FindPath(outside, outside2).has_value());
  EXPECT_EQ(grid.SearchPath(Vector3d(2, 0, 2), outside).status, Status::kEndBlocked);   // in a wall
  EXPECT_EQ(grid.SearchPath(Vector3d(40, 0, 2), outside).status, Status::kEndBlocked);  // off grid
  // Heading for the goal first (weight 10) expands fewer cells and decides the same.
  ReachabilityOptions greedy;
  greedy.heuristic_weight = 10.0;
  const ClearanceGrid fast(s, region, greedy);
  EXPECT_EQ(fast.SearchPath(inside, outside).status, Status::kNoPath);
  const ClearanceGrid::Search quick = fast.SearchPath(outside, outside2);
  ASSERT_EQ(quick.status, Status::kFound);
  EXPECT_LT(quick.expansions, around.expansions);
  greedy.heuristic_weight = 0.5;
  EXPECT_THROW(ClearanceGrid(s, region, greedy), InputError);
  // The same search with a budget smaller than the outside's free volume cannot decide.
  ReachabilityOptions tight;
  tight.max_expansions = 50;
  const ClearanceGrid small(s, region, tight);
  EXPECT_EQ(small.SearchPath(outside, inside).status, Status::kGaveUp);
  EXPECT_FALSE(small.FindPath(outside, inside).has_value());
}

TEST(DisasterSuite, NamesAndPairCountsMatchThePaper) {
  const std::map<std::string, int> expected{{"cave1", 6},      {"cave2", 8},  {"industry1", 6},
                                            {"industry2", 20}, {"mine", 2},   {"sewer1", 6},
                                            {"sewer2", 8},     {"sewer3", 6}, {"sewer4", 6},
                                            {"sewer5", 12},    {"sewer6", 10}};
  int total = 0;
  const std::vector<std::string> names = SceneNames();
  ASSERT_EQ(DisasterScenes().size(), expected.size());
  for (const DisasterSceneInfo& info : DisasterScenes()) {
    ASSERT_EQ(expected.count(info.name), 1u) << info.name;
    EXPECT_EQ(info.pair_count, expected.at(info.name));
    EXPECT_NE(std::find(names.begin(), names.end(), info.name), names.end()) << info.name;
    total += info.pair_count;
  }
  EXPECT_EQ(total, 90);
}

// One scene per test (each ctest process builds only its scene): pair count and spacing,
// every pair reachable for the vehicle, some out of sight, and no crack in enclosed shells.
class DisasterScene : public ::testing::TestWithParam<std::string> {};

TEST_P(DisasterScene, PairsReachableAndShellWatertight) {
  const std::string name = GetParam();
  const DisasterSceneInfo& info = *std::find_if(DisasterScenes().begin(), DisasterScenes().end(),
                                                [&](const auto& i) { return i.name == name; });
  const SceneInstance s = MakeScene(name, SceneOptions{}, 1);
  EXPECT_EQ(s.name, name);
  ASSERT_EQ(static_cast<int>(s.pairs.size()), info.pair_count);
  EXPECT_LE(s.scene.triangle_count(), 300000u);
  const ClearanceGrid grid(s.scene, DisasterSearchRegion(s), DisasterReachability());
  std::vector<std::vector<Vector3d>> paths;
  int hidden = 0;
  for (std::size_t k = 0; k < s.pairs.size(); ++k) {
    const StartGoalPair& p = s.pairs[k];
    const double d = (p.goal_W - p.start_W).norm();
    EXPECT_GE(d, 10.0) << k;
    EXPECT_LE(d, 40.0) << k;
    EXPECT_GE(s.scene.DistanceToSurface(p.start_W), 1.0) << k;
    EXPECT_GE(s.scene.DistanceToSurface(p.goal_W), 1.0) << k;
    // The planner flies level (v_z = 0): start and goal share the suite's flight altitude.
    EXPECT_EQ(p.start_W.z(), kDisasterFlightAltitudeM) << k;
    EXPECT_EQ(p.goal_W.z(), kDisasterFlightAltitudeM) << k;
    const auto path = grid.FindPath(p.start_W, p.goal_W);
    ASSERT_TRUE(path.has_value()) << "pair " << k;
    // Independent check of the whole polyline against the vehicle radius.
    for (std::size_t i = 1; i < path->size(); ++i) {
      const Vector3d a = (*path)[i - 1], b = (*path)[i];
      for (int t = 0; t <= 4; ++t) {
        ASSERT_GT(s.scene.DistanceToSurface(a + 0.25 * t * (b - a)), 0.3) << "pair " << k;
      }
    }
    // The start yaw faces the path: the first path point 2.5 m away is within 90 deg.
    const Vector3d heading(std::cos(p.start_yaw_rad), std::sin(p.start_yaw_rad), 0.0);
    Vector3d ahead = path->back();
    for (const Vector3d& q : *path) {
      if ((q - p.start_W).norm() >= 2.5) {
        ahead = q;
        break;
      }
    }
    EXPECT_GT(heading.dot((ahead - p.start_W).normalized()), 0.0) << "pair " << k;
    hidden += !SegmentClear(s.scene, p.start_W, p.goal_W, 0.3);
    paths.push_back(*path);
  }
  EXPECT_GE(hidden, 1);
  if (!info.enclosed) return;

  // Watertightness: a camera with an unbounded range, at poses along the paths with random
  // yaw and pitch; every pixel must hit a surface inside the scene's region (a crack would
  // give a no-return pixel or a far one).
  DepthCameraOptions o;
  o.intrinsics.min_range_m = 0.01;
  o.intrinsics.max_range_m = 1000.0;
  o.quantization_m = 0.0;
  o.intrinsics.width_px = 160;
  o.intrinsics.height_px = 120;
  o.intrinsics.fx_px = o.intrinsics.fy_px = 60.0;  // ~106 x 90 deg
  o.intrinsics.cx_px = 80.0;
  o.intrinsics.cy_px = 60.0;
  const DepthCamera camera(o);
  std::mt19937_64 rng(5);
  const double diagonal = s.region.diagonal().norm();
  int poses = 0;
  for (const auto& path : paths) {
    for (std::size_t i = 0; i < path.size(); i += 12) {
      Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
      X_WB.translation() = path[i];
      X_WB.linear() = (Eigen::AngleAxisd(6.3 * UniformFromBits(rng()), Vector3d::UnitZ()) *
                       Eigen::AngleAxisd(3.0 * UniformFromBits(rng()) - 1.5, Vector3d::UnitY()))
                          .toRotationMatrix();
      const DepthFrame f = camera.Render(s.scene, X_WB, 0);
      ASSERT_EQ(f.CountValid(), f.depth_m.size()) << "at " << path[i].transpose();
      for (float d : f.depth_m) ASSERT_LT(d, diagonal);
      ++poses;
    }
  }
  EXPECT_GE(poses, 10);
}

INSTANTIATE_TEST_SUITE_P(All, DisasterScene,
                         ::testing::Values("cave1", "cave2", "industry1", "industry2", "mine",
                                           "sewer1", "sewer2", "sewer3", "sewer4", "sewer5",
                                           "sewer6"));

TEST(DisasterSuite, DeterministicBySeed) {
  for (const std::string name : {"mine", "sewer4"}) {
    const SceneInstance a = MakeDisasterScene(name, 7), b = MakeDisasterScene(name, 7);
    const SceneInstance c = MakeDisasterScene(name, 8);
    ASSERT_EQ(a.pairs.size(), b.pairs.size());
    EXPECT_EQ(a.scene.triangle_count(), b.scene.triangle_count());
    EXPECT_EQ(a.scene.cylinders().size(), b.scene.cylinders().size());
    for (std::size_t i = 0; i < a.pairs.size(); ++i) {
      EXPECT_EQ(a.pairs[i].start_W, b.pairs[i].start_W);
      EXPECT_EQ(a.pairs[i].goal_W, b.pairs[i].goal_W);
      EXPECT_EQ(a.pairs[i].start_yaw_rad, b.pairs[i].start_yaw_rad);
    }
    bool differs = a.scene.triangle_count() != c.scene.triangle_count();
    for (std::size_t i = 0; i < a.pairs.size(); ++i)
      differs = differs || a.pairs[i].start_W != c.pairs[i].start_W;
    EXPECT_TRUE(differs) << name;
  }
}

TEST(MeshFileScene, LoadsMeshAndPairsAndRejectsMalformedFiles) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(ARCNAV_TEST_TMPDIR) / "mesh_scene";
  fs::create_directories(dir);
  const std::string obj = (dir / "room.obj").string();
  {
    // An 20 x 10 x 4 m closed box.
    std::ofstream f(obj);
    for (int c = 0; c < 8; ++c)
      f << "v " << 20 * (c & 1) << " " << 10 * ((c >> 1) & 1) << " " << 4 * ((c >> 2) & 1) << "\n";
    f << "f 1 2 4 3\nf 5 7 8 6\nf 1 5 6 2\nf 3 4 8 7\nf 1 3 7 5\nf 2 6 8 4\n";
  }
  {
    std::ofstream f(obj + ".pairs.yaml");
    f << "pairs:\n  - {start: [2, 5, 2], goal: [18, 5, 2]}\n  - {start: [18, 2, 2], goal: [2, 8, "
         "2], yaw_rad: 3.0}\n";
  }
  const SceneInstance s = MakeScene("mesh:" + obj, SceneOptions{}, 1);
  ASSERT_EQ(s.pairs.size(), 2u);
  EXPECT_DOUBLE_EQ(s.pairs[0].start_yaw_rad, 0.0);
  EXPECT_DOUBLE_EQ(s.pairs[1].start_yaw_rad, 3.0);
  EXPECT_FALSE(s.scene.has_ground_plane());
  EXPECT_NEAR(s.scene.DistanceToSurface(Vector3d(2, 5, 2)), 2.0, 1e-9);
  {
    std::ofstream f(obj + ".pairs.yaml");
    f << "pairs:\n  - {start: [2, 5], goal: [18, 5, 2]}\n";
  }
  try {
    MakeScene("mesh:" + obj, SceneOptions{}, 1);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("pairs[0].start"), std::string::npos) << e.what();
  }
  EXPECT_THROW(MakeScene("mesh:" + (dir / "nothing.obj").string(), SceneOptions{}, 1), InputError);
  EXPECT_THROW(MakeDisasterScene("cave9", 1), InputError);
  // Unknown keys are errors naming the file and the entry (a misspelt yaw was ignored).
  const std::vector<std::pair<std::string, std::string>> unknown = {
      {"pairs:\n  - {start: [2, 5, 2], goal: [18, 5, 2], yaw: 1.0}\n", "pairs[0].yaw: unknown key"},
      {"ground: true\npairs:\n  - {start: [2, 5, 2], goal: [18, 5, 2]}\n", "ground: unknown key"},
      {"pairs:\n  - [2, 5, 2]\n", "pairs[0] must be a map"},
  };
  for (const auto& [text, expect] : unknown) {
    std::ofstream(obj + ".pairs.yaml") << text;
    try {
      MakeScene("mesh:" + obj, SceneOptions{}, 1);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("room.obj.pairs.yaml"), std::string::npos) << e.what();
    }
  }
}

TEST(ScenePairCount, CountsWithoutBuildingTheScene) {
  SceneOptions options;
  EXPECT_EQ(ScenePairCount("forest", options), options.forest.pair_count);
  EXPECT_EQ(ScenePairCount("empty", options), options.forest.pair_count);
  options.forest.pair_count = 4;
  EXPECT_EQ(ScenePairCount("forest", options), 4);
  for (const DisasterSceneInfo& info : DisasterScenes()) {
    EXPECT_EQ(ScenePairCount(info.name, options), info.pair_count) << info.name;
  }
  EXPECT_EQ(ScenePairCount("mine", options),
            static_cast<int>(MakeDisasterScene("mine", 1).pairs.size()));
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(ARCNAV_TEST_TMPDIR) / "pair_count";
  fs::create_directories(dir);
  const std::string obj = (dir / "m.obj").string();
  std::ofstream(obj) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  std::ofstream(obj + ".pairs.yaml")
      << "pairs:\n  - {start: [2, 5, 2], goal: [8, 5, 2]}\n  - {start: [2, 5, 3], goal: [8, 5, "
         "3]}\n  - {start: [2, 5, 4], goal: [8, 5, 4]}\n";
  EXPECT_EQ(ScenePairCount("mesh:" + obj, options), 3);
  EXPECT_THROW(ScenePairCount("cave9", options), InputError);
  EXPECT_THROW(ScenePairCount("mesh:" + (dir / "none.obj").string(), options), InputError);
}

}  // namespace
}  // namespace arcnav
