#include "arcnav/scene/scene_gltf.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <numbers>
#include <set>
#include <stdexcept>
#include <vector>

#include <assimp/material.h>
#include <assimp/scene.h>
#include <assimp/Exporter.hpp>

#include "arcnav/common/check.h"

namespace arcnav {

void GltfExportOptions::Validate() const {
  ARCNAV_THROW_UNLESS(cylinder_sides >= 3,
                      "gltf.cylinder_sides: " << cylinder_sides << " must be at least 3");
  ARCNAV_THROW_UNLESS(std::isfinite(mesh_cluster_m) && mesh_cluster_m >= 0.0,
                      "gltf.mesh_cluster_m: " << mesh_cluster_m << " must be >= 0 [m]");
  ARCNAV_THROW_UNLESS(std::isfinite(ground_margin_m) && ground_margin_m >= 0.0,
                      "gltf.ground_margin_m: " << ground_margin_m << " must be >= 0 [m]");
}

TriangleMesh ClusterVertices(const TriangleMesh& mesh, double cell_m) {
  ARCNAV_THROW_UNLESS(std::isfinite(cell_m) && cell_m > 0.0,
                      "ClusterVertices: cell_m = " << cell_m << " must be > 0 [m]");
  using Cell = std::array<std::int64_t, 3>;
  std::map<Cell, std::uint32_t> cell_index;
  std::vector<std::uint32_t> cell_of_vertex(mesh.vertices.size());
  std::vector<Eigen::Vector3d> sum;
  std::vector<int> count;
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d c = (mesh.vertices[i] / cell_m).array().floor();
    const Cell key{static_cast<std::int64_t>(c.x()), static_cast<std::int64_t>(c.y()),
                   static_cast<std::int64_t>(c.z())};
    const auto [it, inserted] = cell_index.try_emplace(key, static_cast<std::uint32_t>(sum.size()));
    if (inserted) {
      sum.push_back(Eigen::Vector3d::Zero());
      count.push_back(0);
    }
    cell_of_vertex[i] = it->second;
    sum[it->second] += mesh.vertices[i];
    ++count[it->second];
  }
  TriangleMesh out;
  std::vector<std::int64_t> output_of_cell(sum.size(), -1);
  auto output_vertex = [&](std::uint32_t cell) {
    if (output_of_cell[cell] < 0) {
      output_of_cell[cell] = static_cast<std::int64_t>(out.vertices.size());
      out.vertices.push_back(sum[cell] / count[cell]);
    }
    return static_cast<std::uint32_t>(output_of_cell[cell]);
  };
  std::set<std::array<std::uint32_t, 3>> kept;  // by cells, rotated to start at the lowest
  for (const auto& t : mesh.triangles) {
    std::array<std::uint32_t, 3> c{cell_of_vertex[t[0]], cell_of_vertex[t[1]],
                                   cell_of_vertex[t[2]]};
    if (c[0] == c[1] || c[1] == c[2] || c[0] == c[2]) continue;
    while (c[0] > c[1] || c[0] > c[2]) c = {c[1], c[2], c[0]};  // keeps the winding
    if (!kept.insert(c).second) continue;
    out.triangles.push_back({output_vertex(c[0]), output_vertex(c[1]), output_vertex(c[2])});
  }
  return out;
}

