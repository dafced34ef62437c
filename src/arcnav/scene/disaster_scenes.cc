#include "arcnav/scene/disaster_scenes.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <set>

#include <yaml-cpp/yaml.h>

#include "arcnav/common/check.h"
#include "arcnav/scene/disaster_mesh.h"
#include "arcnav/scene/forest.h"

namespace arcnav {
namespace {

using Eigen::Vector3d;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;
constexpr double kZf = kDisasterFlightAltitudeM;
// A checked path may be at most this much longer than the straight line: goals may be out of
// sight, but not behind long detours that trap any local planner.
constexpr double kMaxDetour = 1.5;

// ---------------------------------------------------------------------------------------
// Layout: air primitives of the signed field, solid blobs, analytic shapes, way-points.

struct AirTube {  // segment a-b, elliptic cross-section (horizontal rh, vertical rv)
  Vector3d a, b;
  double rh, rv;
  double floor_z;  // air only above (or -inf)
  double rough;    // wall noise amplitude (m)
};
struct AirEllipsoid {
  Vector3d c, r;
  double floor_z;
  double rough;
};
struct AirBox {
  Vector3d c, half;
  double rough;
};
struct Blob {  // solid ellipsoid (boulder, column)
  Vector3d c, r;
  double rough;
};

struct Layout {
  std::vector<AirTube> tubes;
  std::vector<AirEllipsoid> caverns;
  std::vector<AirBox> rooms;
  std::vector<Blob> blobs;
  std::vector<Cylinder> cylinders;
  std::vector<Box> boxes;
  TriangleMesh pipes;
  std::vector<Vector3d> waypoints;
  double cell_m = 0.3;
  double noise_wavelength_m = 1.6;
  bool ground_plane = false;
  Eigen::AlignedBox3d open_region;  // search region of open scenes (no shell)
};

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}
  double Uniform(double lo, double hi) { return lo + (hi - lo) * UniformFromBits(engine_()); }
  int Int(int n) { return std::min(n - 1, static_cast<int>(UniformFromBits(engine_()) * n)); }
  bool Chance(double p) { return UniformFromBits(engine_()) < p; }
  std::uint64_t Bits() { return engine_(); }

 private:
  std::mt19937_64 engine_;
};

double EllipseField(const Vector3d& q, const Vector3d& r) {
  // (|q / r| - 1) · min r: the exact zero set of the ellipsoid, a distance-like magnitude.
  return (q.cwiseQuotient(r).norm() - 1.0) * r.minCoeff();
}

double TubeField(const AirTube& t, const Vector3d& p) {
  const Vector3d ab = t.b - t.a;
  const double s = std::clamp((p - t.a).dot(ab) / std::max(ab.squaredNorm(), 1e-12), 0.0, 1.0);
  const Vector3d q = p - (t.a + s * ab);
  double d = EllipseField(q, Vector3d(t.rh, t.rh, t.rv));
  return std::max(d, t.floor_z - p.z());
}

double BoxField(const Vector3d& q, const Vector3d& half) {
  const Vector3d d = q.cwiseAbs() - half;
  return d.cwiseMax(0.0).norm() + std::min(d.maxCoeff(), 0.0);
}

Eigen::AlignedBox3d Inflate(const Eigen::AlignedBox3d& b, double m) {
  return Eigen::AlignedBox3d(b.min().array() - m, b.max().array() + m);
}

