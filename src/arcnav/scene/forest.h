#pragma once
// The paper's forest (§IV-C): vertical trunks 0.75 m in diameter at a uniform density ρ
// (trunks per m²), with start–goal pairs 70 m apart whose start and goal zones are clear.
//
// Layout (world frame W, metres): the forest covers x in [0, length_m],
// y in [-width_m/2, width_m/2]. The `pair_count` starts sit on the line
// x = (length_m - goal_distance_m)/2, evenly spaced over `pair_spread_m` in y and centred on
// y = 0; each goal is straight across at x + goal_distance_m, same y; the start yaw faces the
// goal (0 rad, +x). Starts and goals fly at altitude_m above the ground.
//
// Placement: dart throwing with a hard-core (Poisson-disk) minimum centre spacing d on a
// background grid of cell d/√2 (at most one trunk per cell). Plain Poisson-disk sampling
// saturates at a density set by d, so d is chosen from ρ (auto: π d²/4 · ρ = 0.27, half the
// random-sequential-adsorption jamming limit 0.547) and darts are thrown until the forest
// holds exactly round(ρ · A_free) trunks, A_free being the forest area minus the clear disks
// (radius clear_radius_m + trunk radius about every start and goal, so no trunk surface
// comes within clear_radius_m of them). The measured density is therefore ρ over the free
// area by construction, and uniform in expectation.
//
// Branches (thin obstacles, issue 18; the paper's hardware flights hit branches the D455 did
// not report): optional, `branches.per_trunk` per trunk on average, each a capsule from a
// point on the trunk's axis out through its surface, horizontal or oblique, 1–5 cm thick by
// default and rooted between 0.5 and 3 m, around the flight altitude. They come from a second
// random stream of the seed, so the trunks are the same with or without branches, and none
// comes within clear_radius_m of a start or goal.
//
// Determinism: std::mt19937_64 seeded with the forest seed, uniforms built from its raw
// 64-bit output (not std::uniform_real_distribution, whose output is
// implementation-defined), so a seed gives the same forest on any machine and compiler.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "arcnav/scene/scene.h"

namespace arcnav {

/// A vertical obstacle footprint (a trunk) in the ground plane of W.
struct Obstacle2d {
  double x_m = 0.0;
  double y_m = 0.0;
  double radius_m = 0.0;
};

/// A start and goal for one trial, and the yaw to start with (about z_W, rad).
struct StartGoalPair {
  Eigen::Vector3d start_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d goal_W = Eigen::Vector3d::Zero();
  double start_yaw_rad = 0.0;
};

/// Branches on the forest's trunks (thin obstacles).
struct BranchOptions {
  /// Mean number of branches per trunk: each trunk gets floor(per_trunk) or one more (with
  /// probability its fractional part). 0 = none, the paper's forest.
  double per_trunk = 0.0;
  /// Diameter, uniform in [min, max] [m]: 1–5 cm, what a D455 loses (docs/sensing.md).
  double diameter_min_m = 0.01;
  double diameter_max_m = 0.05;
  /// Length beyond the trunk's surface, uniform in [min, max] [m].
  double length_min_m = 0.5;
  double length_max_m = 1.5;
  /// Height of the root on the trunk's axis, uniform in [min, max] [m] (the forest's flight
  /// altitude, 1.5 m, lies within).
  double z_min_m = 0.5;
  double z_max_m = 3.0;
  /// Elevation from horizontal, uniform in [−max, max] [rad] (0: horizontal only); azimuth
  /// uniform.
  double max_elevation_rad = 0.6;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("per_trunk", &per_trunk);
    a->Visit("diameter_min_m", &diameter_min_m);
    a->Visit("diameter_max_m", &diameter_max_m);
    a->Visit("length_min_m", &length_min_m);
    a->Visit("length_max_m", &length_max_m);
    a->Visit("z_min_m", &z_min_m);
    a->Visit("z_max_m", &z_max_m);
    a->Visit("max_elevation_rad", &max_elevation_rad);
  }
  void Validate(const std::string& path = "forest.branches") const;
};

/// Parameters of the forest and of the start–goal layout (also used by the `empty` scene).
struct ForestOptions {
  double density_per_m2 = 0.1;     ///< ρ, trunks per m² of free area; the paper: 0.05–0.10
  double trunk_diameter_m = 0.75;  ///< the paper's trunks
  double trunk_height_m = 10.0;    ///< tall enough that no top is seen within 10 m range
  /// Minimum centre-to-centre spacing d; 0 = auto (π d²/4 · ρ = 0.27, at least diameter +
  /// 0.1 m). Must leave room: π d²/4 · ρ <= 0.45 (dart throwing cannot go much higher).
  double min_spacing_m = 0.0;
  double goal_distance_m = 70.0;  ///< start to goal, the paper: 70 m
  double length_m = 90.0;         ///< forest extent along x (goal distance + margins)
  double width_m = 60.0;          ///< forest extent along y
  double pair_spread_m = 45.0;    ///< y-extent over which the starts are spaced
  double clear_radius_m = 2.0;    ///< no trunk surface within this of any start or goal
  double altitude_m = 1.5;        ///< start and goal height above the ground
  int pair_count = 10;            ///< start–goal pairs per forest seed, the paper: 10
  BranchOptions branches;         ///< thin branches on the trunks (default: none)

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("density_per_m2", &density_per_m2);
    a->Visit("trunk_diameter_m", &trunk_diameter_m);
    a->Visit("trunk_height_m", &trunk_height_m);
    a->Visit("min_spacing_m", &min_spacing_m);
    a->Visit("goal_distance_m", &goal_distance_m);
    a->Visit("length_m", &length_m);
    a->Visit("width_m", &width_m);
    a->Visit("pair_spread_m", &pair_spread_m);
    a->Visit("clear_radius_m", &clear_radius_m);
    a->Visit("altitude_m", &altitude_m);
    a->Visit("pair_count", &pair_count);
    // Written only when there are branches, so a forest without them resolves to the document
    // (and config_hash) it had before branches existed; always read.
    if (!Archive::kWrites || branches.per_trunk > 0.0) a->Visit("branches", &branches);
  }
  /// Throws InputError naming the key (e.g. "forest.density_per_m2").
  void Validate(const std::string& path = "forest") const;

  /// The spacing d in use (min_spacing_m or the automatic choice).
  double EffectiveMinSpacing() const;
};

/// A generated forest: trunk footprints, branches and the start–goal pairs.
struct Forest {
  std::vector<Obstacle2d> trunks;
  std::vector<Capsule> branches;
  std::vector<StartGoalPair> pairs;
  double free_area_m2 = 0.0;  ///< forest area minus the clear disks
};

/// The start–goal pairs of the layout above (no randomness).
std::vector<StartGoalPair> MakeStartGoalPairs(const ForestOptions& options);

/// Generates the forest for `seed`. Validates `options`. Throws InputError when the density
/// cannot be reached with the spacing (too many rejected darts); never loops forever.
Forest GenerateForest(const ForestOptions& options, std::uint64_t seed);

/// Uniform double in [0, 1) from the top 53 bits of a 64-bit draw: portable, unlike
/// std::uniform_real_distribution.
double UniformFromBits(std::uint64_t bits);

}  // namespace arcnav
