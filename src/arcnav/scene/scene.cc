#include "arcnav/scene/scene.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <mutex>
#include <stdexcept>

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <embree3/rtcore.h>
#include <assimp/Importer.hpp>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {

struct Scene::MeshGeom {
  std::vector<Eigen::Vector3d> vertices_W;
  std::vector<std::array<std::uint32_t, 3>> triangles;
};

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// One Embree device for the process: devices own thread pools and are thread-safe, so
// per-scene devices would only cost start-up time and threads.
std::shared_ptr<void> SharedDevice() {
  static std::mutex mutex;
  static std::weak_ptr<void> weak;
  std::lock_guard<std::mutex> lock(mutex);
  std::shared_ptr<void> device = weak.lock();
  if (!device) {
    RTCDevice d = rtcNewDevice("threads=1");
    if (d == nullptr) throw std::runtime_error("Embree: rtcNewDevice failed");
    device = std::shared_ptr<void>(d, [](void* p) { rtcReleaseDevice(static_cast<RTCDevice>(p)); });
    weak = device;
  }
  return device;
}

// Cylinder data laid out for the intersection callback.
struct CylinderPrim {
  double cx, cy, r2, z0, z1;
};

void CylinderBounds(const RTCBoundsFunctionArguments* args) {
  const auto* c = static_cast<const CylinderPrim*>(args->geometryUserPtr) + args->primID;
  const double r = std::sqrt(c->r2);
  RTCBounds* b = args->bounds_o;
  b->lower_x = static_cast<float>(c->cx - r);
  b->lower_y = static_cast<float>(c->cy - r);
  b->lower_z = static_cast<float>(c->z0);
  b->upper_x = static_cast<float>(c->cx + r);
  b->upper_y = static_cast<float>(c->cy + r);
  b->upper_z = static_cast<float>(c->z1);
  // Float rounding must never shrink the box below the exact surface.
  b->lower_x = std::nextafter(b->lower_x, -INFINITY);
  b->lower_y = std::nextafter(b->lower_y, -INFINITY);
  b->lower_z = std::nextafter(b->lower_z, -INFINITY);
  b->upper_x = std::nextafter(b->upper_x, INFINITY);
  b->upper_y = std::nextafter(b->upper_y, INFINITY);
  b->upper_z = std::nextafter(b->upper_z, INFINITY);
}

// Exact ray / closed vertical cylinder: the nearest of the side (both roots, so a ray from
// inside sees the wall) and the two caps within [tnear, tfar). Returns +inf on a miss.
double CylinderRayHit(const CylinderPrim& c, double ox, double oy, double oz, double dx, double dy,
                      double dz, double tnear, double tfar, float* ng) {
  ox -= c.cx;
  oy -= c.cy;
  double best = tfar;
  bool found = false;
  const double a = dx * dx + dy * dy;
  if (a > 1e-18) {
    const double b = ox * dx + oy * dy;
    const double cc = ox * ox + oy * oy - c.r2;
    const double disc = b * b - a * cc;
    if (disc >= 0.0) {
      const double sq = std::sqrt(disc);
      for (const double t : {(-b - sq) / a, (-b + sq) / a}) {
        const double z = oz + t * dz;
        if (t >= tnear && t < best && z >= c.z0 && z <= c.z1) {
          best = t;
          found = true;
          ng[0] = static_cast<float>(ox + t * dx);
          ng[1] = static_cast<float>(oy + t * dy);
          ng[2] = 0.0f;
          break;
        }
      }
    }
  }
  if (std::abs(dz) > 1e-18) {
    for (const double zc : {c.z0, c.z1}) {
      const double t = (zc - oz) / dz;
      if (t >= tnear && t < best) {
        const double x = ox + t * dx, y = oy + t * dy;
        if (x * x + y * y <= c.r2) {
          best = t;
          found = true;
          ng[0] = 0.0f;
          ng[1] = 0.0f;
          ng[2] = zc == c.z1 ? 1.0f : -1.0f;
        }
      }
    }
  }
  return found ? best : kInf;
}

