#include "arcnav/scene/scene.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <thread>

#include <gtest/gtest.h>

#include "arcnav/common/check.h"
#include "arcnav/common/png.h"
#include "arcnav/scene/forest.h"

namespace arcnav {
namespace {

double U(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * UniformFromBits(rng());
}

Eigen::Isometry3d RandomPose(std::mt19937_64& rng, double extent) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const Eigen::Quaterniond q(U(rng, -1, 1), U(rng, -1, 1), U(rng, -1, 1), U(rng, -1, 1));
  X.linear() = q.normalized().toRotationMatrix();
  X.translation() =
      Eigen::Vector3d(U(rng, -extent, extent), U(rng, -extent, extent), U(rng, 0.5, extent));
  return X;
}

// A small closed mesh: a tetrahedron, in its own frame.
TriangleMesh Tetrahedron() {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return m;
}

std::string TmpDir(const std::string& name) {
  const std::string dir = std::string(ARCNAV_TEST_TMPDIR) + "/" + name;
  std::filesystem::create_directories(dir);
  return dir;
}

TEST(ClosestPointOnTriangle, NoSampleOfTheTriangleIsCloser) {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d a(U(rng, -1, 1), U(rng, -1, 1), U(rng, -1, 1));
    const Eigen::Vector3d b(U(rng, -1, 1), U(rng, -1, 1), U(rng, -1, 1));
    const Eigen::Vector3d c(U(rng, -1, 1), U(rng, -1, 1), U(rng, -1, 1));
    const Eigen::Vector3d p(U(rng, -2, 2), U(rng, -2, 2), U(rng, -2, 2));
    const Eigen::Vector3d q = ClosestPointOnTriangle(p, a, b, c);
    const double d = (q - p).norm();
    double sampled = std::numeric_limits<double>::infinity();
    const int n = 60;
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; i + j <= n; ++j) {
        const double s = double(i) / n, t = double(j) / n;
        sampled = std::min(sampled, (a + s * (b - a) + t * (c - a) - p).norm());
      }
    }
    EXPECT_LE(d, sampled + 1e-12);
    EXPECT_GE(d, sampled - 0.05);  // the sample lattice is ~1/60 of the triangle
    // q lies in the triangle's plane.
    const Eigen::Vector3d normal = (b - a).cross(c - a);
    EXPECT_NEAR(normal.dot(q - a), 0.0, 1e-9 * (1 + normal.norm()));
  }
}

TEST(Scene, DistanceMatchesBruteForce) {
  std::mt19937_64 rng(7);
  Scene scene;
  std::vector<Cylinder> cylinders;
  for (int i = 0; i < 300; ++i) {
    Cylinder c{U(rng, -20, 20), U(rng, -20, 20), U(rng, 0.1, 0.6), U(rng, 0.0, 1.0),
               U(rng, 2.0, 6.0)};
    scene.AddCylinder(c);
    cylinders.push_back(c);
  }
  std::vector<Box> boxes;
  for (int i = 0; i < 20; ++i) {
    Box b;
    b.X_WO = RandomPose(rng, 20);
    b.half_extents_m = Eigen::Vector3d(U(rng, 0.1, 2), U(rng, 0.1, 2), U(rng, 0.1, 2));
    scene.AddBox(b);
    boxes.push_back(b);
  }
  const TriangleMesh tet = Tetrahedron();
  std::vector<Eigen::Isometry3d> mesh_poses;
  for (int i = 0; i < 5; ++i) {
    mesh_poses.push_back(RandomPose(rng, 15));
    scene.AddMesh(tet, mesh_poses.back());
  }
  scene.Commit();
  EXPECT_EQ(scene.triangle_count(), 20u * 12u + 5u * 4u);

  for (int trial = 0; trial < 3000; ++trial) {
    const Eigen::Vector3d p(U(rng, -25, 25), U(rng, -25, 25), U(rng, -1, 8));
    double brute = std::max(p.z(), 0.0);
    for (const auto& c : cylinders) brute = std::min(brute, DistanceToCylinder(c, p));
    for (const auto& b : boxes) brute = std::min(brute, DistanceToBox(b, p));
    for (const auto& X : mesh_poses) {
      for (const auto& t : tet.triangles) {
        const Eigen::Vector3d q = ClosestPointOnTriangle(
            p, X * tet.vertices[t[0]], X * tet.vertices[t[1]], X * tet.vertices[t[2]]);
        brute = std::min(brute, (q - p).norm());
      }
    }
    ASSERT_NEAR(scene.DistanceToSurface(p), brute, 1e-12) << "at " << p.transpose();
    const double r = U(rng, 0.0, 1.0);
    EXPECT_EQ(scene.SphereIntersects(p, r), brute <= r);
  }
}