// The closed shell of the layout's air, or an empty mesh when there is no air primitive.
TriangleMesh BuildShell(const Layout& L, std::uint64_t noise_seed, SdfGrid* grid_out) {
  Eigen::AlignedBox3d air;
  for (const auto& t : L.tubes) {
    air.extend(t.a + Vector3d(t.rh, t.rh, t.rv)).extend(t.a - Vector3d(t.rh, t.rh, t.rv));
    air.extend(t.b + Vector3d(t.rh, t.rh, t.rv)).extend(t.b - Vector3d(t.rh, t.rh, t.rv));
  }
  for (const auto& c : L.caverns) air.extend(c.c + c.r).extend(c.c - c.r);
  for (const auto& r : L.rooms) air.extend(r.c + r.half).extend(r.c - r.half);
  if (air.isEmpty()) return {};
  SdfGrid g = SdfGrid::Covering(Inflate(air, 1.5), L.cell_m, 1.0f);
  std::vector<float> amp(g.value.size(), 0.0f);
  const double pad = 2.0 * L.cell_m + 0.5;
  auto put = [&](int i, int j, int k, double d, double rough) {
    const std::int64_t n = g.Index(i, j, k);
    if (d < g.value[n]) {
      g.value[n] = static_cast<float>(d);
      amp[n] = static_cast<float>(rough);
    }
  };
  for (const auto& t : L.tubes) {
    Eigen::AlignedBox3d b;
    b.extend(t.a).extend(t.b);
    b = Eigen::AlignedBox3d(b.min() - Vector3d(t.rh, t.rh, t.rv),
                            b.max() + Vector3d(t.rh, t.rh, t.rv));
    g.ForEachIn(Inflate(b, pad), [&](int i, int j, int k, const Vector3d& p) {
      put(i, j, k, TubeField(t, p), t.rough);
    });
  }
  for (const auto& c : L.caverns) {
    g.ForEachIn(Inflate(Eigen::AlignedBox3d(c.c - c.r, c.c + c.r), pad),
                [&](int i, int j, int k, const Vector3d& p) {
                  put(i, j, k, std::max(EllipseField(p - c.c, c.r), c.floor_z - p.z()), c.rough);
                });
  }
  for (const auto& r : L.rooms) {
    g.ForEachIn(Inflate(Eigen::AlignedBox3d(r.c - r.half, r.c + r.half), pad),
                [&](int i, int j, int k, const Vector3d& p) {
                  put(i, j, k, BoxField(p - r.c, r.half), r.rough);
                });
  }
  const double inv_wl = 1.0 / L.noise_wavelength_m;
  for (int k = 0; k < g.nz; ++k) {
    for (int j = 0; j < g.ny; ++j) {
      for (int i = 0; i < g.nx; ++i) {
        const std::int64_t n = g.Index(i, j, k);
        if (amp[n] > 0.0f && std::abs(g.value[n]) < 2.0f * amp[n] + 0.5f) {
          g.value[n] +=
              amp[n] * static_cast<float>(ValueNoise3(g.Point(i, j, k) * inv_wl, noise_seed, 3));
        }
      }
    }
  }
  for (const auto& b : L.blobs) {
    g.ForEachIn(Inflate(Eigen::AlignedBox3d(b.c - b.r, b.c + b.r), pad + b.rough),
                [&](int i, int j, int k, const Vector3d& p) {
                  const double d = EllipseField(p - b.c, b.r) +
                                   b.rough * ValueNoise3(p * (2.0 * inv_wl), noise_seed + 77, 2);
                  float& v = g.at(i, j, k);
                  v = std::max(v, static_cast<float>(-d));
                });
  }
  g.SealBoundary(1.0f);
  TriangleMesh mesh = MarchingTetrahedra(g);
  if (grid_out != nullptr) *grid_out = std::move(g);
  return mesh;
}

// A closed 12-sided pipe from a to b, appended to `mesh`.
void AddPipe(const Vector3d& a, const Vector3d& b, double r, TriangleMesh* mesh) {
  constexpr int kSides = 12;
  const Vector3d axis = (b - a).normalized();
  const Vector3d u = axis.unitOrthogonal(), v = axis.cross(u);
  const auto base = static_cast<std::uint32_t>(mesh->vertices.size());
  for (int e = 0; e < 2; ++e) {
    for (int s = 0; s < kSides; ++s) {
      const double t = 2.0 * kPi * s / kSides;
      mesh->vertices.push_back((e == 0 ? a : b) + r * (std::cos(t) * u + std::sin(t) * v));
    }
  }
  mesh->vertices.push_back(a);
  mesh->vertices.push_back(b);
  const std::uint32_t ca = base + 2 * kSides, cb = ca + 1;
  for (std::uint32_t s = 0; s < kSides; ++s) {
    const std::uint32_t s1 = (s + 1) % kSides;
    mesh->triangles.push_back({base + s, base + s1, base + kSides + s1});
    mesh->triangles.push_back({base + s, base + kSides + s1, base + kSides + s});
    mesh->triangles.push_back({ca, base + s1, base + s});
    mesh->triangles.push_back({cb, base + kSides + s, base + kSides + s1});
  }
}

Box AxisBox(const Vector3d& lo, const Vector3d& hi) {
  Box b;
  b.X_WO = Eigen::Isometry3d::Identity();
  b.X_WO.translation() = 0.5 * (lo + hi);
  b.half_extents_m = 0.5 * (hi - lo);
  return b;
}

Box YawBox(const Vector3d& centre, double yaw, const Vector3d& half) {
  Box b;
  b.X_WO = Eigen::Isometry3d::Identity();
  b.X_WO.translation() = centre;
  b.X_WO.linear() = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix();
  b.half_extents_m = half;
  return b;
}

// ---------------------------------------------------------------------------------------
// Generators.

// Rough rock: corridor random walks from `start`, `segments` long.
void CaveWalk(Rng* rng, Vector3d p, double heading, int segments, const std::vector<int>& narrow,
              Layout* L, std::vector<Vector3d>* nodes) {
  nodes->push_back(p);
  L->waypoints.emplace_back(p.x(), p.y(), kZf);
  for (int s = 0; s < segments; ++s) {
    const bool is_narrow = std::find(narrow.begin(), narrow.end(), s) != narrow.end();
    heading += rng->Uniform(-0.75, 0.75);
    const double len = rng->Uniform(8.0, 11.0);
    Vector3d q = p + len * Vector3d(std::cos(heading), std::sin(heading), 0.0);
    q.z() = kZf + rng->Uniform(0.0, 0.5);  // ceilings vary, the flight level stays open
    AirTube t;
    t.a = p;
    t.b = q;
    if (is_narrow) {
      t.a.z() = t.b.z() = kZf;
      t.rh = rng->Uniform(1.9, 2.3);
      t.rv = 0.85;
      t.floor_z = -kInf;
      t.rough = 0.05;
    } else {
      t.rh = rng->Uniform(2.0, 2.8);
      t.rv = rng->Uniform(1.6, 2.1);
      t.floor_z = kZf - 1.2;
      t.rough = 0.3;
    }
    L->tubes.push_back(t);
    const Vector3d mid = 0.5 * (p + q);
    if (!is_narrow) L->waypoints.emplace_back(mid.x(), mid.y(), kZf);
    L->waypoints.emplace_back(q.x(), q.y(), kZf);
    nodes->push_back(q);
    p = q;
  }
}