void CylinderIntersect(const RTCIntersectFunctionNArguments* args) {
  const auto& c = static_cast<const CylinderPrim*>(args->geometryUserPtr)[args->primID];
  const unsigned n = args->N;
  RTCRayN* ray = RTCRayHitN_RayN(args->rayhit, n);
  RTCHitN* hit = RTCRayHitN_HitN(args->rayhit, n);
  for (unsigned i = 0; i < n; ++i) {
    if (args->valid[i] != -1) continue;
    float ng[3];
    const double t = CylinderRayHit(c, RTCRayN_org_x(ray, n, i), RTCRayN_org_y(ray, n, i),
                                    RTCRayN_org_z(ray, n, i), RTCRayN_dir_x(ray, n, i),
                                    RTCRayN_dir_y(ray, n, i), RTCRayN_dir_z(ray, n, i),
                                    RTCRayN_tnear(ray, n, i), RTCRayN_tfar(ray, n, i), ng);
    if (std::isinf(t)) continue;
    RTCRayN_tfar(ray, n, i) = static_cast<float>(t);
    RTCHitN_Ng_x(hit, n, i) = ng[0];
    RTCHitN_Ng_y(hit, n, i) = ng[1];
    RTCHitN_Ng_z(hit, n, i) = ng[2];
    RTCHitN_u(hit, n, i) = 0.0f;
    RTCHitN_v(hit, n, i) = 0.0f;
    RTCHitN_primID(hit, n, i) = args->primID;
    RTCHitN_geomID(hit, n, i) = args->geomID;
    RTCHitN_instID(hit, n, i, 0) = args->context->instID[0];
  }
}

// Neither is used by the depth camera (it renders cylinders itself); they keep embree_scene()
// a complete scene for rtcIntersect* / rtcOccluded*.
void CylinderOccluded(const RTCOccludedFunctionNArguments* args) {
  const auto& c = static_cast<const CylinderPrim*>(args->geometryUserPtr)[args->primID];
  const unsigned n = args->N;
  RTCRayN* ray = args->ray;
  for (unsigned i = 0; i < n; ++i) {
    if (args->valid[i] != -1) continue;
    float ng[3];
    const double t = CylinderRayHit(c, RTCRayN_org_x(ray, n, i), RTCRayN_org_y(ray, n, i),
                                    RTCRayN_org_z(ray, n, i), RTCRayN_dir_x(ray, n, i),
                                    RTCRayN_dir_y(ray, n, i), RTCRayN_dir_z(ray, n, i),
                                    RTCRayN_tnear(ray, n, i), RTCRayN_tfar(ray, n, i), ng);
    if (!std::isinf(t)) RTCRayN_tfar(ray, n, i) = -INFINITY;
  }
}

// Capsules: the same three callbacks, on RayCapsuleHit.
void CapsuleBounds(const RTCBoundsFunctionArguments* args) {
  const auto& c = static_cast<const Capsule*>(args->geometryUserPtr)[args->primID];
  const Eigen::Vector3d lo = c.a_W.cwiseMin(c.b_W).array() - c.radius_m;
  const Eigen::Vector3d hi = c.a_W.cwiseMax(c.b_W).array() + c.radius_m;
  RTCBounds* b = args->bounds_o;
  b->lower_x = std::nextafter(static_cast<float>(lo.x()), -INFINITY);
  b->lower_y = std::nextafter(static_cast<float>(lo.y()), -INFINITY);
  b->lower_z = std::nextafter(static_cast<float>(lo.z()), -INFINITY);
  b->upper_x = std::nextafter(static_cast<float>(hi.x()), INFINITY);
  b->upper_y = std::nextafter(static_cast<float>(hi.y()), INFINITY);
  b->upper_z = std::nextafter(static_cast<float>(hi.z()), INFINITY);
}