TriangleMesh CylinderPrism(const Cylinder& c, int sides) {
  ARCNAV_THROW_UNLESS(sides >= 3, "CylinderPrism: sides = " << sides << " must be at least 3");
  TriangleMesh m;
  const auto n = static_cast<std::uint32_t>(sides);
  for (std::uint32_t k = 0; k < n; ++k) {
    const double a = 2.0 * std::numbers::pi * k / n;
    const double x = c.x_m + c.radius_m * std::cos(a), y = c.y_m + c.radius_m * std::sin(a);
    m.vertices.emplace_back(x, y, c.z_min_m);  // 2k
    m.vertices.emplace_back(x, y, c.z_max_m);  // 2k + 1
  }
  const std::uint32_t bottom = 2 * n, top = 2 * n + 1;
  m.vertices.emplace_back(c.x_m, c.y_m, c.z_min_m);
  m.vertices.emplace_back(c.x_m, c.y_m, c.z_max_m);
  for (std::uint32_t k = 0; k < n; ++k) {
    const std::uint32_t j = (k + 1) % n;
    m.triangles.push_back({2 * k, 2 * j, 2 * j + 1});
    m.triangles.push_back({2 * k, 2 * j + 1, 2 * k + 1});
    m.triangles.push_back({top, 2 * k + 1, 2 * j + 1});
    m.triangles.push_back({bottom, 2 * j, 2 * k});
  }
  return m;
}