TEST(Scene, DistanceWithoutGroundIsFarFieldCorrect) {
  Scene scene;
  scene.SetGroundPlane(false);
  scene.AddCylinder({0, 0, 1.0, 0.0, 2.0});
  scene.Commit();
  EXPECT_NEAR(scene.DistanceToSurface({100, 0, 1}), 99.0, 1e-12);
  EXPECT_NEAR(scene.DistanceToSurface({0, 0, 5}), 3.0, 1e-12);
  EXPECT_EQ(scene.DistanceToSurface({0.5, 0, 1}), 0.0);  // inside the solid
  Scene empty;
  empty.SetGroundPlane(false);
  empty.Commit();
  EXPECT_TRUE(std::isinf(empty.DistanceToSurface({1, 2, 3})));
}

TEST(Scene, AnalyticShapeDistances) {
  const Cylinder c{1.0, 2.0, 0.5, 0.0, 3.0};
  EXPECT_NEAR(DistanceToCylinder(c, {3.0, 2.0, 1.0}), 1.5, 1e-12);  // side
  EXPECT_NEAR(DistanceToCylinder(c, {1.0, 2.0, 5.0}), 2.0, 1e-12);  // top
  EXPECT_NEAR(DistanceToCylinder(c, {4.5, 2.0, 7.0}), 5.0, 1e-12);  // rim: (3, 4)
  Box b;
  b.X_WO.translation() = Eigen::Vector3d(0, 0, 1);
  b.half_extents_m = Eigen::Vector3d(1, 2, 1);
  EXPECT_NEAR(DistanceToBox(b, {3, 0, 1}), 2.0, 1e-12);
  EXPECT_NEAR(DistanceToBox(b, {4, 6, 1}), 5.0, 1e-12);
  EXPECT_EQ(DistanceToBox(b, {0.5, 0.5, 0.5}), 0.0);
}

TEST(Scene, MisuseThrows) {
  Scene scene;
  EXPECT_THROW(scene.DistanceToSurface({0, 0, 1}), InputError);  // not committed
  EXPECT_THROW(scene.AddCylinder({0, 0, -1.0, 0, 1}), InputError);
  EXPECT_THROW(scene.AddCylinder({0, 0, 1.0, 2, 1}), InputError);
  EXPECT_THROW(scene.AddMesh(TriangleMesh{}), InputError);
  TriangleMesh bad = Tetrahedron();
  bad.triangles.push_back({0, 1, 9});
  EXPECT_THROW(scene.AddMesh(bad), InputError);
  scene.Commit();
  EXPECT_THROW(scene.AddCylinder({0, 0, 1.0, 0, 1}), InputError);
  EXPECT_THROW(scene.DistanceToSurface({NAN, 0, 1}), InputError);
}

TEST(Scene, MovedSceneKeepsWorkingAndQueriesAreThreadSafe) {
  Scene a;
  for (int i = 0; i < 50; ++i) a.AddCylinder({i * 2.0, 0, 0.3, 0, 5});
  a.Commit();
  Scene b = std::move(a);
  std::vector<Scene> scenes;
  scenes.push_back(std::move(b));  // move again into a vector
  const Scene& s = scenes.front();
  std::vector<double> results(4);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      double sum = 0;
      for (int i = 0; i < 2000; ++i) sum += s.DistanceToSurface({i * 0.05, 1.0, 3.0});
      results[t] = sum;
    });
  }
  for (auto& th : threads) th.join();
  for (int t = 1; t < 4; ++t) EXPECT_EQ(results[t], results[0]);
  EXPECT_NEAR(s.DistanceToSurface({4.0, 1.0, 3.0}), 0.7, 1e-12);
}