// The hit of ray i of a packet in [tnear, tfar), or +inf.
double CapsuleHitInRange(const Capsule& c, RTCRayN* ray, unsigned n, unsigned i) {
  const Eigen::Vector3d o(RTCRayN_org_x(ray, n, i), RTCRayN_org_y(ray, n, i),
                          RTCRayN_org_z(ray, n, i));
  const Eigen::Vector3d d(RTCRayN_dir_x(ray, n, i), RTCRayN_dir_y(ray, n, i),
                          RTCRayN_dir_z(ray, n, i));
  const double t = RayCapsuleHit(c, o, d);
  return (t >= RTCRayN_tnear(ray, n, i) && t < RTCRayN_tfar(ray, n, i)) ? t : kInf;
}

void CapsuleIntersect(const RTCIntersectFunctionNArguments* args) {
  const auto& c = static_cast<const Capsule*>(args->geometryUserPtr)[args->primID];
  const unsigned n = args->N;
  RTCRayN* ray = RTCRayHitN_RayN(args->rayhit, n);
  RTCHitN* hit = RTCRayHitN_HitN(args->rayhit, n);
  for (unsigned i = 0; i < n; ++i) {
    if (args->valid[i] != -1) continue;
    const double t = CapsuleHitInRange(c, ray, n, i);
    if (std::isinf(t)) continue;
    const Eigen::Vector3d p(RTCRayN_org_x(ray, n, i) + t * RTCRayN_dir_x(ray, n, i),
                            RTCRayN_org_y(ray, n, i) + t * RTCRayN_dir_y(ray, n, i),
                            RTCRayN_org_z(ray, n, i) + t * RTCRayN_dir_z(ray, n, i));
    const Eigen::Vector3d ab = c.b_W - c.a_W;
    const double s = std::clamp((p - c.a_W).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
    const Eigen::Vector3d ng = p - (c.a_W + s * ab);
    RTCRayN_tfar(ray, n, i) = static_cast<float>(t);
    RTCHitN_Ng_x(hit, n, i) = static_cast<float>(ng.x());
    RTCHitN_Ng_y(hit, n, i) = static_cast<float>(ng.y());
    RTCHitN_Ng_z(hit, n, i) = static_cast<float>(ng.z());
    RTCHitN_u(hit, n, i) = 0.0f;
    RTCHitN_v(hit, n, i) = 0.0f;
    RTCHitN_primID(hit, n, i) = args->primID;
    RTCHitN_geomID(hit, n, i) = args->geomID;
    RTCHitN_instID(hit, n, i, 0) = args->context->instID[0];
  }
}

void CapsuleOccluded(const RTCOccludedFunctionNArguments* args) {
  const auto& c = static_cast<const Capsule*>(args->geometryUserPtr)[args->primID];
  const unsigned n = args->N;
  for (unsigned i = 0; i < n; ++i) {
    if (args->valid[i] != -1) continue;
    if (!std::isinf(CapsuleHitInRange(c, args->ray, n, i)))
      RTCRayN_tfar(args->ray, n, i) = -INFINITY;
  }
}

// Kinds of Embree geometry in the point-query scene (EmbreeScene::kind_of_geom); >= 0: the
// index of a mesh geometry (a box's triangles or a mesh).
constexpr int kCylinderGeometry = -1;
constexpr int kCapsuleGeometry = -2;

struct QueryState {
  const Scene* scene;
  const std::vector<int>* kind_of_geom;  // kCylinderGeometry, kCapsuleGeometry or a mesh index
  const std::vector<const Scene::MeshGeom*>* meshes;
  const std::vector<int>* box_of_mesh;
  Eigen::Vector3d p_W;
  double best;
};

}  // namespace

