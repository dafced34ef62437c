// The files the scene and flight pictures are drawn from: pairs for every scene, trunks for a
// forest, and for a mesh scene the slice of cells at flight altitude within 0.3 m of a surface.
#include "arcnav/cli/scene_files.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace arcnav::cli {
namespace {

namespace fs = std::filesystem;

std::string TempDir(const std::string& name) {
  const fs::path dir = fs::path(ARCNAV_TEST_TMPDIR) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

bool HasArg(const std::vector<std::string>& args, const std::string& flag) {
  return std::find(args.begin(), args.end(), flag) != args.end();
}

TEST(SceneFiles, MeshSceneGetsASliceAtFlightAltitude) {
  const SceneInstance s = MakeScene("mine", SceneOptions(), 1);
  const std::string dir = TempDir("mine");
  const std::vector<std::string> args = WriteSceneFiles(s, dir);
  EXPECT_TRUE(HasArg(args, "--pairs"));
  EXPECT_TRUE(HasArg(args, "--slice"));
  EXPECT_FALSE(HasArg(args, "--obstacles"));
  std::ifstream in(dir + "/slice.csv");
  ASSERT_TRUE(in.good());
  std::string header;
  std::getline(in, header);
  ASSERT_NE(header.find(':'), std::string::npos) << header;
  std::stringstream hs(header.substr(header.find(':') + 1));
  double x0, y0, cell, z, radius;
  char comma;
  hs >> x0 >> comma >> y0 >> comma >> cell >> comma >> z >> comma >> radius;
  ASSERT_TRUE(hs) << header;
  EXPECT_DOUBLE_EQ(z, s.pairs.front().start_W.z());
  EXPECT_DOUBLE_EQ(radius, 0.3);
  std::vector<std::vector<int>> grid;
  for (std::string line; std::getline(in, line);) {
    std::vector<int> row;
    std::stringstream ls(line);
    for (std::string v; std::getline(ls, v, ',');) row.push_back(std::stoi(v));
    grid.push_back(row);
  }
  ASSERT_EQ(static_cast<int>(grid.size()),
            static_cast<int>(std::ceil(s.region.sizes().y() / cell)));
  int blocked = 0;
  for (const auto& row : grid) {
    ASSERT_EQ(static_cast<int>(row.size()),
              static_cast<int>(std::ceil(s.region.sizes().x() / cell)));
    for (int v : row) blocked += v;
  }
  EXPECT_GT(blocked, 0);
  // Each cell says whether its centre is within the radius of a surface; starts are free.
  for (const StartGoalPair& p : s.pairs) {
    const int i = static_cast<int>((p.start_W.x() - x0) / cell);
    const int j = static_cast<int>((p.start_W.y() - y0) / cell);
    const Eigen::Vector3d c(x0 + (i + 0.5) * cell, y0 + (j + 0.5) * cell, z);
    EXPECT_EQ(grid[j][i], s.scene.DistanceToSurface(c) < radius ? 1 : 0);
  }
  int checked = 0;
  for (std::size_t j = 0; j < grid.size(); j += 17) {
    for (std::size_t i = 0; i < grid[j].size(); i += 13, ++checked) {
      const Eigen::Vector3d c(x0 + (i + 0.5) * cell, y0 + (j + 0.5) * cell, z);
      EXPECT_EQ(grid[j][i], s.scene.DistanceToSurface(c) < radius ? 1 : 0) << i << " " << j;
    }
  }
  EXPECT_GT(checked, 20);
}

TEST(SceneFiles, ForestGetsTrunksAndNoSlice) {
  const SceneInstance s = MakeScene("forest", SceneOptions(), 1);
  const std::string dir = TempDir("forest");
  const std::vector<std::string> args = WriteSceneFiles(s, dir);
  EXPECT_TRUE(HasArg(args, "--obstacles"));
  EXPECT_FALSE(HasArg(args, "--slice"));
  EXPECT_TRUE(fs::exists(dir + "/obstacles.csv"));
  EXPECT_FALSE(fs::exists(dir + "/slice.csv"));
}

TEST(SceneFiles, BranchesAreWrittenWhenTheForestHasThem) {
  SceneOptions options;
  const std::string none = TempDir("no_branches");
  WriteSceneFiles(MakeScene("forest", options, 1), none);
  EXPECT_FALSE(fs::exists(none + "/branches.csv"));
  options.forest.branches.per_trunk = 2.0;
  const SceneInstance s = MakeScene("forest", options, 1);
  const std::string dir = TempDir("branches");
  WriteSceneFiles(s, dir);
  std::ifstream in(dir + "/branches.csv");
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, "ax_m,ay_m,az_m,bx_m,by_m,bz_m,radius_m");
  std::size_t rows = 0;
  for (; std::getline(in, line); ++rows) {
    const Capsule& c = s.scene.capsules().at(rows);
    std::stringstream row(line);
    std::vector<double> v;
    for (std::string cell; std::getline(row, cell, ',');) v.push_back(std::stod(cell));
    ASSERT_EQ(v.size(), 7u);
    EXPECT_NEAR(v[0], c.a_W.x(), 1e-3);
    EXPECT_NEAR(v[5], c.b_W.z(), 1e-3);
    EXPECT_NEAR(v[6], c.radius_m, 1e-6);
  }
  EXPECT_EQ(rows, s.scene.capsules().size());
  EXPECT_GT(rows, 100u);
}

}  // namespace
}  // namespace arcnav::cli
