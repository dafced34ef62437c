#include "arcnav/scene/scene_gltf.h"

#include <cmath>
#include <cstring>
#include <map>
#include <numbers>
#include <set>
#include <string>

#include <assimp/material.h>
#include <assimp/scene.h>
#include <gtest/gtest.h>
#include <assimp/Importer.hpp>

#include "arcnav/common/check.h"
#include "arcnav/scene/scene_registry.h"

namespace arcnav {
namespace {

// Every directed edge once and its reverse once: a closed, consistently wound surface.
void ExpectClosedAndConsistent(const TriangleMesh& m) {
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
  for (const auto& t : m.triangles) {
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  }
  for (const auto& [edge, n] : directed) {
    EXPECT_EQ(n, 1) << "edge " << edge.first << "-" << edge.second;
    EXPECT_EQ(directed.count({edge.second, edge.first}), 1u)
        << "edge " << edge.first << "-" << edge.second << " has no reverse";
  }
}

Eigen::Vector3d Normal(const TriangleMesh& m, const std::array<std::uint32_t, 3>& t) {
  return (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
}

// A UV sphere of radius r about c (one vertex per pole), wound counter-clockwise seen from
// outside.
TriangleMesh Sphere(const Eigen::Vector3d& c, double r, int rings, int segments) {
  TriangleMesh m;
  m.vertices.push_back(c + Eigen::Vector3d(0, 0, r));
  for (int i = 1; i < rings; ++i) {
    const double th = std::numbers::pi * i / rings;
    for (int j = 0; j < segments; ++j) {
      const double ph = 2.0 * std::numbers::pi * j / segments;
      m.vertices.push_back(c + r * Eigen::Vector3d(std::sin(th) * std::cos(ph),
                                                   std::sin(th) * std::sin(ph), std::cos(th)));
    }
  }
  m.vertices.push_back(c - Eigen::Vector3d(0, 0, r));
  const auto south = static_cast<std::uint32_t>(m.vertices.size() - 1);
  auto at = [rings, segments, south](int i, int j) -> std::uint32_t {
    if (i == 0) return 0;
    if (i == rings) return south;
    return static_cast<std::uint32_t>(1 + (i - 1) * segments + (j % segments));
  };
  for (int i = 0; i < rings; ++i) {
    for (int j = 0; j < segments; ++j) {
      if (i > 0) m.triangles.push_back({at(i, j), at(i + 1, j), at(i, j + 1)});
      if (i + 1 < rings) m.triangles.push_back({at(i, j + 1), at(i + 1, j), at(i + 1, j + 1)});
    }
  }
  return m;
}

TEST(CylinderPrismTest, CornersOnTheCylinderClosedAndWoundOutward) {
  const Cylinder c{2.0, -3.0, 0.375, 0.5, 7.0};
  for (int sides : {3, 8, 16}) {
    const TriangleMesh m = CylinderPrism(c, sides);
    EXPECT_EQ(m.vertices.size(), static_cast<std::size_t>(2 * sides + 2));
    EXPECT_EQ(m.triangles.size(), static_cast<std::size_t>(4 * sides));
    for (std::size_t i = 0; i < 2u * sides; ++i) {
      const Eigen::Vector3d& v = m.vertices[i];
      EXPECT_NEAR(std::hypot(v.x() - c.x_m, v.y() - c.y_m), c.radius_m, 1e-12);
      EXPECT_TRUE(v.z() == c.z_min_m || v.z() == c.z_max_m);
    }
    ExpectClosedAndConsistent(m);
    const Eigen::Vector3d centre(c.x_m, c.y_m, 0.5 * (c.z_min_m + c.z_max_m));
    for (const auto& t : m.triangles) {
      const Eigen::Vector3d mid = (m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]) / 3;
      EXPECT_GT(Normal(m, t).dot(mid - centre), 0.0);
    }
  }
  EXPECT_THROW(CylinderPrism(c, 2), InputError);
}

TEST(ClusterVerticesTest, FewerTrianglesVerticesNearTheirCellsSameWinding) {
  const Eigen::Vector3d centre(1.3, -0.7, 2.1);
  const TriangleMesh sphere = Sphere(centre, 2.0, 60, 120);
  for (double cell : {0.2, 0.5, 1.0}) {
    const TriangleMesh m = ClusterVertices(sphere, cell);
    EXPECT_LT(m.triangles.size(), sphere.triangles.size()) << cell;
    EXPECT_GT(m.triangles.size(), 20u) << cell;
    for (const Eigen::Vector3d& v : m.vertices) {
      // A mean of points on the sphere inside one cell: inside the sphere, by at most the
      // sagitta of a chord of cell·√3.
      const double d = (v - centre).norm();
      EXPECT_LE(d, 2.0 + 1e-9);
      EXPECT_GE(d, 2.0 - 3.0 * cell * cell / (8.0 * 2.0) - 1e-9) << cell;
    }
    std::set<std::array<std::uint32_t, 3>> unique;
    std::size_t outward = 0;
    for (const auto& t : m.triangles) {
      EXPECT_TRUE(t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
      for (std::uint32_t i : t) EXPECT_LT(i, m.vertices.size());
      auto r = t;
      while (r[0] > r[1] || r[0] > r[2]) r = {r[1], r[2], r[0]};
      EXPECT_TRUE(unique.insert(r).second) << "repeated triangle";
      const Eigen::Vector3d mid = (m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]) / 3;
      if (Normal(m, t).dot(mid - centre) > 0.0) ++outward;
    }
    // Clustering keeps the winding of almost every triangle while cells are small against
    // the curvature radius (here up to r/4; the few it folds are slivers near the poles);
    // coarser cells fold more.
    if (cell <= 0.5) {
      EXPECT_GE(outward, 0.99 * m.triangles.size()) << cell;
    } else {
      EXPECT_GE(outward, 0.9 * m.triangles.size()) << cell;
    }
    // Deterministic.
    const TriangleMesh again = ClusterVertices(sphere, cell);
    EXPECT_EQ(again.vertices, m.vertices);
    EXPECT_EQ(again.triangles, m.triangles);
  }
  // A cell much finer than the tessellation keeps every triangle.
  EXPECT_EQ(ClusterVertices(sphere, 1e-4).triangles.size(), sphere.triangles.size());
  EXPECT_THROW(ClusterVertices(sphere, 0.0), InputError);
}

// Reads .glb bytes back with Assimp's glTF 2 importer.
const aiScene* ReadBack(Assimp::Importer* importer, const std::string& glb) {
  const aiScene* s = importer->ReadFileFromMemory(glb.data(), glb.size(), 0, "glb");
  EXPECT_NE(s, nullptr) << importer->GetErrorString();
  return s;
}

const aiNode* Child(const aiNode* node, const std::string& name) {
  for (unsigned i = 0; i < node->mNumChildren; ++i) {
    if (name == node->mChildren[i]->mName.C_Str()) return node->mChildren[i];
  }
  return nullptr;
}

// The vertices of the mesh under the node called `name`, mapped back to W by the root's
// matrix (glTF y up to W z up).
std::vector<Eigen::Vector3d> PartVertices_W(const aiScene* s, const std::string& name,
                                            std::size_t* triangles) {
  const aiNode* root = s->mRootNode;
  // The importer may put its own node above ours.
  if (Child(root, "W") != nullptr) root = Child(root, "W");
  const aiNode* node = Child(root, name);
  EXPECT_NE(node, nullptr) << "no node " << name;
  if (node == nullptr || node->mNumMeshes != 1) return {};
  const aiMesh* m = s->mMeshes[node->mMeshes[0]];
  aiMatrix4x4 to_W = root->mTransformation;
  to_W.Inverse();
  std::vector<Eigen::Vector3d> out;
  for (unsigned i = 0; i < m->mNumVertices; ++i) {
    const aiVector3D gltf = root->mTransformation * m->mVertices[i];  // as a viewer sees it
    const aiVector3D w = to_W * gltf;
    out.emplace_back(w.x, w.y, w.z);
    // y up in glTF is z up in W.
    EXPECT_NEAR(gltf.y, w.z, 1e-4);
  }
  *triangles = m->mNumFaces;
  return out;
}

TEST(SceneToGlbTest, ReadsBackWithEveryPartInPlace) {
  Scene scene;
  scene.SetGroundPlane(true);
  const std::vector<Cylinder> cylinders = {
      {0.0, 0.0, 0.375, 0.0, 10.0}, {5.0, 1.0, 0.5, 0.0, 4.0}, {-3.0, 2.5, 0.2, 1.0, 3.0}};
  for (const auto& c : cylinders) scene.AddCylinder(c);
  Box box;
  box.X_WO.translation() = Eigen::Vector3d(8, -4, 1);
  box.half_extents_m = Eigen::Vector3d(1, 2, 1);
  scene.AddBox(box);
  const TriangleMesh sphere = Sphere(Eigen::Vector3d(-6, -6, 3), 1.5, 12, 24);
  scene.AddMesh(sphere);
  scene.Commit();

  GltfExportOptions options;
  options.cylinder_sides = 12;
  const std::string glb = SceneToGlb(scene, options);
  ASSERT_GT(glb.size(), 20u);
  EXPECT_EQ(glb.substr(0, 4), "glTF");
  std::uint32_t version = 0, length = 0;
  std::memcpy(&version, glb.data() + 4, 4);
  std::memcpy(&length, glb.data() + 8, 4);
  EXPECT_EQ(version, 2u);
  EXPECT_EQ(length, glb.size());

  Assimp::Importer importer;
  const aiScene* s = ReadBack(&importer, glb);
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->mNumMeshes, 4u);