void WriteTetrahedronFiles(const std::string& dir) {
  std::ofstream(dir + "/tet.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
                                     "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
  std::ofstream(dir + "/tet.ply") << "ply\nformat ascii 1.0\nelement vertex 4\n"
                                     "property float x\nproperty float y\nproperty float z\n"
                                     "element face 4\nproperty list uchar int vertex_indices\n"
                                     "end_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
                                     "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  const TriangleMesh tet = Tetrahedron();
  std::ofstream stl(dir + "/tet.stl");
  stl << "solid tet\n";
  for (const auto& t : tet.triangles) {
    stl << " facet normal 0 0 0\n  outer loop\n";
    for (auto i : t) {
      const auto& v = tet.vertices[i];
      stl << "   vertex " << v.x() << " " << v.y() << " " << v.z() << "\n";
    }
    stl << "  endloop\n endfacet\n";
  }
  stl << "endsolid tet\n";
}

TEST(LoadMesh, ObjPlyStlGiveTheSameSurface) {
  const std::string dir = TmpDir("meshes");
  WriteTetrahedronFiles(dir);
  std::mt19937_64 rng(3);
  std::vector<Eigen::Vector3d> probes;
  for (int i = 0; i < 200; ++i) probes.emplace_back(U(rng, -1, 2), U(rng, -1, 2), U(rng, -1, 2));
  Scene reference;
  reference.SetGroundPlane(false);
  reference.AddMesh(Tetrahedron());
  reference.Commit();
  for (const char* name : {"tet.obj", "tet.ply", "tet.stl"}) {
    const TriangleMesh m = LoadMesh(dir + "/" + name);
    EXPECT_EQ(m.triangles.size(), 4u) << name;
    Scene s;
    s.SetGroundPlane(false);
    s.AddMesh(m);
    s.Commit();
    EXPECT_TRUE(s.Bounds().isApprox(reference.Bounds())) << name;
    for (const auto& p : probes) {
      ASSERT_NEAR(s.DistanceToSurface(p), reference.DistanceToSurface(p), 1e-6) << name;
    }
  }
}

TEST(LoadMesh, UnreadableOrEmptyMeshNamesTheFile) {
  const std::string dir = TmpDir("bad_meshes");
  std::ofstream(dir + "/garbage.stl") << "this is not a mesh";
  std::ofstream(dir + "/empty.obj") << "# nothing\nv 0 0 0\nv 1 0 0\n";
  for (const std::string name : {"missing.obj", "garbage.stl", "empty.obj"}) {
    const std::string path = dir + "/" + name;
    try {
      LoadMesh(path);
      ADD_FAILURE() << name << " loaded";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  }
}

TEST(Png, Gray16RoundTripsExactly) {
  const std::string dir = TmpDir("png");
  std::vector<std::uint16_t> pixels(37 * 23);
  std::mt19937_64 rng(5);
  for (auto& p : pixels) p = static_cast<std::uint16_t>(rng());
  WritePngGray16(dir + "/a.png", 37, 23, pixels);
  const Gray16Image image = ReadPngGray16(dir + "/a.png");
  EXPECT_EQ(image.width, 37);
  EXPECT_EQ(image.height, 23);
  EXPECT_EQ(image.pixels, pixels);
  std::vector<std::uint8_t> rgb(37 * 23 * 3, 128);
  WritePngRgb8(dir + "/b.png", 37, 23, rgb);
  EXPECT_THROW(ReadPngGray16(dir + "/b.png"), InputError);  // 8-bit RGB
  EXPECT_THROW(WritePngGray16(dir + "/c.png", 2, 2, pixels), InputError);
  EXPECT_THROW(ReadPngGray16(dir + "/none.png"), InputError);
}

}  // namespace
}  // namespace arcnav
