#include "arcnav/scene/forest.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {
namespace {

// Packing fraction π d²/4 · ρ of the automatic spacing, and the most we accept.
constexpr double kAutoPackingFraction = 0.27;
constexpr double kMaxPackingFraction = 0.45;

}  // namespace

double UniformFromBits(std::uint64_t bits) { return static_cast<double>(bits >> 11) * 0x1.0p-53; }

double ForestOptions::EffectiveMinSpacing() const {
  if (min_spacing_m > 0.0) return min_spacing_m;
  const double d = std::sqrt(4.0 * kAutoPackingFraction / (std::numbers::pi * density_per_m2));
  return std::max(d, trunk_diameter_m + 0.1);
}

namespace {
constexpr double kMaxForestExtentM = 10'000.0;
constexpr int kMaxForestPairs = 10'000;
constexpr double kMaxForestTrunks = 2e6;
}  // namespace

void BranchOptions::Validate(const std::string& path) const {
  CheckInRange(path + ".per_trunk", per_trunk, 0.0, 100.0);
  CheckInRange(path + ".diameter_min_m", diameter_min_m, 1e-4, 1.0);
  CheckInRange(path + ".diameter_max_m", diameter_max_m, diameter_min_m, 1.0);
  CheckInRange(path + ".length_min_m", length_min_m, 0.0, 20.0);
  CheckInRange(path + ".length_max_m", length_max_m, length_min_m, 20.0);
  CheckInRange(path + ".z_min_m", z_min_m, 0.0, 1000.0);
  CheckInRange(path + ".z_max_m", z_max_m, z_min_m, 1000.0);
  CheckInRange(path + ".max_elevation_rad", max_elevation_rad, 0.0, 1.5);
}

void ForestOptions::Validate(const std::string& path) const {
  CheckInRange(path + ".density_per_m2", density_per_m2, 0.0, 1.0);
  CheckPositive(path + ".trunk_diameter_m", trunk_diameter_m);
  CheckPositive(path + ".trunk_height_m", trunk_height_m);
  CheckNonNegative(path + ".min_spacing_m", min_spacing_m);
  CheckPositive(path + ".goal_distance_m", goal_distance_m);
  CheckPositive(path + ".length_m", length_m);
  CheckPositive(path + ".width_m", width_m);
  CheckNonNegative(path + ".pair_spread_m", pair_spread_m);
  CheckNonNegative(path + ".clear_radius_m", clear_radius_m);
  CheckPositive(path + ".altitude_m", altitude_m);
  CheckAtLeast(path + ".pair_count", pair_count, 1);
  branches.Validate(path + ".branches");
  ARCNAV_THROW_UNLESS(branches.per_trunk == 0.0 || branches.z_max_m <= trunk_height_m,
                      path << ".branches.z_max_m (" << branches.z_max_m
                           << ") must not exceed trunk_height_m (" << trunk_height_m << ")");
  // Bounds that keep the generator's counts and allocations finite: a forest 1e12 m long used
  // to be attempted until std::bad_alloc.
  CheckInRange(path + ".length_m", length_m, 0.0, kMaxForestExtentM);
  CheckInRange(path + ".width_m", width_m, 0.0, kMaxForestExtentM);
  ARCNAV_THROW_UNLESS(
      pair_count <= kMaxForestPairs,
      path << ".pair_count: must be <= " << kMaxForestPairs << ", got " << pair_count);
  ARCNAV_THROW_UNLESS(
      density_per_m2 * length_m * width_m <= kMaxForestTrunks,
      path << ".density_per_m2 x length_m x width_m = " << density_per_m2 * length_m * width_m
           << " trunks, above the " << kMaxForestTrunks << " a forest may hold");
  ARCNAV_THROW_UNLESS(length_m >= goal_distance_m, path << ".length_m (" << length_m
                                                        << ") must be at least goal_distance_m ("
                                                        << goal_distance_m << ")");
  ARCNAV_THROW_UNLESS(pair_spread_m <= width_m, path << ".pair_spread_m (" << pair_spread_m
                                                     << ") must not exceed width_m (" << width_m
                                                     << ")");
  ARCNAV_THROW_UNLESS(altitude_m < trunk_height_m || density_per_m2 == 0.0,
                      path << ".altitude_m (" << altitude_m << ") must be below trunk_height_m ("
                           << trunk_height_m << ")");
  if (density_per_m2 > 0.0) {
    const double d = EffectiveMinSpacing();
    ARCNAV_THROW_UNLESS(d >= trunk_diameter_m, path << ".min_spacing_m (" << d
                                                    << ") must be at least trunk_diameter_m ("
                                                    << trunk_diameter_m << ")");
    const double fraction = std::numbers::pi * d * d / 4.0 * density_per_m2;
    ARCNAV_THROW_UNLESS(fraction <= kMaxPackingFraction,
                        path << ".density_per_m2 (" << density_per_m2
                             << ") is too dense for a spacing of " << d << " m (packing fraction "
                             << fraction << " > " << kMaxPackingFraction << ")");
  }
}

