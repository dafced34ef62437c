#pragma once
// Reachability of a goal for the vehicle (DESIGN §7, disaster suite): A* on a 3-D occupancy
// grid whose cells are free when Scene::DistanceToSurface at the cell centre is at least
// `clearance_m`.
//
// Guarantee: consecutive path points are neighbouring cells (26-connectivity), at most
// √3 · cell_m apart, and the distance field is 1-Lipschitz, so every point of the polyline
// keeps at least clearance_m - (√3/2) · cell_m from geometry. The defaults (0.25 m cells,
// 0.55 m clearance) give 0.33 m >= the vehicle radius 0.3 m along the whole path.
//
// Mesh surfaces are unsigned in the scene (no inside), so the search must start in the
// air: the free cells reachable from the start never cross a closed surface, and a path
// found this way is collision-free for a sphere of the vehicle's radius.
//
// Cells are evaluated lazily and cached, so repeated searches in one scene are cheap. Not
// thread-safe (the cache is mutable); use one ClearanceGrid per thread.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "arcnav/scene/scene.h"

namespace arcnav {

/// Parameters of the reachability search.
struct ReachabilityOptions {
  double cell_m = 0.25;            ///< grid spacing
  double clearance_m = 0.55;       ///< required distance to geometry at cell centres
  int max_expansions = 3'000'000;  ///< A* gives up (no path) after this many expansions
  /// f = g + heuristic_weight · h. 1 is A* (shortest paths); larger values head for the goal
  /// first and expand far fewer cells where only reachability matters. Either way an
  /// exhausted search proves there is no path (SearchStatus::kNoPath).
  double heuristic_weight = 1.0;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("cell_m", &cell_m);
    a->Visit("clearance_m", &clearance_m);
    a->Visit("max_expansions", &max_expansions);
    a->Visit("heuristic_weight", &heuristic_weight);
  }
  /// Throws InputError naming the key.
  void Validate(const std::string& path = "reachability") const;
};

/// A lazily evaluated occupancy grid over `region` of a committed scene.
class ClearanceGrid {
 public:
  /// `scene` must outlive the grid and be committed. Validates `options`; throws InputError
  /// for an empty region or one of more than 200 M cells.
  ClearanceGrid(const Scene& scene, const Eigen::AlignedBox3d& region,
                const ReachabilityOptions& options = {});

  /// True when the cell holding p_W lies in the region and is free.
  bool IsFree(const Eigen::Vector3d& p_W) const;

  /// A collision-free polyline from start_W to goal_W (both included; the interior points
  /// are cell centres), or nullopt when either end is not free or no path exists within
  /// max_expansions.
  std::optional<std::vector<Eigen::Vector3d>> FindPath(const Eigen::Vector3d& start_W,
                                                       const Eigen::Vector3d& goal_W) const;

  /// How a search ended. kNoPath and kGaveUp differ where it matters for an input check: the
  /// first proves that no chain of free cells joins the two ends, the second only that
  /// max_expansions ran out first.
  enum class SearchStatus {
    kFound,       ///< `path` joins the two ends
    kEndBlocked,  ///< an end lies outside the region, in a blocked cell or within clearance_m
    kNoPath,      ///< every free cell connected to the start was expanded; none is the goal's
    kGaveUp,      ///< max_expansions reached before either
  };
  struct Search {
    SearchStatus status = SearchStatus::kGaveUp;
    std::vector<Eigen::Vector3d> path;  ///< as FindPath's, when kFound
    int expansions = 0;
  };
  /// FindPath with the reason when there is no path.
  Search SearchPath(const Eigen::Vector3d& start_W, const Eigen::Vector3d& goal_W) const;

  /// Number of cells whose occupancy has been evaluated so far.
  std::int64_t evaluated_cells() const { return evaluated_; }
  const Eigen::AlignedBox3d& region() const { return region_; }

 private:
  std::int64_t CellOf(const Eigen::Vector3d& p_W) const;  // -1 outside
  Eigen::Vector3d Centre(std::int64_t cell) const;
  bool Free(std::int64_t cell) const;

  const Scene* scene_;
  Eigen::AlignedBox3d region_;
  ReachabilityOptions options_;
  int nx_ = 0, ny_ = 0, nz_ = 0;
  mutable std::vector<std::uint8_t> state_;  // 0 unknown, 1 free, 2 blocked
  mutable std::int64_t evaluated_ = 0;
};

/// Length of a polyline (m).
double PolylineLength(const std::vector<Eigen::Vector3d>& path);

/// True when the straight segment a–b keeps more than `clearance_m` from geometry (sampled
/// every 0.1 m; a line-of-sight test).
bool SegmentClear(const Scene& scene, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                  double clearance_m);

}  // namespace arcnav
