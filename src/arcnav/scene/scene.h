#pragma once
// Static scene geometry for the simulator (DESIGN §7): a ground plane, vertical cylinders,
// oriented boxes and triangle meshes, held once and served to both the ray-cast depth camera
// (Embree 3) and the ground-truth distance query used for collisions and clearance.
//
// Representation (all in the world frame W, z up, metres):
//  - ground plane z = 0 (optional), the solid half-space z <= 0 for distance purposes;
//  - cylinders: exact Embree user geometry (no tessellation), solid, with flat caps;
//  - capsules (thin rods: branches): exact Embree user geometry, solid, a segment swept by a
//    sphere;
//  - boxes: 12 triangles each for rendering (exact: faces are planar), solid for distance;
//  - meshes: triangles, treated as surfaces (unsigned distance, no inside).
// One Embree BVH holds cylinders, boxes and meshes (point queries); a second one boxes and
// meshes alone (the depth camera); the ground plane is analytic.
//
// Life cycle: add geometry, then `Commit()`; after that the Scene is immutable and every
// const method is safe to call from any number of threads at once (Embree's rtcIntersect*
// and rtcPointQuery on a committed scene are thread-safe, and the query state lives on the
// caller's stack). Adding geometry after Commit() throws. A Scene is movable, not copyable;
// the Embree device is one process-wide device shared by all scenes (reference counted),
// the Embree scene is owned by its Scene (RAII).

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace arcnav {

/// A vertical solid cylinder: axis parallel to z_W through (x_m, y_m), radius_m, spanning
/// z in [z_min_m, z_max_m].
struct Cylinder {
  double x_m = 0.0;
  double y_m = 0.0;
  double radius_m = 0.375;
  double z_min_m = 0.0;
  double z_max_m = 10.0;
};

/// A solid capsule: the points within radius_m of the segment from a_W to b_W (a cylinder of
/// any orientation with hemispherical ends): a branch (scene/forest.h).
struct Capsule {
  Eigen::Vector3d a_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_W = Eigen::Vector3d::UnitX();
  double radius_m = 0.02;
};

/// A solid box: centre and orientation X_WO of its frame O, half extents along O's axes.
/// An axis-aligned box has X_WO = a pure translation.
struct Box {
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  Eigen::Vector3d half_extents_m = Eigen::Vector3d::Constant(0.5);
};

/// A triangle soup in its own frame (metres). Indices refer to `vertices`.
struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
};

/// Reads an OBJ, PLY or STL file (anything Assimp reads) into one mesh, applying the file's
/// node transforms and triangulating polygons. Throws InputError naming the file when it
/// cannot be read, or holds no triangles.
TriangleMesh LoadMesh(const std::string& path);

/// The closest point to p on the triangle (a, b, c) (also correct for degenerate triangles).
Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c);

/// Distance from p_W to a solid cylinder (0 inside).
double DistanceToCylinder(const Cylinder& cyl, const Eigen::Vector3d& p_W);
/// Distance from p_W to a solid box (0 inside).
double DistanceToBox(const Box& box, const Eigen::Vector3d& p_W);
/// Distance from p_W to a solid capsule (0 inside).
double DistanceToCapsule(const Capsule& capsule, const Eigen::Vector3d& p_W);
/// The ray parameter t >= 0 of the first point o + t·dir on the capsule (dir need not be unit
/// length), 0 when o is inside, +infinity on a miss. Exact in double precision (the quadratic
/// of the infinite cylinder, then the sphere at the nearer end).
double RayCapsuleHit(const Capsule& capsule, const Eigen::Vector3d& o, const Eigen::Vector3d& dir);

class Scene {
 public:
  Scene();
  ~Scene();
  Scene(Scene&&) noexcept;
  Scene& operator=(Scene&&) noexcept;
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  // ---- Building (before Commit). Each throws InputError on non-finite or non-positive
  // sizes, and after Commit(). ----
  void SetGroundPlane(bool enabled);
  void AddCylinder(const Cylinder& cylinder);
  void AddBox(const Box& box);
  /// Throws InputError on a non-finite capsule or a non-positive radius.
  void AddCapsule(const Capsule& capsule);
  /// Adds `mesh` placed at X_WM (its vertices are expressed in M). Throws on an empty mesh
  /// or an index out of range.
  void AddMesh(const TriangleMesh& mesh,
               const Eigen::Isometry3d& X_WM = Eigen::Isometry3d::Identity());
  /// Builds the BVH. Idempotent.
  void Commit();

  // ---- Queries (after Commit; before it they throw InputError). Thread-safe. ----

  /// Exact Euclidean distance from p_W to the nearest occupied point: ground half-space
  /// z <= 0, solid cylinders, capsules and boxes (0 inside them), mesh surfaces. +infinity for a
  /// scene with no geometry. Cost ~1 µs (Embree point query over the BVH, not a scan).
  double DistanceToSurface(const Eigen::Vector3d& p_W) const;

  /// True when the closed ball of `radius_m` about p_W touches geometry
  /// (DistanceToSurface(p_W) <= radius_m).
  bool SphereIntersects(const Eigen::Vector3d& p_W, double radius_m) const;

  /// Bounding box of the finite geometry (cylinders, capsules, boxes, meshes); empty if none. The
  /// ground plane is unbounded and not included.
  Eigen::AlignedBox3d Bounds() const { return bounds_; }

  bool has_ground_plane() const { return ground_plane_; }
  bool committed() const { return committed_; }
  const std::vector<Cylinder>& cylinders() const { return cylinders_; }
  const std::vector<Box>& boxes() const { return boxes_; }
  const std::vector<Capsule>& capsules() const { return capsules_; }
  int mesh_count() const { return static_cast<int>(mesh_geoms_.size()); }
  std::size_t triangle_count() const;
  /// The meshes added with AddMesh, in W, in the order they were added (boxes excluded).
  std::vector<TriangleMesh> meshes_W() const;

  /// The committed Embree scene (an RTCScene) of all geometry: cylinders and capsules as exact
  /// user geometry, boxes and meshes as triangles. Throws before Commit().
  void* embree_scene() const;
  /// The committed Embree scene of the boxes and meshes alone, or nullptr when there are
  /// none; the depth camera traces these and renders cylinders, capsules and ground itself.
  void* embree_triangle_scene() const;

  /// Per-geometry data the Embree callbacks read (public for the implementation's callbacks;
  /// not part of the API).
  struct MeshGeom;

 private:
  void CheckNotCommitted(const char* what) const;
  void CheckCommitted(const char* what) const;

  bool ground_plane_ = true;
  bool committed_ = false;
  std::vector<Cylinder> cylinders_;
  std::vector<Box> boxes_;
  std::vector<Capsule> capsules_;
  std::vector<std::unique_ptr<MeshGeom>> mesh_geoms_;  // boxes' triangles and meshes
  std::vector<int> box_of_mesh_geom_;                  // box index, or -1 for a mesh
  Eigen::AlignedBox3d bounds_;
  std::shared_ptr<void> device_;  // RTCDevice, shared
  struct EmbreeScene;
  std::unique_ptr<EmbreeScene> embree_;
};

}  // namespace arcnav