Layout MakeCave1(Rng* rng) {
  Layout L;
  L.cell_m = 0.3;
  std::vector<Vector3d> main, branch;
  CaveWalk(rng, Vector3d(0, 0, kZf + 0.3), 0.0, 9, {2, 6}, &L, &main);
  CaveWalk(rng, main[3], rng->Uniform(1.0, 1.6), 3, {}, &L, &branch);
  branch.clear();
  CaveWalk(rng, main[6], -rng->Uniform(1.0, 1.6), 3, {1}, &L, &branch);
  return L;
}

Layout MakeCave2(Rng* rng) {
  Layout L;
  L.cell_m = 0.35;
  std::vector<Vector3d> centres;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 2; ++j) {
      if (i == 2 && j == 1) continue;
      centres.emplace_back(24.0 * i + rng->Uniform(-3, 3), 22.0 * j + rng->Uniform(-3, 3),
                           kZf + rng->Uniform(0.4, 1.5));
    }
  }
  for (const Vector3d& c : centres) {
    AirEllipsoid e{c,
                   Vector3d(rng->Uniform(6.5, 9.0), rng->Uniform(6.0, 8.0), rng->Uniform(3.5, 4.5)),
                   kZf - 1.2, 0.35};
    L.caverns.push_back(e);
    const double fl = e.floor_z;
    L.waypoints.push_back(Vector3d(c.x(), c.y(), kZf));
    for (int q = 0; q < 4; ++q) {
      const double a = 0.5 * kPi * q + rng->Uniform(-0.4, 0.4);
      L.waypoints.push_back(Vector3d(c.x() + 0.55 * e.r.x() * std::cos(a),
                                     c.y() + 0.55 * e.r.y() * std::sin(a), kZf));
    }
    // Breakdown: boulders on the floor away from the centre, and a rock column.
    const int boulders = 4 + rng->Int(4);
    for (int b = 0; b < boulders; ++b) {
      const double a = rng->Uniform(0, 2 * kPi), rr = rng->Uniform(0.3, 0.8);
      const double size = rng->Uniform(0.6, 1.5);
      L.blobs.push_back({Vector3d(c.x() + rr * e.r.x() * std::cos(a),
                                  c.y() + rr * e.r.y() * std::sin(a), fl + 0.3 * size),
                         Vector3d(size * rng->Uniform(1.0, 1.6), size, size * 0.8), 0.15});
    }
    const double a = rng->Uniform(0, 2 * kPi);
    L.blobs.push_back({Vector3d(c.x() + 0.35 * e.r.x() * std::cos(a),
                                c.y() + 0.35 * e.r.y() * std::sin(a), c.z()),
                       Vector3d(0.8, 0.8, 6.0), 0.2});
  }
  // Corridors: a chain through the caverns and one loop, each bent at a jittered midpoint.
  std::vector<std::pair<int, int>> links{{0, 1}, {0, 2}, {2, 3}, {2, 4}, {1, 3}};
  for (std::size_t l = 0; l < links.size(); ++l) {
    const Vector3d& a = centres[links[l].first];
    const Vector3d& b = centres[links[l].second];
    Vector3d m = 0.5 * (a + b) + Vector3d(rng->Uniform(-3, 3), rng->Uniform(-3, 3), 0.0);
    const bool narrow = (l == 3);
    m.z() = narrow ? kZf : kZf + 0.3;
    for (const auto& [p, q] : {std::pair{a, m}, std::pair{m, b}}) {
      Vector3d pp = p, qq = q;
      pp.z() = qq.z() = m.z();
      AirTube t{pp,
                qq,
                narrow ? 2.0 : rng->Uniform(2.0, 2.5),
                narrow ? 0.85 : rng->Uniform(1.6, 1.9),
                narrow ? -kInf : kZf - 1.2,
                narrow ? 0.05 : 0.3};
      L.tubes.push_back(t);
    }
    L.waypoints.emplace_back(m.x(), m.y(), kZf);
  }
  return L;
}

