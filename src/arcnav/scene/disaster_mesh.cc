#include "arcnav/scene/disaster_mesh.h"

#include <cmath>
#include <unordered_map>

#include "arcnav/common/check.h"

namespace arcnav {

SdfGrid SdfGrid::Covering(const Eigen::AlignedBox3d& box, double cell_m, float fill) {
  ARCNAV_THROW_UNLESS(cell_m > 0.0 && std::isfinite(cell_m), "SdfGrid: cell_m must be > 0");
  ARCNAV_THROW_UNLESS(!box.isEmpty() && box.min().allFinite() && box.max().allFinite(),
                      "SdfGrid: empty or non-finite box");
  SdfGrid g;
  g.cell_m = cell_m;
  g.origin_m = box.min();
  const Eigen::Vector3d n = (box.sizes() / cell_m).array().ceil() + 1.0;
  ARCNAV_THROW_UNLESS(n.prod() <= 64.0e6, "SdfGrid: " << n.prod() << " points exceed 64 M");
  g.nx = static_cast<int>(n.x());
  g.ny = static_cast<int>(n.y());
  g.nz = static_cast<int>(n.z());
  g.value.assign(static_cast<std::size_t>(g.nx) * g.ny * g.nz, fill);
  return g;
}

void SdfGrid::SealBoundary(float solid) {
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        if (i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1) {
          float& v = at(i, j, k);
          v = std::max(v, solid);
        }
      }
    }
  }
}

namespace {

// Cube corner c sits at offset (c & 1, (c >> 1) & 1, (c >> 2) & 1).
constexpr int kTets[6][4] = {{0, 7, 1, 3}, {0, 7, 3, 2}, {0, 7, 2, 6},
                             {0, 7, 6, 4}, {0, 7, 4, 5}, {0, 7, 5, 1}};

}  // namespace

TriangleMesh MarchingTetrahedra(const SdfGrid& grid) {
  TriangleMesh mesh;
  if (grid.nx < 2 || grid.ny < 2 || grid.nz < 2) return mesh;
  // Every tetrahedron edge goes from a corner to one with component-wise >= offsets, so an
  // edge is keyed by its lower grid point and the offset bits.
  std::unordered_map<std::uint64_t, std::uint32_t> vertex_of_edge;
  auto value = [&](int i, int j, int k) {
    const float v = grid.at(i, j, k);
    return std::abs(v) < 1e-6f ? 1e-6f : v;
  };
  auto edge_vertex = [&](const int(&a)[3], const int(&b)[3]) -> std::uint32_t {
    const int(&lo)[3] = (a[0] <= b[0] && a[1] <= b[1] && a[2] <= b[2]) ? a : b;
    const int(&hi)[3] = (&lo == &a) ? b : a;
    const std::uint64_t bits = static_cast<std::uint64_t>((hi[0] - lo[0]) | ((hi[1] - lo[1]) << 1) |
                                                          ((hi[2] - lo[2]) << 2));
    const std::uint64_t key =
        static_cast<std::uint64_t>(grid.Index(lo[0], lo[1], lo[2])) * 8 + bits;
    const auto [it, inserted] =
        vertex_of_edge.try_emplace(key, static_cast<std::uint32_t>(mesh.vertices.size()));
    if (inserted) {
      const double v0 = value(lo[0], lo[1], lo[2]), v1 = value(hi[0], hi[1], hi[2]);
      const double t = v0 / (v0 - v1);
      const Eigen::Vector3d p0 = grid.Point(lo[0], lo[1], lo[2]);
      const Eigen::Vector3d p1 = grid.Point(hi[0], hi[1], hi[2]);
      mesh.vertices.push_back(p0 + t * (p1 - p0));
    }
    return it->second;
  };
  auto emit = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c, const Eigen::Vector3d& p_air) {
    const Eigen::Vector3d& pa = mesh.vertices[a];
    const Eigen::Vector3d n = (mesh.vertices[b] - pa).cross(mesh.vertices[c] - pa);
    if (n.dot(p_air - pa) < 0.0) std::swap(b, c);
    mesh.triangles.push_back({a, b, c});
  };

  for (int k = 0; k + 1 < grid.nz; ++k) {
    for (int j = 0; j + 1 < grid.ny; ++j) {
      for (int i = 0; i + 1 < grid.nx; ++i) {
        int corner[8][3];
        float v[8];
        int air_count = 0;
        for (int c = 0; c < 8; ++c) {
          corner[c][0] = i + (c & 1);
          corner[c][1] = j + ((c >> 1) & 1);
          corner[c][2] = k + ((c >> 2) & 1);
          v[c] = value(corner[c][0], corner[c][1], corner[c][2]);
          air_count += v[c] < 0.0f;
        }
        if (air_count == 0 || air_count == 8) continue;
        for (const auto& tet : kTets) {
          int air[4], solid[4], na = 0, ns = 0;
          for (int q : tet) (v[q] < 0.0f ? air[na++] : solid[ns++]) = q;
          if (na == 0 || ns == 0) continue;
          Eigen::Vector3d p_air = Eigen::Vector3d::Zero();
          for (int q = 0; q < na; ++q) {
            p_air += grid.Point(corner[air[q]][0], corner[air[q]][1], corner[air[q]][2]);
          }
          p_air /= na;
          auto ev = [&](int a, int s) { return edge_vertex(corner[a], corner[s]); };
          if (na == 1) {
            emit(ev(air[0], solid[0]), ev(air[0], solid[1]), ev(air[0], solid[2]), p_air);
          } else if (ns == 1) {
            emit(ev(air[0], solid[0]), ev(air[1], solid[0]), ev(air[2], solid[0]), p_air);
          } else {
            // A quad across the four air-solid edges, a0s0 - a0s1 - a1s1 - a1s0.
            const std::uint32_t q0 = ev(air[0], solid[0]), q1 = ev(air[0], solid[1]);
            const std::uint32_t q2 = ev(air[1], solid[1]), q3 = ev(air[1], solid[0]);
            emit(q0, q1, q2, p_air);
            emit(q0, q2, q3, p_air);
          }
        }
      }
    }
  }
  return mesh;
}