struct Scene::EmbreeScene {
  RTCScene scene = nullptr;      // everything: point queries and whole-scene rendering
  RTCScene tri_scene = nullptr;  // boxes and meshes only, for the depth camera
  std::vector<CylinderPrim> cylinder_prims;
  std::vector<Capsule> capsule_prims;  // a stable copy for the callbacks
  std::vector<int> kind_of_geom;
  std::vector<const MeshGeom*> mesh_ptrs;
  ~EmbreeScene() {
    if (scene != nullptr) rtcReleaseScene(scene);
    if (tri_scene != nullptr) rtcReleaseScene(tri_scene);
  }
};

namespace {

bool PointQueryCallback(RTCPointQueryFunctionArguments* args) {
  auto* s = static_cast<QueryState*>(args->userPtr);
  const int kind = (*s->kind_of_geom)[args->geomID];
  double d;
  if (kind == kCylinderGeometry) {
    d = DistanceToCylinder(s->scene->cylinders()[args->primID], s->p_W);
  } else if (kind == kCapsuleGeometry) {
    d = DistanceToCapsule(s->scene->capsules()[args->primID], s->p_W);
  } else if (const int box = (*s->box_of_mesh)[kind]; box >= 0) {
    d = DistanceToBox(s->scene->boxes()[box], s->p_W);
  } else {
    const Scene::MeshGeom& m = *(*s->meshes)[kind];
    const auto& tri = m.triangles[args->primID];
    d = (ClosestPointOnTriangle(s->p_W, m.vertices_W[tri[0]], m.vertices_W[tri[1]],
                                m.vertices_W[tri[2]]) -
         s->p_W)
            .norm();
  }
  if (d < s->best) {
    s->best = d;
    // The BVH culls in float; pad the radius so rounding never drops the true nearest.
    args->query->radius = static_cast<float>(d + 1e-4 + 1e-6 * s->p_W.cwiseAbs().maxCoeff());
    return true;
  }
  return false;
}

void CheckFiniteVector(const std::string& name, const Eigen::Vector3d& v) {
  ARCNAV_THROW_UNLESS(v.allFinite(), name << ": must be finite");
}

}  // namespace

Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  // Voronoi-region walk (Ericson, Real-Time Collision Detection §5.1.5).
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    const double den = d1 - d3;
    return den > 0.0 ? Eigen::Vector3d(a + (d1 / den) * ab) : a;
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    const double den = d2 - d6;
    return den > 0.0 ? Eigen::Vector3d(a + (d2 / den) * ac) : a;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    const double den = (d4 - d3) + (d5 - d6);
    return den > 0.0 ? Eigen::Vector3d(b + ((d4 - d3) / den) * (c - b)) : b;
  }
  const double sum = va + vb + vc;
  if (!(sum > 0.0)) {
    // Degenerate (collinear) triangle: the nearest of its three edges.
    Eigen::Vector3d best = a;
    double best_d = (p - a).squaredNorm();
    const std::array<std::pair<Eigen::Vector3d, Eigen::Vector3d>, 3> edges{
        {{a, b}, {b, c}, {c, a}}};
    for (const auto& [e0, e1] : edges) {
      const Eigen::Vector3d e = e1 - e0;
      const double len2 = e.squaredNorm();
      const double t = len2 > 0.0 ? std::clamp((p - e0).dot(e) / len2, 0.0, 1.0) : 0.0;
      const Eigen::Vector3d q = e0 + t * e;
      if ((p - q).squaredNorm() < best_d) {
        best_d = (p - q).squaredNorm();
        best = q;
      }
    }
    return best;
  }
  const double v = vb / sum, w = vc / sum;
  return a + v * ab + w * ac;
}

double DistanceToCylinder(const Cylinder& cyl, const Eigen::Vector3d& p_W) {
  const double dr = std::hypot(p_W.x() - cyl.x_m, p_W.y() - cyl.y_m) - cyl.radius_m;
  const double dz = std::max(cyl.z_min_m - p_W.z(), p_W.z() - cyl.z_max_m);
  if (dr <= 0.0 && dz <= 0.0) return 0.0;
  return std::hypot(std::max(dr, 0.0), std::max(dz, 0.0));
}