Layout MakeMine(Rng* rng) {
  Layout L;
  L.cell_m = 0.25;
  const double zc = kZf, rh = 2.0, rv = 1.8;
  auto drift = [&](Vector3d p, double heading, int segments) {
    std::vector<Vector3d> nodes{p};
    for (int s = 0; s < segments; ++s) {
      if (s > 0) heading += (rng->Chance(0.5) ? 1 : -1) * rng->Uniform(0.5, 1.57);
      const double len = rng->Uniform(9.0, 13.0);
      const Vector3d dir(std::cos(heading), std::sin(heading), 0.0);
      const Vector3d q = p + len * dir;
      L.tubes.push_back({p, q, rh, rv, zc - 1.4, 0.12});
      L.waypoints.push_back(0.5 * (p + q));
      L.waypoints.push_back(q);
      // Timber sets every 3 m, clear of the bends.
      const Vector3d side(-dir.y(), dir.x(), 0.0);
      for (double x = 2.5; x <= len - 2.5; x += 3.0) {
        const Vector3d c = p + x * dir;
        for (double sgn : {-1.0, 1.0}) {
          L.boxes.push_back(YawBox(c + sgn * 1.35 * side + Vector3d(0, 0, 0.5 * (zc + 0.8) - zc),
                                   heading, Vector3d(0.1, 0.1, 0.5 * (zc + 0.8))));
        }
        L.boxes.push_back(
            YawBox(c + Vector3d(0, 0, zc + 0.925), heading, Vector3d(0.125, 1.95, 0.125)));
      }
      p = q;
      nodes.push_back(q);
    }
    return nodes;
  };
  const std::vector<Vector3d> main = drift(Vector3d(0, 0, zc), 0.0, 6);
  L.waypoints.push_back(main.front());
  drift(main[2], rng->Chance(0.5) ? 1.57 : -1.57, 3);
  return L;
}

struct SewerParams {
  int cols, rows;
  double spacing_m;
  double room_probability;
  double dogleg_probability;
  bool pillars;
  int extra_links;
};

Layout MakeSewer(Rng* rng, const SewerParams& P) {
  Layout L;
  L.cell_m = 0.35;
  const double zt = kZf, rt = 1.35;  // tunnel axis height, radius
  const int n = P.cols * P.rows;
  std::vector<Vector3d> centre(n);
  for (int r = 0; r < P.rows; ++r) {
    for (int c = 0; c < P.cols; ++c) {
      const Vector3d x(P.spacing_m * c + rng->Uniform(-1.5, 1.5),
                       P.spacing_m * r + rng->Uniform(-1.5, 1.5), zt);
      centre[r * P.cols + c] = x;
      if (rng->Chance(P.room_probability)) {
        const Vector3d half(rng->Uniform(3.5, 0.35 * P.spacing_m),
                            rng->Uniform(3.5, 0.35 * P.spacing_m), 2.0);
        L.rooms.push_back({Vector3d(x.x(), x.y(), 2.0), half, 0.03});
        // Pillars on a 3.5 m lattice, clear of the room centre and the walls; debris on the
        // floor.
        if (P.pillars) {
          for (double px = -half.x() + 1.8; px <= half.x() - 1.8; px += 3.5) {
            for (double py = -half.y() + 1.8; py <= half.y() - 1.8; py += 3.5) {
              if (std::hypot(px, py) < 1.8) continue;
              L.cylinders.push_back({x.x() + px, x.y() + py, 0.35, -0.5, 4.5});
            }
          }
        }
        const int debris = rng->Int(3);
        for (int d = 0; d < debris; ++d) {
          const Vector3d h(rng->Uniform(0.3, 0.7), rng->Uniform(0.3, 0.7), rng->Uniform(0.2, 0.5));
          const Vector3d at(x.x() + rng->Uniform(-1, 1) * (half.x() - 1.0),
                            x.y() + rng->Uniform(-1, 1) * (half.y() - 1.0), h.z() - 0.05);
          L.boxes.push_back(YawBox(at, rng->Uniform(0, kPi), h));
        }
      } else {
        L.rooms.push_back({Vector3d(x.x(), x.y(), 1.7), Vector3d(1.8, 1.8, 1.7), 0.03});
      }
      L.waypoints.push_back(x);
    }
  }
  // A random spanning tree over the grid (randomised Prim) plus a few loops.
  std::vector<std::pair<int, int>> edges, all;
  for (int r = 0; r < P.rows; ++r) {
    for (int c = 0; c < P.cols; ++c) {
      if (c + 1 < P.cols) all.emplace_back(r * P.cols + c, r * P.cols + c + 1);
      if (r + 1 < P.rows) all.emplace_back(r * P.cols + c, (r + 1) * P.cols + c);
    }
  }
  std::vector<bool> in(n, false), used(all.size(), false);
  in[0] = true;
  for (int added = 1; added < n;) {
    std::vector<int> frontier;
    for (std::size_t e = 0; e < all.size(); ++e) {
      if (!used[e] && in[all[e].first] != in[all[e].second])
        frontier.push_back(static_cast<int>(e));
    }
    const int e = frontier[rng->Int(static_cast<int>(frontier.size()))];
    used[e] = true;
    in[all[e].first] = in[all[e].second] = true;
    edges.push_back(all[e]);
    ++added;
  }
  for (int x = 0; x < P.extra_links; ++x) {
    std::vector<int> rest;
    for (std::size_t e = 0; e < all.size(); ++e)
      if (!used[e]) rest.push_back(static_cast<int>(e));
    if (rest.empty()) break;
    const int e = rest[rng->Int(static_cast<int>(rest.size()))];
    used[e] = true;
    edges.push_back(all[e]);
  }
  for (const auto& [i, j] : edges) {
    const Vector3d a = centre[i], b = centre[j];
    std::vector<Vector3d> pts{a};
    if (rng->Chance(P.dogleg_probability)) {
      // An S-bend: out along one axis, across, and in.
      const Vector3d d = b - a;
      const double f = rng->Uniform(0.35, 0.65);
      const double off = (rng->Chance(0.5) ? 1 : -1) * rng->Uniform(3.5, 5.0);
      const bool along_x = std::abs(d.x()) > std::abs(d.y());
      const Vector3d side = along_x ? Vector3d(0, off, 0) : Vector3d(off, 0, 0);
      pts.push_back(a + 0.25 * f * d + side);
      pts.push_back(a + (0.5 + 0.5 * f) * d + side);
    }
    pts.push_back(b);
    for (std::size_t s = 0; s + 1 < pts.size(); ++s) {
      L.tubes.push_back({pts[s], pts[s + 1], rt, rt, zt - 1.05, 0.03});
      L.waypoints.push_back(0.5 * (pts[s] + pts[s + 1]));
      if (s > 0) L.waypoints.push_back(pts[s]);
    }
  }
  return L;
}