namespace {

void Append(const TriangleMesh& part, TriangleMesh* all) {
  const auto base = static_cast<std::uint32_t>(all->vertices.size());
  all->vertices.insert(all->vertices.end(), part.vertices.begin(), part.vertices.end());
  for (const auto& t : part.triangles)
    all->triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
}

TriangleMesh BoxMesh(const Box& box) {
  TriangleMesh m;
  const Eigen::Vector3d& h = box.half_extents_m;
  for (int k = 0; k < 8; ++k) {
    m.vertices.push_back(box.X_WO * Eigen::Vector3d((k & 1) ? h.x() : -h.x(),
                                                    (k & 2) ? h.y() : -h.y(),
                                                    (k & 4) ? h.z() : -h.z()));
  }
  // Corners indexed by bits (x, y, z); counter-clockwise seen from outside.
  m.triangles = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                 {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  return m;
}

struct Part {
  std::string name;
  TriangleMesh mesh;
  aiColor4D colour;
};

aiMesh* ToAiMesh(const Part& part, unsigned material) {
  auto* m = new aiMesh();
  m->mName = aiString(part.name);
  m->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  m->mMaterialIndex = material;
  m->mNumVertices = static_cast<unsigned>(part.mesh.vertices.size());
  m->mVertices = new aiVector3D[m->mNumVertices];
  for (unsigned i = 0; i < m->mNumVertices; ++i) {
    const Eigen::Vector3d& v = part.mesh.vertices[i];
    m->mVertices[i] = aiVector3D(static_cast<ai_real>(v.x()), static_cast<ai_real>(v.y()),
                                 static_cast<ai_real>(v.z()));
  }
  m->mNumFaces = static_cast<unsigned>(part.mesh.triangles.size());
  m->mFaces = new aiFace[m->mNumFaces];
  for (unsigned f = 0; f < m->mNumFaces; ++f) {
    m->mFaces[f].mNumIndices = 3;
    m->mFaces[f].mIndices = new unsigned[3];
    for (int k = 0; k < 3; ++k) m->mFaces[f].mIndices[k] = part.mesh.triangles[f][k];
  }
  return m;
}

aiMaterial* ToAiMaterial(const Part& part) {
  auto* mat = new aiMaterial();
  const aiString name(part.name);
  mat->AddProperty(&name, AI_MATKEY_NAME);
  mat->AddProperty(&part.colour, 1, AI_MATKEY_BASE_COLOR);
  const aiColor3D diffuse(part.colour.r, part.colour.g, part.colour.b);
  mat->AddProperty(&diffuse, 1, AI_MATKEY_COLOR_DIFFUSE);
  const float metallic = 0.0f, roughness = 0.9f;
  mat->AddProperty(&metallic, 1, AI_MATKEY_METALLIC_FACTOR);
  mat->AddProperty(&roughness, 1, AI_MATKEY_ROUGHNESS_FACTOR);
  return mat;
}

}  // namespace

std::string SceneToGlb(const Scene& scene, const GltfExportOptions& options) {
  options.Validate();
  std::vector<Part> parts;
  if (scene.has_ground_plane()) {
    Eigen::AlignedBox3d extent = options.ground_extent;
    if (extent.isEmpty()) {
      extent = scene.Bounds();
      if (extent.isEmpty())
        extent = Eigen::AlignedBox3d(Eigen::Vector3d(-10, -10, 0), Eigen::Vector3d(10, 10, 0));
      extent.min().head<2>().array() -= options.ground_margin_m;
      extent.max().head<2>().array() += options.ground_margin_m;
    }
    Part ground{"ground", {}, aiColor4D(0.55f, 0.57f, 0.50f, 1.0f)};
    const Eigen::Vector2d lo = extent.min().head<2>(), hi = extent.max().head<2>();
    ground.mesh.vertices = {
        {lo.x(), lo.y(), 0.0}, {hi.x(), lo.y(), 0.0}, {hi.x(), hi.y(), 0.0}, {lo.x(), hi.y(), 0.0}};
    ground.mesh.triangles = {{0, 1, 2}, {0, 2, 3}};  // facing +z
    parts.push_back(std::move(ground));
  }
  if (!scene.cylinders().empty()) {
    Part cylinders{"cylinders", {}, aiColor4D(0.45f, 0.33f, 0.22f, 1.0f)};
    for (const Cylinder& c : scene.cylinders()) {
      Append(CylinderPrism(c, options.cylinder_sides), &cylinders.mesh);
    }
    parts.push_back(std::move(cylinders));
  }
  if (!scene.boxes().empty()) {
    Part boxes{"boxes", {}, aiColor4D(0.62f, 0.62f, 0.66f, 1.0f)};
    for (const Box& b : scene.boxes()) Append(BoxMesh(b), &boxes.mesh);
    parts.push_back(std::move(boxes));
  }
  const std::vector<TriangleMesh> meshes = scene.meshes_W();
  for (std::size_t i = 0; i < meshes.size(); ++i) {
    Part part{"mesh_" + std::to_string(i),
              options.mesh_cluster_m > 0.0 ? ClusterVertices(meshes[i], options.mesh_cluster_m)
                                           : meshes[i],
              aiColor4D(0.60f, 0.56f, 0.50f, 1.0f)};
    if (!part.mesh.triangles.empty()) parts.push_back(std::move(part));
  }

  // aiScene's destructor frees its meshes, materials and nodes.
  auto ai = std::make_unique<aiScene>();
  ai->mRootNode = new aiNode("W");
  // W (z up) to glTF (y up): x -> x, z -> y, y -> -z.
  ai->mRootNode->mTransformation = aiMatrix4x4(1, 0, 0, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 0, 0, 1);
  if (parts.empty()) {
    // glTF needs no mesh, but Assimp's exporter needs a material.
    ai->mNumMaterials = 1;
    ai->mMaterials = new aiMaterial* [1] { ToAiMaterial({"empty", {}, aiColor4D(1, 1, 1, 1)}) };
  } else {
    const auto n = static_cast<unsigned>(parts.size());
    ai->mNumMeshes = ai->mNumMaterials = n;
    ai->mMeshes = new aiMesh*[n];
    ai->mMaterials = new aiMaterial*[n];
    ai->mRootNode->mNumChildren = n;
    ai->mRootNode->mChildren = new aiNode*[n];
    for (unsigned i = 0; i < n; ++i) {
      ai->mMeshes[i] = ToAiMesh(parts[i], i);
      ai->mMaterials[i] = ToAiMaterial(parts[i]);
      auto* node = new aiNode(parts[i].name);
      node->mParent = ai->mRootNode;
      node->mNumMeshes = 1;
      node->mMeshes = new unsigned[1]{i};
      ai->mRootNode->mChildren[i] = node;
    }
  }
  Assimp::Exporter exporter;
  const aiExportDataBlob* blob = exporter.ExportToBlob(ai.get(), "glb2");
  if (blob == nullptr) {
    throw std::runtime_error(std::string("SceneToGlb: Assimp's glb2 exporter failed: ") +
                             exporter.GetErrorString());
  }
  return std::string(static_cast<const char*>(blob->data), blob->size);
}

}  // namespace arcnav