double DistanceToBox(const Box& box, const Eigen::Vector3d& p_W) {
  const Eigen::Vector3d q = box.X_WO.inverse() * p_W;
  const Eigen::Vector3d d = q.cwiseAbs() - box.half_extents_m;
  return d.cwiseMax(0.0).norm();
}

double DistanceToCapsule(const Capsule& c, const Eigen::Vector3d& p_W) {
  const Eigen::Vector3d ab = c.b_W - c.a_W;
  const double len2 = ab.squaredNorm();
  const double s = len2 > 0.0 ? std::clamp((p_W - c.a_W).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return std::max((p_W - (c.a_W + s * ab)).norm() - c.radius_m, 0.0);
}

double RayCapsuleHit(const Capsule& c, const Eigen::Vector3d& o, const Eigen::Vector3d& dir) {
  // Quílez's ray–capsule intersection, for a direction of any length.
  if (DistanceToCapsule(c, o) == 0.0) return 0.0;
  const Eigen::Vector3d ba = c.b_W - c.a_W, oa = o - c.a_W;
  const double r2 = c.radius_m * c.radius_m;
  const double baba = ba.dot(ba), bard = ba.dot(dir), baoa = ba.dot(oa);
  const double dd = dir.dot(dir), rdoa = dir.dot(oa), oaoa = oa.dot(oa);
  const double qa = baba * dd - bard * bard;
  const double qb = baba * rdoa - baoa * bard;
  const double qc = baba * oaoa - baoa * baoa - r2 * baba;
  double y = 0.0;
  if (qa > 1e-12 * baba * dd) {
    const double h = qb * qb - qa * qc;
    if (h < 0.0) return kInf;  // misses the infinite cylinder that holds the capsule
    const double t = (-qb - std::sqrt(h)) / qa;
    y = baoa + t * bard;
    if (y > 0.0 && y < baba) return t >= 0.0 ? t : kInf;
  } else {
    y = bard > 0.0 ? -1.0 : baba + 1.0;  // along the axis: the end it meets first
  }
  // The sphere at the end the cylinder's hit lies beyond.
  const Eigen::Vector3d oc = y <= 0.0 ? oa : Eigen::Vector3d(o - c.b_W);
  const double b = dir.dot(oc), cc = oc.dot(oc) - r2;
  const double h = b * b - dd * cc;
  if (h < 0.0) return kInf;
  const double t = (-b - std::sqrt(h)) / dd;
  return t >= 0.0 ? t : kInf;
}

TriangleMesh LoadMesh(const std::string& path) {
  ARCNAV_THROW_UNLESS(std::filesystem::is_regular_file(path),
                      "mesh '" << path << "': file not found");
  Assimp::Importer importer;
  const aiScene* ai = importer.ReadFile(
      path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType);
  ARCNAV_THROW_UNLESS(ai != nullptr && ai->mRootNode != nullptr,
                      "mesh '" << path << "': cannot read (" << importer.GetErrorString() << ")");
  TriangleMesh mesh;
  // Walk the node tree so that meshes placed by node transforms land where the file says.
  std::vector<std::pair<const aiNode*, aiMatrix4x4>> stack{{ai->mRootNode, aiMatrix4x4()}};
  while (!stack.empty()) {
    auto [node, parent] = stack.back();
    stack.pop_back();
    const aiMatrix4x4 T = parent * node->mTransformation;
    for (unsigned k = 0; k < node->mNumMeshes; ++k) {
      const aiMesh* m = ai->mMeshes[node->mMeshes[k]];
      const auto base = static_cast<std::uint32_t>(mesh.vertices.size());
      for (unsigned v = 0; v < m->mNumVertices; ++v) {
        const aiVector3D p = T * m->mVertices[v];
        mesh.vertices.emplace_back(p.x, p.y, p.z);
      }
      for (unsigned f = 0; f < m->mNumFaces; ++f) {
        const aiFace& face = m->mFaces[f];
        if (face.mNumIndices != 3) continue;  // points and lines carry no surface
        mesh.triangles.push_back(
            {base + face.mIndices[0], base + face.mIndices[1], base + face.mIndices[2]});
      }
    }
    for (unsigned c = 0; c < node->mNumChildren; ++c) stack.emplace_back(node->mChildren[c], T);
  }
  ARCNAV_THROW_UNLESS(!mesh.triangles.empty(), "mesh '" << path << "': holds no triangles");
  for (const auto& v : mesh.vertices) {
    ARCNAV_THROW_UNLESS(v.allFinite(), "mesh '" << path << "': non-finite vertex");
  }
  return mesh;
}

Scene::Scene() : device_(SharedDevice()), embree_(std::make_unique<EmbreeScene>()) {}
Scene::~Scene() = default;
Scene::Scene(Scene&&) noexcept = default;
Scene& Scene::operator=(Scene&&) noexcept = default;

void Scene::CheckNotCommitted(const char* what) const {
  ARCNAV_THROW_UNLESS(!committed_, "Scene::" << what << ": the scene is already committed");
}
void Scene::CheckCommitted(const char* what) const {
  ARCNAV_THROW_UNLESS(committed_ && embree_ != nullptr,
                      "Scene::" << what << ": call Commit() first");
}

void Scene::SetGroundPlane(bool enabled) {
  CheckNotCommitted("SetGroundPlane");
  ground_plane_ = enabled;
}

void Scene::AddCylinder(const Cylinder& c) {
  CheckNotCommitted("AddCylinder");
  CheckFinite("cylinder.x_m", c.x_m);
  CheckFinite("cylinder.y_m", c.y_m);
  CheckPositive("cylinder.radius_m", c.radius_m);
  CheckFinite("cylinder.z_min_m", c.z_min_m);
  CheckFinite("cylinder.z_max_m", c.z_max_m);
  ARCNAV_THROW_UNLESS(c.z_max_m > c.z_min_m, "cylinder.z_max_m must exceed z_min_m");
  cylinders_.push_back(c);
  bounds_.extend(Eigen::Vector3d(c.x_m - c.radius_m, c.y_m - c.radius_m, c.z_min_m));
  bounds_.extend(Eigen::Vector3d(c.x_m + c.radius_m, c.y_m + c.radius_m, c.z_max_m));
}

void Scene::AddCapsule(const Capsule& c) {
  CheckNotCommitted("AddCapsule");
  CheckFiniteVector("capsule.a_W", c.a_W);
  CheckFiniteVector("capsule.b_W", c.b_W);
  CheckPositive("capsule.radius_m", c.radius_m);
  capsules_.push_back(c);
  bounds_.extend(Eigen::Vector3d(c.a_W.cwiseMin(c.b_W).array() - c.radius_m));
  bounds_.extend(Eigen::Vector3d(c.a_W.cwiseMax(c.b_W).array() + c.radius_m));
}

void Scene::AddBox(const Box& box) {
  CheckNotCommitted("AddBox");
  ARCNAV_THROW_UNLESS(box.X_WO.matrix().allFinite(), "box.X_WO: must be finite");
  const Eigen::Matrix3d R = box.X_WO.linear();
  ARCNAV_THROW_UNLESS(
      (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-6 && R.determinant() > 0.0,
      "box.X_WO: rotation is not orthonormal");
  for (int i = 0; i < 3; ++i) CheckPositive("box.half_extents_m", box.half_extents_m[i]);
  auto geom = std::make_unique<MeshGeom>();
  const Eigen::Vector3d& h = box.half_extents_m;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d q((k & 1) ? h.x() : -h.x(), (k & 2) ? h.y() : -h.y(),
                            (k & 4) ? h.z() : -h.z());
    geom->vertices_W.push_back(box.X_WO * q);
    bounds_.extend(geom->vertices_W.back());
  }
  // Two triangles per face, corners indexed by bits (x, y, z).
  geom->triangles = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                     {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
  boxes_.push_back(box);
  mesh_geoms_.push_back(std::move(geom));
  box_of_mesh_geom_.push_back(static_cast<int>(boxes_.size()) - 1);
}

void Scene::AddMesh(const TriangleMesh& mesh, const Eigen::Isometry3d& X_WM) {
  CheckNotCommitted("AddMesh");
  ARCNAV_THROW_UNLESS(!mesh.triangles.empty(), "Scene::AddMesh: the mesh has no triangles");
  ARCNAV_THROW_UNLESS(X_WM.matrix().allFinite(), "Scene::AddMesh: X_WM must be finite");
  auto geom = std::make_unique<MeshGeom>();
  geom->vertices_W.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices) {
    CheckFiniteVector("mesh vertex", v);
    geom->vertices_W.push_back(X_WM * v);
  }
  for (const auto& t : mesh.triangles) {
    for (std::uint32_t i : t) {
      ARCNAV_THROW_UNLESS(i < mesh.vertices.size(), "Scene::AddMesh: vertex index "
                                                        << i << " out of range ("
                                                        << mesh.vertices.size() << " vertices)");
    }
  }
  geom->triangles = mesh.triangles;
  for (const auto& t : geom->triangles) {
    for (std::uint32_t i : t) bounds_.extend(geom->vertices_W[i]);
  }
  mesh_geoms_.push_back(std::move(geom));
  box_of_mesh_geom_.push_back(-1);
}

namespace {

RTCGeometry NewCylinderGeometry(RTCDevice device, std::vector<CylinderPrim>* prims) {
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER);
  rtcSetGeometryUserPrimitiveCount(g, static_cast<unsigned>(prims->size()));
  rtcSetGeometryUserData(g, prims->data());
  rtcSetGeometryBoundsFunction(g, CylinderBounds, nullptr);
  rtcSetGeometryIntersectFunction(g, CylinderIntersect);
  rtcSetGeometryOccludedFunction(g, CylinderOccluded);
  rtcCommitGeometry(g);
  return g;
}

void CheckDevice(RTCDevice device, const char* what) {
  const RTCError err = rtcGetDeviceError(device);
  if (err != RTC_ERROR_NONE) {
    throw std::runtime_error(std::string("Embree: ") + what + " failed (error " +
                             std::to_string(static_cast<int>(err)) + ")");
  }
}

}  // namespace