void AddBuildingYard(Rng* rng, Layout* L) {
  // 4 x 3 blocks of 14 x 12 m separated by 9 m streets.
  const double bx = 14, by = 12, street = 9;
  L->ground_plane = true;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 3; ++j) {
      const double x0 = street + i * (bx + street), y0 = street + j * (by + street);
      const double kind = UniformFromBits(rng->Bits());
      if (kind < 0.2) {  // tank farm
        L->cylinders.push_back({x0 + 0.3 * bx, y0 + 0.5 * by, 2.6, 0.0, rng->Uniform(6, 9)});
        L->cylinders.push_back({x0 + 0.75 * bx, y0 + 0.5 * by, 2.2, 0.0, rng->Uniform(6, 9)});
      } else {
        const double sx = rng->Uniform(0.7, 1.0) * bx, sy = rng->Uniform(0.7, 1.0) * by;
        L->boxes.push_back(
            AxisBox(Vector3d(x0, y0, 0), Vector3d(x0 + sx, y0 + sy, rng->Uniform(7, 14))));
      }
      // Machinery at the block's street corner, kept 3 m off the street centre line.
      const Vector3d h(rng->Uniform(0.5, 1.2), rng->Uniform(0.5, 1.2), rng->Uniform(0.6, 1.4));
      L->boxes.push_back(AxisBox(Vector3d(x0 - 2.6 - 2 * h.x(), y0 + 2.0, 0),
                                 Vector3d(x0 - 2.6, y0 + 2.0 + 2 * h.y(), 2 * h.z())));
    }
  }
  const double X = street + 4 * (bx + street), Y = street + 3 * (by + street);
  // Pipe racks along two streets: supports every 6 m at the street side, two pipes at 4.5 m.
  for (int j = 0; j < 2; ++j) {
    const double y = street + by + street * 0.5 + j * (by + street) + 2.5;
    for (double x = 3.0; x <= X - 3.0; x += 6.0) {
      L->boxes.push_back(
          AxisBox(Vector3d(x - 0.15, y - 0.15, 0), Vector3d(x + 0.15, y + 0.15, 4.1)));
      L->boxes.push_back(
          AxisBox(Vector3d(x - 0.15, y - 1.0, 4.1), Vector3d(x + 0.15, y + 0.2, 4.3)));
    }
    AddPipe(Vector3d(3.0, y - 0.3, 4.6), Vector3d(X - 3.0, y - 0.3, 4.6), 0.3, &L->pipes);
    AddPipe(Vector3d(3.0, y - 0.8, 4.5), Vector3d(X - 3.0, y - 0.8, 4.5), 0.2, &L->pipes);
  }
  // Light poles at crossings (offset from the centre), way-points on the streets.
  for (int i = 0; i <= 4; ++i) {
    for (int j = 0; j <= 3; ++j) {
      const double x = 0.5 * street + i * (bx + street), y = 0.5 * street + j * (by + street);
      L->cylinders.push_back({x + 3.2, y - 3.2, 0.15, 0.0, 6.0});
      L->waypoints.emplace_back(x, y, kZf);
      if (i < 4) L->waypoints.emplace_back(x + 0.5 * (bx + street), y, kZf);
      if (j < 3) L->waypoints.emplace_back(x, y + 0.5 * (by + street), kZf);
    }
  }
  L->open_region = Eigen::AlignedBox3d(Vector3d(-3, -3, 0), Vector3d(X + 3, Y + 3, 5.5));
}

