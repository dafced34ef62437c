#include "arcnav/sim/pair_check.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "arcnav/common/check.h"
#include "arcnav/scene/disaster_reachability.h"

namespace arcnav {
namespace {

// Reachability grid (pair_check.h): cells of at most 0.25 m (the suite's), at most this many
// (one byte each), and this many A* expansions (about 70 MB of search nodes) before the answer
// is "undecided".
constexpr double kReachCellM = 0.25;
constexpr double kMaxReachCells = 100e6;
constexpr int kMaxReachExpansions = 1'000'000;
constexpr double kReachHeuristicWeight = 10.0;
constexpr double kRegionMarginM = 1.0;

std::string Point(const Eigen::Vector3d& p) {
  std::ostringstream s;
  s << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  return s.str();
}

}  // namespace

void CheckTrialTimeOptions(const TrialOptions& options, const std::string& path) {
  ARCNAV_THROW_UNLESS(
      std::isfinite(options.timeout_base_s) && std::isfinite(options.timeout_factor),
      path << ".timeout_base_s, " << path << ".timeout_factor: must be finite");
  ARCNAV_THROW_UNLESS(options.timeout_base_s <= kMaxTrialTimeLimitS,
                      path << ".timeout_base_s: " << options.timeout_base_s
                           << " s exceeds the cap on a trial's time limit, " << kMaxTrialTimeLimitS
                           << " s of simulated time");
}

double CheckedTimeLimit_s(const TrialOptions& options, double distance_m, double speed_mps,
                          const std::string& what) {
  const double limit_s = options.TimeLimit_s(distance_m, speed_mps);
  ARCNAV_THROW_UNLESS(std::isfinite(limit_s) && limit_s <= kMaxTrialTimeLimitS,
                      what << ": the time limit would be " << limit_s << " s (trial.timeout_base_s "
                           << options.timeout_base_s << " + trial.timeout_factor "
                           << options.timeout_factor << " x " << distance_m << " m / " << speed_mps
                           << " m/s), above the cap of " << kMaxTrialTimeLimitS
                           << " s of simulated time: bring the goal nearer, fly faster or lower "
                              "the timeout keys");
  return limit_s;
}

void CheckPair(const SceneInstance& scene, const StartGoalPair& pair, const TrialOptions& options,
               double vehicle_radius_m, double speed_mps, const std::string& what) {
  ARCNAV_THROW_UNLESS(pair.start_W.allFinite() && pair.goal_W.allFinite(),
                      what << ": start and goal must be finite");
  CheckedTimeLimit_s(options, (pair.goal_W - pair.start_W).norm(), speed_mps, what);

  const double radius_m = vehicle_radius_m;
  for (const auto& [name, p] :
       {std::pair<const char*, const Eigen::Vector3d&>{"start", pair.start_W},
        {"goal", pair.goal_W}}) {
    const double d = scene.scene.DistanceToSurface(p);
    ARCNAV_THROW_UNLESS(d > radius_m, what << ": the " << name << " " << Point(p) << " is " << d
                                           << " m from the scene's geometry, within the vehicle's "
                                           << radius_m << " m radius (vehicle.radius_m)"
                                           << (std::string(name) == "start"
                                                   ? ": the flight would begin in collision"
                                                   : ": it cannot be reached"));
  }

  Eigen::AlignedBox3d region = scene.region;
  if (!scene.scene.Bounds().isEmpty()) region.extend(scene.scene.Bounds());
  region.extend(pair.start_W).extend(pair.goal_W);
  region.min().array() -= kRegionMarginM;
  region.max().array() += kRegionMarginM;
  ReachabilityOptions reach;
  reach.cell_m = std::min(kReachCellM, 0.5 * radius_m);
  reach.clearance_m = 0.5 * radius_m;
  reach.max_expansions = kMaxReachExpansions;
  reach.heuristic_weight = kReachHeuristicWeight;  // any path will do
  const Eigen::Array3d cells = (region.sizes() / reach.cell_m).array().ceil();
  if (!region.sizes().allFinite() || cells.prod() > kMaxReachCells) return;  // undecided
  const ClearanceGrid grid(scene.scene, region, reach);
  const ClearanceGrid::Search search = grid.SearchPath(pair.start_W, pair.goal_W);
  ARCNAV_THROW_UNLESS(search.status != ClearanceGrid::SearchStatus::kNoPath,
                      what << ": the goal " << Point(pair.goal_W)
                           << " cannot be reached from the start " << Point(pair.start_W)
                           << " by a sphere of the vehicle's " << radius_m
                           << " m radius (every free cell connected to the start was searched: "
                              "is one of them inside a closed mesh or a sealed room?)");
}

}  // namespace arcnav