void Scene::Commit() {
  if (committed_) return;
  auto device = static_cast<RTCDevice>(device_.get());
  EmbreeScene& es = *embree_;
  es.scene = rtcNewScene(device);
  rtcSetSceneFlags(es.scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(es.scene, RTC_BUILD_QUALITY_HIGH);
  if (!mesh_geoms_.empty()) {
    es.tri_scene = rtcNewScene(device);
    rtcSetSceneFlags(es.tri_scene, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(es.tri_scene, RTC_BUILD_QUALITY_HIGH);
  }
  if (!cylinders_.empty()) {
    es.cylinder_prims.reserve(cylinders_.size());
    for (const auto& c : cylinders_) {
      es.cylinder_prims.push_back({c.x_m, c.y_m, c.radius_m * c.radius_m, c.z_min_m, c.z_max_m});
    }
    RTCGeometry g = NewCylinderGeometry(device, &es.cylinder_prims);
    const unsigned id = rtcAttachGeometry(es.scene, g);
    rtcReleaseGeometry(g);
    if (es.kind_of_geom.size() <= id) es.kind_of_geom.resize(id + 1, -1);
    es.kind_of_geom[id] = kCylinderGeometry;
  }
  if (!capsules_.empty()) {
    es.capsule_prims = capsules_;
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_USER);
    rtcSetGeometryUserPrimitiveCount(g, static_cast<unsigned>(es.capsule_prims.size()));
    rtcSetGeometryUserData(g, es.capsule_prims.data());
    rtcSetGeometryBoundsFunction(g, CapsuleBounds, nullptr);
    rtcSetGeometryIntersectFunction(g, CapsuleIntersect);
    rtcSetGeometryOccludedFunction(g, CapsuleOccluded);
    rtcCommitGeometry(g);
    const unsigned id = rtcAttachGeometry(es.scene, g);
    rtcReleaseGeometry(g);
    if (es.kind_of_geom.size() <= id) es.kind_of_geom.resize(id + 1, -1);
    es.kind_of_geom[id] = kCapsuleGeometry;
  }
  for (std::size_t k = 0; k < mesh_geoms_.size(); ++k) {
    const MeshGeom& m = *mesh_geoms_[k];
    es.mesh_ptrs.push_back(&m);
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), m.vertices_W.size()));
    for (std::size_t i = 0; i < m.vertices_W.size(); ++i) {
      for (int j = 0; j < 3; ++j) v[3 * i + j] = static_cast<float>(m.vertices_W[i][j]);
    }
    auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), m.triangles.size()));
    for (std::size_t i = 0; i < m.triangles.size(); ++i) {
      for (int j = 0; j < 3; ++j) idx[3 * i + j] = m.triangles[i][j];
    }
    rtcCommitGeometry(g);
    const unsigned id = rtcAttachGeometry(es.scene, g);
    rtcAttachGeometry(es.tri_scene, g);  // Embree 3 geometries may be shared by scenes
    rtcReleaseGeometry(g);
    if (es.kind_of_geom.size() <= id) es.kind_of_geom.resize(id + 1, -1);
    es.kind_of_geom[id] = static_cast<int>(k);
  }
  rtcCommitScene(es.scene);
  if (es.tri_scene != nullptr) rtcCommitScene(es.tri_scene);
  CheckDevice(device, "scene commit");
  committed_ = true;
}