void AddFactory(Rng* rng, Layout* L) {
  const double X = 64, Y = 40, H = 9, t = 0.4;
  L->ground_plane = true;
  // Shell: four walls and a roof, overlapping at the edges (no crack), and a slab under the
  // floor so the hall is closed even without the ground plane.
  L->boxes.push_back(AxisBox(Vector3d(-t, -t, -t), Vector3d(X + t, 0, H + t)));
  L->boxes.push_back(AxisBox(Vector3d(-t, Y, -t), Vector3d(X + t, Y + t, H + t)));
  L->boxes.push_back(AxisBox(Vector3d(-t, -t, -t), Vector3d(0, Y + t, H + t)));
  L->boxes.push_back(AxisBox(Vector3d(X, -t, -t), Vector3d(X + t, Y + t, H + t)));
  L->boxes.push_back(AxisBox(Vector3d(-t, -t, H), Vector3d(X + t, Y + t, H + t)));
  // Partition walls across x at 1/3 and 2/3 with two 3.2 m wide, 3.6 m high doorways each.
  for (double xw : {X / 3.0, 2.0 * X / 3.0}) {
    std::vector<double> doors{rng->Uniform(5, 14), rng->Uniform(24, 34)};
    double y0 = 0;
    for (double yd : doors) {
      L->boxes.push_back(AxisBox(Vector3d(xw - 0.15, y0, 0), Vector3d(xw + 0.15, yd - 1.6, H)));
      L->boxes.push_back(
          AxisBox(Vector3d(xw - 0.15, yd - 1.6, 3.6), Vector3d(xw + 0.15, yd + 1.6, H)));
      y0 = yd + 1.6;
    }
    L->boxes.push_back(AxisBox(Vector3d(xw - 0.15, y0, 0), Vector3d(xw + 0.15, Y, H)));
    for (double yd : doors) L->waypoints.emplace_back(xw, yd, kZf);
  }
  // Column grid every 8 m (skipping the partition lines), machine rows between columns.
  for (double x = 8; x < X; x += 8) {
    for (double y = 10; y < Y; y += 10) {
      if (std::abs(x - X / 3.0) < 2.0 || std::abs(x - 2.0 * X / 3.0) < 2.0) continue;
      L->cylinders.push_back({x, y, 0.35, 0.0, H});
    }
  }
  for (double x = 4; x < X - 2; x += 8) {
    for (double y = 5; y < Y; y += 10) {
      if (std::abs(x - X / 3.0) < 3.0 || std::abs(x - 2.0 * X / 3.0) < 3.0) continue;
      if (rng->Chance(0.7)) {
        const Vector3d h(rng->Uniform(0.8, 2.0), rng->Uniform(0.6, 1.5), rng->Uniform(0.5, 1.4));
        L->boxes.push_back(
            AxisBox(Vector3d(x - h.x(), y - h.y(), 0), Vector3d(x + h.x(), y + h.y(), 2 * h.z())));
      } else {
        L->cylinders.push_back({x, y, rng->Uniform(0.6, 1.2), 0.0, rng->Uniform(1.5, 3.0)});
      }
      L->waypoints.emplace_back(x, y + 5.0, kZf);
      L->waypoints.emplace_back(x + 4.0, y + 5.0, kZf);
    }
  }
  // Overhead pipes along x at 5.5-6 m, on hangers from the roof.
  for (double y : {8.0, 22.0, 33.0}) {
    const double z = rng->Uniform(5.3, 6.2);
    AddPipe(Vector3d(0.5, y, z), Vector3d(X - 0.5, y, z), 0.25, &L->pipes);
    for (double x = 4; x < X; x += 8) {
      L->boxes.push_back(AxisBox(Vector3d(x - 0.05, y - 0.05, z), Vector3d(x + 0.05, y + 0.05, H)));
    }
  }
  L->open_region = Eigen::AlignedBox3d(Vector3d(0, 0, 0), Vector3d(X, Y, H));
}

// ---------------------------------------------------------------------------------------
// Pairs.

