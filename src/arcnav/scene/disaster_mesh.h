#pragma once
// Irregular geometry for the disaster suite (DESIGN §7): a signed field sampled on a regular
// grid, turned into a closed triangle mesh by marching tetrahedra.
//
// Convention: the field is negative in free space (air) and positive in solid (rock); the
// surface is its zero level. Grid point (i, j, k) sits at origin_m + cell_m · (i, j, k) in the
// world frame W (metres).
//
// Marching tetrahedra: every grid cube is split into six tetrahedra around its (0,0,0)-(1,1,1)
// diagonal; neighbouring cubes then split their shared face along the same diagonal, so the
// surface is crack-free by construction (unlike table-driven marching cubes, no ambiguous
// cases). Vertices on grid edges are shared (one vertex per edge), so the ray caster sees
// bit-identical edges between triangles. When every boundary grid point is solid (see
// `SealBoundary`), the surface is closed: no ray started in the air can leave it.

#include <algorithm>
#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "arcnav/scene/scene.h"

namespace arcnav {

/// A scalar field on a regular grid: negative = air, positive = solid.
struct SdfGrid {
  Eigen::Vector3d origin_m = Eigen::Vector3d::Zero();  ///< position of point (0, 0, 0) in W
  double cell_m = 0.25;                                ///< grid spacing
  int nx = 0, ny = 0, nz = 0;                          ///< points per axis
  std::vector<float> value;                            ///< nx·ny·nz, x fastest

  /// A grid covering `box` (padded to whole cells), every value set to `fill`. Throws
  /// InputError for a non-positive cell or an empty box, or more than 64 M points.
  static SdfGrid Covering(const Eigen::AlignedBox3d& box, double cell_m, float fill);

  std::int64_t Index(int i, int j, int k) const {
    return i + static_cast<std::int64_t>(nx) * (j + static_cast<std::int64_t>(ny) * k);
  }
  Eigen::Vector3d Point(int i, int j, int k) const {
    return origin_m + cell_m * Eigen::Vector3d(i, j, k);
  }
  float& at(int i, int j, int k) { return value[Index(i, j, k)]; }
  float at(int i, int j, int k) const { return value[Index(i, j, k)]; }

  /// Calls f(i, j, k, p_W) for every grid point inside `box` (clipped to the grid).
  template <typename F>
  void ForEachIn(const Eigen::AlignedBox3d& box, F&& f) {
    const Eigen::Vector3d lo = ((box.min() - origin_m) / cell_m).array().floor();
    const Eigen::Vector3d hi = ((box.max() - origin_m) / cell_m).array().ceil();
    const int i0 = std::max(0, static_cast<int>(lo.x())),
              i1 = std::min(nx - 1, static_cast<int>(hi.x()));
    const int j0 = std::max(0, static_cast<int>(lo.y())),
              j1 = std::min(ny - 1, static_cast<int>(hi.y()));
    const int k0 = std::max(0, static_cast<int>(lo.z())),
              k1 = std::min(nz - 1, static_cast<int>(hi.z()));
    for (int k = k0; k <= k1; ++k) {
      for (int j = j0; j <= j1; ++j) {
        for (int i = i0; i <= i1; ++i) f(i, j, k, Point(i, j, k));
      }
    }
  }

  /// Sets every point on the grid's outer faces to at least `solid` (> 0), closing the mesh.
  void SealBoundary(float solid = 1.0f);
};

/// The zero level of `grid` as a triangle mesh in W (marching tetrahedra, shared vertices).
/// Each triangle is wound counter-clockwise seen from the air side (normals point into air).
/// Values within 1e-6 of zero count as solid, so no degenerate triangles appear at grid
/// points. An all-air or all-solid grid gives an empty mesh.
TriangleMesh MarchingTetrahedra(const SdfGrid& grid);

/// Seeded 3-D value noise in [-1, 1] (trilinear with smoothstep, lattice spacing 1), summed
/// over `octaves` (each half the amplitude, twice the frequency, normalised). Deterministic:
/// a hash of (lattice point, seed), no library RNG.
double ValueNoise3(const Eigen::Vector3d& p, std::uint64_t seed, int octaves = 2);

}  // namespace arcnav