std::size_t Scene::triangle_count() const {
  std::size_t n = 0;
  for (const auto& m : mesh_geoms_) n += m->triangles.size();
  return n;
}

std::vector<TriangleMesh> Scene::meshes_W() const {
  std::vector<TriangleMesh> out;
  for (std::size_t i = 0; i < mesh_geoms_.size(); ++i) {
    if (box_of_mesh_geom_[i] >= 0) continue;
    out.push_back({mesh_geoms_[i]->vertices_W, mesh_geoms_[i]->triangles});
  }
  return out;
}

void* Scene::embree_scene() const {
  CheckCommitted("embree_scene");
  return embree_->scene;
}

void* Scene::embree_triangle_scene() const {
  CheckCommitted("embree_triangle_scene");
  return embree_->tri_scene;
}

double Scene::DistanceToSurface(const Eigen::Vector3d& p_W) const {
  CheckCommitted("DistanceToSurface");
  ARCNAV_THROW_UNLESS(p_W.allFinite(), "Scene::DistanceToSurface: p_W must be finite");
  double best = kInf;
  if (ground_plane_) best = std::max(p_W.z(), 0.0);
  if (best == 0.0 || embree_->kind_of_geom.empty()) return best;
  QueryState state{this, &embree_->kind_of_geom, &embree_->mesh_ptrs, &box_of_mesh_geom_, p_W,
                   best};
  RTCPointQuery q;
  q.x = static_cast<float>(p_W.x());
  q.y = static_cast<float>(p_W.y());
  q.z = static_cast<float>(p_W.z());
  q.time = 0.0f;
  q.radius = std::isinf(best) ? std::numeric_limits<float>::infinity()
                              : static_cast<float>(best + 1e-4 + 1e-6 * p_W.cwiseAbs().maxCoeff());
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  rtcPointQuery(embree_->scene, &q, &context, PointQueryCallback, &state);
  return state.best;
}

bool Scene::SphereIntersects(const Eigen::Vector3d& p_W, double radius_m) const {
  CheckNonNegative("Scene::SphereIntersects radius_m", radius_m);
  return DistanceToSurface(p_W) <= radius_m;
}

}  // namespace arcnav