std::vector<StartGoalPair> PickPairs(const Scene& scene, const Layout& L, const SdfGrid* grid,
                                     const Eigen::AlignedBox3d& region, int count, Rng* rng,
                                     const std::string& name) {
  std::vector<Vector3d> w;
  for (const Vector3d& p : L.waypoints) {
    if (scene.DistanceToSurface(p) < 1.0) continue;
    if (!region.contains(p)) continue;
    if (grid != nullptr) {  // mesh distances are unsigned: keep way-points in the air
      const Eigen::Vector3d q = ((p - grid->origin_m) / grid->cell_m).array().round();
      if (grid->at(static_cast<int>(q.x()), static_cast<int>(q.y()), static_cast<int>(q.z())) >=
          0.0f)
        continue;
    }
    bool dup = false;
    for (const Vector3d& o : w) dup = dup || (o - p).norm() < 2.0;
    if (!dup) w.push_back(p);
  }
  std::vector<std::pair<int, int>> candidates;
  for (int i = 0; i < static_cast<int>(w.size()); ++i) {
    for (int j = 0; j < static_cast<int>(w.size()); ++j) {
      const double d = (w[i] - w[j]).norm();
      if (i != j && d >= 10.0 && d <= 40.0) candidates.emplace_back(i, j);
    }
  }
  for (std::size_t i = candidates.size(); i > 1; --i) {
    std::swap(candidates[i - 1], candidates[rng->Int(static_cast<int>(i))]);
  }
  ReachabilityOptions ro = DisasterReachability();
  ro.max_expansions = 600'000;
  ClearanceGrid cg(scene, region, ro);
  std::vector<StartGoalPair> pairs;
  std::vector<int> start_uses(w.size(), 0);
  std::vector<std::pair<int, int>> taken;
  const int want_hidden = std::max(1, count / 3);
  int hidden = 0;
  for (int pass = 0; pass < 2 && static_cast<int>(pairs.size()) < count; ++pass) {
    for (const auto& [i, j] : candidates) {
      if (static_cast<int>(pairs.size()) >= count) break;
      if (start_uses[i] >= 2) continue;
      bool seen = false;
      for (const auto& [a, b] : taken) seen = seen || (a == i && b == j) || (a == j && b == i);
      if (seen) continue;
      const bool los = SegmentClear(scene, w[i], w[j], 0.3);
      if (pass == 0 && los && hidden < want_hidden) continue;
      const auto path = cg.FindPath(w[i], w[j]);
      if (!path || PolylineLength(*path) > kMaxDetour * (w[j] - w[i]).norm()) continue;
      Vector3d ahead = path->back();
      double along = 0.0;
      for (std::size_t k = 1; k < path->size(); ++k) {
        along += ((*path)[k] - (*path)[k - 1]).norm();
        if (along >= 2.5) {
          ahead = (*path)[k];
          break;
        }
      }
      StartGoalPair p;
      p.start_W = w[i];
      p.goal_W = w[j];
      p.start_yaw_rad = std::atan2(ahead.y() - w[i].y(), ahead.x() - w[i].x());
      pairs.push_back(p);
      taken.emplace_back(i, j);
      ++start_uses[i];
      hidden += !los;
    }
  }
  ARCNAV_THROW_UNLESS(static_cast<int>(pairs.size()) == count,
                      "scene '" << name << "': only " << pairs.size() << " of " << count
                                << " reachable start-goal pairs found (" << w.size()
                                << " way-points)");
  return pairs;
}

std::uint64_t NameHash(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

Layout MakeLayout(const std::string& name, Rng* rng) {
  if (name == "cave1") return MakeCave1(rng);
  if (name == "cave2") return MakeCave2(rng);
  if (name == "mine") return MakeMine(rng);
  if (name == "industry1") {
    Layout L;
    AddBuildingYard(rng, &L);
    return L;
  }
  if (name == "industry2") {
    Layout L;
    AddFactory(rng, &L);
    return L;
  }
  //                      cols rows spacing room  dogleg pillars extra
  if (name == "sewer1") return MakeSewer(rng, {3, 2, 17.0, 1.0, 0.2, true, 1});
  if (name == "sewer2") return MakeSewer(rng, {3, 3, 15.0, 0.7, 0.3, false, 1});
  if (name == "sewer3") return MakeSewer(rng, {2, 3, 18.0, 1.0, 0.3, true, 0});
  if (name == "sewer4") return MakeSewer(rng, {4, 3, 14.0, 0.15, 0.6, false, 1});
  if (name == "sewer5") return MakeSewer(rng, {4, 3, 16.0, 0.8, 0.3, true, 2});
  if (name == "sewer6") return MakeSewer(rng, {5, 3, 13.0, 0.0, 0.6, false, 2});
  throw InputError("disaster scene '" + name + "' is unknown");
}

}  // namespace

const std::vector<DisasterSceneInfo>& DisasterScenes() {
  static const std::vector<DisasterSceneInfo> scenes{
      {"cave1", 6, "natural corridors", true},
      {"cave2", 8, "natural caverns", true},
      {"industry1", 6, "buildings", false},
      {"industry2", 20, "factory", true},
      {"mine", 2, "corridor", true},
      {"sewer1", 6, "rooms", true},
      {"sewer2", 8, "rooms", true},
      {"sewer3", 6, "rooms", true},
      {"sewer4", 6, "tunnels", true},
      {"sewer5", 12, "rooms", true},
      {"sewer6", 10, "tunnels", true},
  };
  return scenes;
}

ReachabilityOptions DisasterReachability() { return ReachabilityOptions{}; }

SceneInstance MakeDisasterScene(const std::string& name, std::uint64_t seed) {
  const auto& scenes = DisasterScenes();
  const auto info = std::find_if(scenes.begin(), scenes.end(),
                                 [&](const DisasterSceneInfo& s) { return s.name == name; });
  ARCNAV_THROW_UNLESS(info != scenes.end(), "disaster scene '" << name << "' is unknown");
  Rng rng(NameHash(name) ^ (seed * 0x9E3779B97F4A7C15ull));
  Layout L = MakeLayout(name, &rng);
  SdfGrid grid;
  const TriangleMesh shell = BuildShell(L, rng.Bits(), &grid);

  SceneInstance s;
  s.name = name;
  s.seed = seed;
  s.scene.SetGroundPlane(L.ground_plane);
  if (!shell.triangles.empty()) s.scene.AddMesh(shell);
  if (!L.pipes.triangles.empty()) s.scene.AddMesh(L.pipes);
  for (const Cylinder& c : L.cylinders) s.scene.AddCylinder(c);
  for (const Box& b : L.boxes) s.scene.AddBox(b);
  s.scene.Commit();
  if (!shell.triangles.empty()) {
    s.region = Eigen::AlignedBox3d(
        grid.origin_m,
        grid.origin_m + grid.cell_m * Vector3d(grid.nx - 1, grid.ny - 1, grid.nz - 1));
  } else {
    s.region = L.open_region;
  }
  s.pairs = PickPairs(s.scene, L, shell.triangles.empty() ? nullptr : &grid,
                      DisasterSearchRegion(s), info->pair_count, &rng, name);
  return s;
}