std::vector<StartGoalPair> MakeStartGoalPairs(const ForestOptions& o) {
  std::vector<StartGoalPair> pairs;
  const double x0 = 0.5 * (o.length_m - o.goal_distance_m);
  for (int i = 0; i < o.pair_count; ++i) {
    const double y = o.pair_count == 1
                         ? 0.0
                         : o.pair_spread_m * (static_cast<double>(i) / (o.pair_count - 1) - 0.5);
    StartGoalPair p;
    p.start_W = Eigen::Vector3d(x0, y, o.altitude_m);
    p.goal_W = Eigen::Vector3d(x0 + o.goal_distance_m, y, o.altitude_m);
    p.start_yaw_rad = 0.0;
    pairs.push_back(p);
  }
  return pairs;
}

namespace {

// The branches of BranchOptions, from their own stream of the seed. A branch that would come
// within clear_radius_m of a start or goal is left out, its draws spent all the same, so the
// others do not move.
void AddBranches(const ForestOptions& o, std::uint64_t seed, Forest* forest) {
  const BranchOptions& b = o.branches;
  if (b.per_trunk <= 0.0) return;
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    0xB4A2C4E5u};
  std::mt19937_64 rng(seq);
  const auto uniform = [&](double lo, double hi) {
    return lo + (hi - lo) * UniformFromBits(rng());
  };
  const double whole = std::floor(b.per_trunk), fraction = b.per_trunk - whole;
  for (const Obstacle2d& trunk : forest->trunks) {
    const int count = static_cast<int>(whole) + (UniformFromBits(rng()) < fraction ? 1 : 0);
    for (int k = 0; k < count; ++k) {
      const double z = uniform(b.z_min_m, b.z_max_m);
      const double azimuth = uniform(0.0, 2.0 * std::numbers::pi);
      const double elevation = uniform(-b.max_elevation_rad, b.max_elevation_rad);
      const double length = uniform(b.length_min_m, b.length_max_m);
      const double diameter = uniform(b.diameter_min_m, b.diameter_max_m);
      const Eigen::Vector3d dir(std::cos(elevation) * std::cos(azimuth),
                                std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
      Capsule c;
      c.a_W = Eigen::Vector3d(trunk.x_m, trunk.y_m, z);
      c.b_W = c.a_W + (trunk.radius_m + length) * dir;
      c.radius_m = 0.5 * diameter;
      bool clear = true;
      for (const StartGoalPair& p : forest->pairs) {
        clear &= DistanceToCapsule(c, p.start_W) >= o.clear_radius_m &&
                 DistanceToCapsule(c, p.goal_W) >= o.clear_radius_m;
      }
      if (clear) forest->branches.push_back(c);
    }
  }
}

}  // namespace