namespace {

std::uint64_t Mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

double Lattice(std::int64_t i, std::int64_t j, std::int64_t k, std::uint64_t seed) {
  const std::uint64_t h =
      Mix(Mix(Mix(seed ^ static_cast<std::uint64_t>(i)) ^ static_cast<std::uint64_t>(j)) ^
          static_cast<std::uint64_t>(k));
  return static_cast<double>(h >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}

double Octave(const Eigen::Vector3d& p, std::uint64_t seed) {
  const Eigen::Vector3d f = p.array().floor();
  const std::int64_t i = static_cast<std::int64_t>(f.x()), j = static_cast<std::int64_t>(f.y()),
                     k = static_cast<std::int64_t>(f.z());
  Eigen::Vector3d t = p - f;
  t = t.array() * t.array() * (3.0 - 2.0 * t.array());
  double c[2][2][2];
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int d = 0; d < 2; ++d) c[a][b][d] = Lattice(i + a, j + b, k + d, seed);
  auto lerp = [](double x, double y, double s) { return x + s * (y - x); };
  const double x00 = lerp(c[0][0][0], c[1][0][0], t.x()), x10 = lerp(c[0][1][0], c[1][1][0], t.x());
  const double x01 = lerp(c[0][0][1], c[1][0][1], t.x()), x11 = lerp(c[0][1][1], c[1][1][1], t.x());
  return lerp(lerp(x00, x10, t.y()), lerp(x01, x11, t.y()), t.z());
}

}  // namespace

double ValueNoise3(const Eigen::Vector3d& p, std::uint64_t seed, int octaves) {
  double sum = 0.0, norm = 0.0, amp = 1.0, freq = 1.0;
  for (int o = 0; o < std::max(1, octaves); ++o) {
    sum += amp * Octave(p * freq, seed + 0x1234567ull * static_cast<std::uint64_t>(o + 1));
    norm += amp;
    amp *= 0.5;
    freq *= 2.0;
  }
  return sum / norm;
}

}  // namespace arcnav