Eigen::AlignedBox3d DisasterSearchRegion(const SceneInstance& instance) {
  const double half = 0.5 * DisasterReachability().cell_m;
  Eigen::AlignedBox3d slab = instance.region;
  slab.min().z() = kZf - half;
  slab.max().z() = kZf + half;
  return slab;
}

bool IsMeshSceneName(const std::string& name) { return name.rfind("mesh:", 0) == 0; }

MeshPairsFile LoadMeshPairsFile(const std::string& pairs_path) {
  ARCNAV_THROW_UNLESS(std::filesystem::exists(pairs_path), "missing pairs file " << pairs_path);
  YAML::Node root;
  try {
    root = YAML::LoadFile(pairs_path);
  } catch (const YAML::Exception& e) {
    throw InputError(pairs_path + ": " + e.what());
  }
  // Unknown keys are errors, as everywhere else: a misspelt "yaw" would otherwise be ignored.
  auto check_keys = [&](const YAML::Node& node, const std::string& where,
                        const std::set<std::string>& known) {
    ARCNAV_THROW_UNLESS(node.IsMap(), pairs_path << ": " << where << " must be a map");
    for (const auto& kv : node) {
      const std::string key = kv.first.as<std::string>();
      if (known.count(key) != 0) continue;
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw InputError(pairs_path + ": " + (where == "the file" ? "" : where + ".") + key +
                       ": unknown key (known keys: " + list + ")");
    }
  };
  MeshPairsFile file;
  check_keys(root, "the file", {"ground_plane", "pairs"});
  try {
    if (root["ground_plane"]) file.ground_plane = root["ground_plane"].as<bool>();
    const YAML::Node list = root["pairs"];
    ARCNAV_THROW_UNLESS(list && list.IsSequence() && list.size() > 0,
                        pairs_path << ": 'pairs' must be a non-empty list");
    auto vec = [&](const YAML::Node& n, const std::string& key, std::size_t i) {
      ARCNAV_THROW_UNLESS(n && n.IsSequence() && n.size() == 3,
                          pairs_path << ": pairs[" << i << "]." << key << " must be [x, y, z]");
      const Vector3d v(n[0].as<double>(), n[1].as<double>(), n[2].as<double>());
      ARCNAV_THROW_UNLESS(v.allFinite(),
                          pairs_path << ": pairs[" << i << "]." << key << " is not finite");
      return v;
    };
    for (std::size_t i = 0; i < list.size(); ++i) {
      check_keys(list[i], "pairs[" + std::to_string(i) + "]", {"start", "goal", "yaw_rad"});
      StartGoalPair p;
      p.start_W = vec(list[i]["start"], "start", i);
      p.goal_W = vec(list[i]["goal"], "goal", i);
      const Vector3d d = p.goal_W - p.start_W;
      p.start_yaw_rad =
          list[i]["yaw_rad"] ? list[i]["yaw_rad"].as<double>() : std::atan2(d.y(), d.x());
      ARCNAV_THROW_UNLESS(std::isfinite(p.start_yaw_rad),
                          pairs_path << ": pairs[" << i << "].yaw_rad is not finite");
      file.pairs.push_back(p);
    }
  } catch (const YAML::Exception& e) {
    throw InputError(pairs_path + ": " + e.what());
  }
  return file;
}

SceneInstance MakeMeshFileScene(const std::string& spec) {
  const std::string path = IsMeshSceneName(spec) ? spec.substr(5) : spec;
  ARCNAV_THROW_UNLESS(!path.empty(), "mesh scene: empty path (use mesh:PATH)");
  const std::string pairs_path = path + ".pairs.yaml";
  ARCNAV_THROW_UNLESS(std::filesystem::exists(pairs_path),
                      "mesh scene '" << path << "': missing pairs file " << pairs_path);
  const MeshPairsFile file = LoadMeshPairsFile(pairs_path);
  SceneInstance s;
  s.name = "mesh:" + path;
  s.pairs = file.pairs;
  const TriangleMesh mesh = LoadMesh(path);
  s.scene.SetGroundPlane(file.ground_plane);
  s.scene.AddMesh(mesh);
  s.scene.Commit();
  s.region = s.scene.Bounds();
  for (const auto& p : s.pairs) s.region.extend(p.start_W).extend(p.goal_W);
  return s;
}

void AddDisasterScenes(std::map<std::string, SceneFactory>* factories) {
  for (const DisasterSceneInfo& info : DisasterScenes()) {
    (*factories)[info.name] = [name = info.name](const SceneOptions&, std::uint64_t seed) {
      return MakeDisasterScene(name, seed);
    };
  }
}

}  // namespace arcnav