  std::size_t n = 0;
  const auto cyl = PartVertices_W(s, "cylinders", &n);
  EXPECT_EQ(cyl.size(), cylinders.size() * (2 * 12 + 2));
  EXPECT_EQ(n, cylinders.size() * 4 * 12);
  // Each vertex is on (or on the axis of) one of the cylinders, within its height.
  for (const Eigen::Vector3d& v : cyl) {
    bool on_one = false;
    for (const auto& c : cylinders) {
      const double r = std::hypot(v.x() - c.x_m, v.y() - c.y_m);
      on_one |= (std::abs(r - c.radius_m) < 1e-5 || r < 1e-5) &&
                (std::abs(v.z() - c.z_min_m) < 1e-5 || std::abs(v.z() - c.z_max_m) < 1e-5);
    }
    EXPECT_TRUE(on_one) << v.transpose();
  }
  const auto boxes = PartVertices_W(s, "boxes", &n);
  EXPECT_EQ(boxes.size(), 8u);
  EXPECT_EQ(n, 12u);
  for (const Eigen::Vector3d& v : boxes) {
    EXPECT_NEAR(std::abs(v.x() - 8), 1.0, 1e-5);
    EXPECT_NEAR(std::abs(v.y() + 4), 2.0, 1e-5);
    EXPECT_NEAR(std::abs(v.z() - 1), 1.0, 1e-5);
  }
  const auto mesh = PartVertices_W(s, "mesh_0", &n);
  ASSERT_EQ(mesh.size(), sphere.vertices.size());
  EXPECT_EQ(n, sphere.triangles.size());
  for (std::size_t i = 0; i < mesh.size(); ++i) {
    EXPECT_LT((mesh[i] - sphere.vertices[i]).norm(), 1e-5);
  }
  const auto ground = PartVertices_W(s, "ground", &n);
  EXPECT_EQ(ground.size(), 4u);
  EXPECT_EQ(n, 2u);
  for (const Eigen::Vector3d& v : ground) {
    EXPECT_NEAR(v.z(), 0.0, 1e-9);
    // The scene's bounds grown by the 10 m margin.
    EXPECT_TRUE(std::abs(v.x() - (-7.5 - 10)) < 1e-4 || std::abs(v.x() - (9 + 10)) < 1e-4) << v.x();
  }
  // One material per part, named like it (the importer may add a default one).
  std::set<std::string> materials;
  for (unsigned i = 0; i < s->mNumMaterials; ++i) {
    aiString name;
    s->mMaterials[i]->Get(AI_MATKEY_NAME, name);
    materials.insert(name.C_Str());
  }
  for (const char* part : {"ground", "cylinders", "boxes", "mesh_0"}) {
    EXPECT_EQ(materials.count(part), 1u) << part;
  }
}

TEST(SceneToGlbTest, DecimatedMeshesAndAForest) {
  SceneOptions options;
  const SceneInstance forest = MakeScene("forest", options, 1);
  Assimp::Importer importer;
  std::size_t n = 0;
  {
    const std::string glb = SceneToGlb(forest.scene);
    const aiScene* s = ReadBack(&importer, glb);
    ASSERT_NE(s, nullptr);
    const auto v = PartVertices_W(s, "cylinders", &n);
    EXPECT_EQ(v.size(), forest.scene.cylinders().size() * (2 * 16 + 2));
    EXPECT_EQ(s->mNumMeshes, 2u);  // ground and trunks
  }
  Scene scene;
  scene.SetGroundPlane(false);
  const TriangleMesh sphere = Sphere(Eigen::Vector3d(0, 0, 3), 2.0, 60, 120);
  scene.AddMesh(sphere);
  GltfExportOptions decimate;
  decimate.mesh_cluster_m = 0.5;
  const std::string glb = SceneToGlb(scene, decimate);
  const aiScene* s = ReadBack(&importer, glb);
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->mNumMeshes, 1u);
  PartVertices_W(s, "mesh_0", &n);
  EXPECT_EQ(n, ClusterVertices(sphere, 0.5).triangles.size());
  EXPECT_LT(n, sphere.triangles.size() / 4);
  EXPECT_LT(glb.size(), SceneToGlb(scene).size() / 4);
}

TEST(SceneToGlbTest, EmptySceneAndBadOptions) {
  Scene scene;
  scene.SetGroundPlane(false);
  Assimp::Importer importer;
  const std::string glb = SceneToGlb(scene);
  EXPECT_EQ(glb.substr(0, 4), "glTF");
  GltfExportOptions bad;
  bad.cylinder_sides = 2;
  EXPECT_THROW(SceneToGlb(scene, bad), InputError);
  bad = GltfExportOptions();
  bad.mesh_cluster_m = -1.0;
  EXPECT_THROW(SceneToGlb(scene, bad), InputError);
}

}  // namespace
}  // namespace arcnav