Forest GenerateForest(const ForestOptions& o, std::uint64_t seed) {
  o.Validate();
  Forest forest;
  forest.pairs = MakeStartGoalPairs(o);
  const double r_trunk = 0.5 * o.trunk_diameter_m;
  const double r_clear = o.clear_radius_m + r_trunk;  // about a centre
  const double y_lo = -0.5 * o.width_m;
  std::vector<Eigen::Vector2d> zones;
  for (const auto& p : forest.pairs) {
    zones.push_back(p.start_W.head<2>());
    zones.push_back(p.goal_W.head<2>());
  }
  auto in_zone = [&](double x, double y) {
    for (const auto& z : zones) {
      if ((x - z.x()) * (x - z.x()) + (y - z.y()) * (y - z.y()) < r_clear * r_clear) return true;
    }
    return false;
  };

  // Free area on a 2.5 cm lattice: the clear disks overlap each other and the edges, and
  // the lattice error (~perimeter x cell / 2 at worst, in practice far less) is < 0.05 %.
  // A lattice point counts for the first disk that holds it, so overlaps count once.
  {
    const double cell = 0.025;
    long cleared = 0;
    for (std::size_t z = 0; z < zones.size(); ++z) {
      const long i0 = std::max(0L, static_cast<long>(std::floor((zones[z].x() - r_clear) / cell)));
      const long i1 =
          static_cast<long>(std::ceil((std::min(zones[z].x() + r_clear, o.length_m)) / cell));
      const long j0 =
          std::max(0L, static_cast<long>(std::floor((zones[z].y() - r_clear - y_lo) / cell)));
      const long j1 =
          static_cast<long>(std::ceil((std::min(zones[z].y() + r_clear, -y_lo) - y_lo) / cell));
      for (long j = j0; j < j1; ++j) {
        const double y = y_lo + (j + 0.5) * cell;
        for (long i = i0; i < i1; ++i) {
          const double x = (i + 0.5) * cell;
          if (x > o.length_m || y > -y_lo) continue;
          auto inside = [&](std::size_t k) {
            const double dx = x - zones[k].x(), dy = y - zones[k].y();
            return dx * dx + dy * dy < r_clear * r_clear;
          };
          if (!inside(z)) continue;
          bool earlier = false;
          for (std::size_t k = 0; k < z && !earlier; ++k) earlier = inside(k);
          cleared += !earlier;
        }
      }
    }
    forest.free_area_m2 = o.length_m * o.width_m - static_cast<double>(cleared) * cell * cell;
  }

  const long target = std::lround(o.density_per_m2 * forest.free_area_m2);
  if (target == 0) return forest;
  const double d = o.EffectiveMinSpacing();
  const double cell = d / std::sqrt(2.0);
  const long gx = static_cast<long>(std::ceil(o.length_m / cell)) + 1;
  const long gy = static_cast<long>(std::ceil(o.width_m / cell)) + 1;
  std::vector<int> grid(static_cast<std::size_t>(gx * gy), -1);
  std::mt19937_64 rng(seed);
  const long max_darts = 1000 * target + 100000;
  forest.trunks.reserve(static_cast<std::size_t>(target));
  for (long dart = 0; static_cast<long>(forest.trunks.size()) < target; ++dart) {
    ARCNAV_THROW_UNLESS(dart < max_darts, "forest.density_per_m2 ("
                                              << o.density_per_m2 << "): could place only "
                                              << forest.trunks.size() << " of " << target
                                              << " trunks at spacing " << d << " m");
    const double x = UniformFromBits(rng()) * o.length_m;
    const double y = y_lo + UniformFromBits(rng()) * o.width_m;
    if (in_zone(x, y)) continue;
    const long ci = static_cast<long>(x / cell), cj = static_cast<long>((y - y_lo) / cell);
    bool ok = true;
    for (long j = std::max(0L, cj - 2); ok && j <= std::min(gy - 1, cj + 2); ++j) {
      for (long i = std::max(0L, ci - 2); ok && i <= std::min(gx - 1, ci + 2); ++i) {
        const int k = grid[static_cast<std::size_t>(j * gx + i)];
        if (k < 0) continue;
        const Obstacle2d& t = forest.trunks[static_cast<std::size_t>(k)];
        ok = (t.x_m - x) * (t.x_m - x) + (t.y_m - y) * (t.y_m - y) >= d * d;
      }
    }
    if (!ok) continue;
    grid[static_cast<std::size_t>(cj * gx + ci)] = static_cast<int>(forest.trunks.size());
    forest.trunks.push_back({x, y, r_trunk});
  }
  AddBranches(o, seed, &forest);
  return forest;
}

}  // namespace arcnav
