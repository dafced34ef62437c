#pragma once
// A scene as binary glTF 2.0 (.glb), for looking at it: the replay page (`arcnav fly`'s
// replay.html), Blender, any glTF viewer. Assimp's "glb2" exporter writes an aiScene built
// from the Scene's geometry. The export is for display, not for simulation: cylinders become
// prisms, meshes may be decimated, the ground plane becomes a finite quad.
//
// Layout of the file: one root node "W" whose matrix rotates W (z up) into glTF's y-up axes
// (x_glTF = x_W, y_glTF = z_W, z_glTF = −y_W), so viewers show the scene upright; under it one
// node and one mesh per part, vertices in W metres, no normals (viewers shade flat):
//   "ground"     the ground plane z = 0 (when the scene has one) as a quad over ground_extent;
//   "cylinders"  every cylinder as a closed prism, merged into one mesh;
//   "boxes"      every box (12 triangles each), merged into one mesh;
//   "mesh_<i>"   the i-th mesh added with Scene::AddMesh, decimated when mesh_cluster_m > 0.
// Parts without geometry are left out. Each part has its own material, named like the part.

#include <string>

#include <Eigen/Geometry>

#include "arcnav/scene/scene.h"

namespace arcnav {

struct GltfExportOptions {
  /// Facets around each cylinder (>= 3). The prism's corners lie on the cylinder.
  int cylinder_sides = 16;
  /// > 0: meshes are decimated by vertex clustering on a grid of this cell [m]
  /// (ClusterVertices); 0 keeps every triangle.
  double mesh_cluster_m = 0.0;
  /// The x–y extent of the ground quad (z is ignored). Empty: the scene's bounds (or a 20 m
  /// square about the origin for a scene with no finite geometry) grown by ground_margin_m.
  Eigen::AlignedBox3d ground_extent;
  double ground_margin_m = 10.0;

  /// Throws InputError naming the field.
  void Validate() const;
};

/// The scene as .glb bytes. Pre-condition: none (a scene need not be committed). Throws
/// InputError on invalid options, std::runtime_error carrying Assimp's message when the
/// export fails.
std::string SceneToGlb(const Scene& scene, const GltfExportOptions& options = {});

/// Vertex clustering (Rossignac and Borrel 1993): the vertices in one cell of an axis-aligned
/// grid of `cell_m` (cells [k·cell, (k+1)·cell)) merge into their mean; triangles with two
/// corners in one cell are dropped, and a triangle repeated with the same winding is kept
/// once. Every output vertex lies in the cell of the input vertices it replaces, so within
/// cell_m·√3 of each of them. Almost every triangle keeps its winding while cells are small
/// against the surface's curvature radius (a quarter of it or less; slivers may fold over);
/// coarser cells fold more and close openings narrower than a cell. Deterministic (vertices are
/// numbered in order of first use). Throws InputError unless cell_m > 0.
TriangleMesh ClusterVertices(const TriangleMesh& mesh, double cell_m);

/// A closed prism standing for `cylinder`: `sides` vertical facets with their corners on the
/// cylinder's surface, and both caps. Triangles wound counter-clockwise seen from outside.
TriangleMesh CylinderPrism(const Cylinder& cylinder, int sides);

}  // namespace arcnav
