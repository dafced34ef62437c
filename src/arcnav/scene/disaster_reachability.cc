#include "arcnav/scene/disaster_reachability.h"

#include <algorithm>
#include <cmath>
#include <queue>
#include <unordered_map>

#include "arcnav/common/check.h"

namespace arcnav {

void ReachabilityOptions::Validate(const std::string& path) const {
  ARCNAV_THROW_UNLESS(cell_m > 0.0 && std::isfinite(cell_m), path << ".cell_m must be > 0");
  ARCNAV_THROW_UNLESS(clearance_m >= 0.0 && std::isfinite(clearance_m),
                      path << ".clearance_m must be >= 0");
  ARCNAV_THROW_UNLESS(max_expansions > 0, path << ".max_expansions must be > 0");
  ARCNAV_THROW_UNLESS(heuristic_weight >= 1.0 && std::isfinite(heuristic_weight),
                      path << ".heuristic_weight must be >= 1 and finite");
}

ClearanceGrid::ClearanceGrid(const Scene& scene, const Eigen::AlignedBox3d& region,
                             const ReachabilityOptions& options)
    : scene_(&scene), region_(region), options_(options) {
  options_.Validate();
  ARCNAV_THROW_UNLESS(scene.committed(), "ClearanceGrid: the scene is not committed");
  ARCNAV_THROW_UNLESS(!region.isEmpty() && region.min().allFinite() && region.max().allFinite(),
                      "ClearanceGrid: empty or non-finite region");
  const Eigen::Vector3d n = (region.sizes() / options_.cell_m).array().ceil().max(1.0);
  ARCNAV_THROW_UNLESS(n.prod() <= 200.0e6, "ClearanceGrid: " << n.prod() << " cells exceed 200 M");
  nx_ = static_cast<int>(n.x());
  ny_ = static_cast<int>(n.y());
  nz_ = static_cast<int>(n.z());
  state_.assign(static_cast<std::size_t>(nx_) * ny_ * nz_, 0);
}

std::int64_t ClearanceGrid::CellOf(const Eigen::Vector3d& p_W) const {
  if (!p_W.allFinite()) return -1;
  const Eigen::Vector3d q = (p_W - region_.min()) / options_.cell_m;
  const double i = std::floor(q.x()), j = std::floor(q.y()), k = std::floor(q.z());
  if (i < 0 || j < 0 || k < 0 || i >= nx_ || j >= ny_ || k >= nz_) return -1;
  return static_cast<std::int64_t>(i) +
         static_cast<std::int64_t>(nx_) *
             (static_cast<std::int64_t>(j) +
              static_cast<std::int64_t>(ny_) * static_cast<std::int64_t>(k));
}

Eigen::Vector3d ClearanceGrid::Centre(std::int64_t cell) const {
  const std::int64_t i = cell % nx_, j = (cell / nx_) % ny_,
                     k = cell / (static_cast<std::int64_t>(nx_) * ny_);
  return region_.min() + options_.cell_m * Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5);
}

bool ClearanceGrid::Free(std::int64_t cell) const {
  std::uint8_t& s = state_[static_cast<std::size_t>(cell)];
  if (s == 0) {
    ++evaluated_;
    s = scene_->DistanceToSurface(Centre(cell)) >= options_.clearance_m ? 1 : 2;
  }
  return s == 1;
}

bool ClearanceGrid::IsFree(const Eigen::Vector3d& p_W) const {
  const std::int64_t c = CellOf(p_W);
  return c >= 0 && Free(c);
}

std::optional<std::vector<Eigen::Vector3d>> ClearanceGrid::FindPath(
    const Eigen::Vector3d& start_W, const Eigen::Vector3d& goal_W) const {
  Search search = SearchPath(start_W, goal_W);
  if (search.status != SearchStatus::kFound) return std::nullopt;
  return std::move(search.path);
}

ClearanceGrid::Search ClearanceGrid::SearchPath(const Eigen::Vector3d& start_W,
                                                const Eigen::Vector3d& goal_W) const {
  Search result;
  const std::int64_t s = CellOf(start_W), g = CellOf(goal_W);
  // The end points themselves need the clearance too (the cells' centres may differ).
  if (s < 0 || g < 0 || !Free(s) || !Free(g) ||
      scene_->DistanceToSurface(start_W) < options_.clearance_m ||
      scene_->DistanceToSurface(goal_W) < options_.clearance_m) {
    result.status = SearchStatus::kEndBlocked;
    return result;
  }
  struct Node {
    double g;
    std::int64_t parent;
    bool closed;
  };
  std::unordered_map<std::int64_t, Node> nodes;
  using Entry = std::pair<double, std::int64_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  const Eigen::Vector3d p_goal = Centre(g);
  const double w = options_.heuristic_weight;
  auto h = [&](std::int64_t c) { return w * (Centre(c) - p_goal).norm(); };
  nodes[s] = {0.0, -1, false};
  open.push({h(s), s});
  const double cell = options_.cell_m;
  int expansions = 0;
  while (!open.empty() && expansions < options_.max_expansions) {
    const auto [f, c] = open.top();
    open.pop();
    Node& nc = nodes[c];
    if (nc.closed) continue;
    nc.closed = true;
    ++expansions;
    if (c == g) {
      std::vector<Eigen::Vector3d>& path = result.path;
      path.push_back(goal_W);
      for (std::int64_t q = nodes[g].parent; q != -1 && q != s; q = nodes[q].parent) {
        path.push_back(Centre(q));
      }
      path.push_back(start_W);
      std::reverse(path.begin(), path.end());
      result.status = SearchStatus::kFound;
      result.expansions = expansions;
      return result;
    }
    const double gc = nc.g;
    const std::int64_t i = c % nx_, j = (c / nx_) % ny_,
                       k = c / (static_cast<std::int64_t>(nx_) * ny_);
    for (int dk = -1; dk <= 1; ++dk) {
      for (int dj = -1; dj <= 1; ++dj) {
        for (int di = -1; di <= 1; ++di) {
          if (di == 0 && dj == 0 && dk == 0) continue;
          const std::int64_t a = i + di, b = j + dj, e = k + dk;
          if (a < 0 || b < 0 || e < 0 || a >= nx_ || b >= ny_ || e >= nz_) continue;
          const std::int64_t q =
              a + static_cast<std::int64_t>(nx_) * (b + static_cast<std::int64_t>(ny_) * e);
          if (!Free(q)) continue;
          const double step = cell * std::sqrt(static_cast<double>(di * di + dj * dj + dk * dk));
          auto [it, inserted] = nodes.try_emplace(q, Node{gc + step, c, false});
          if (!inserted) {
            if (it->second.closed || it->second.g <= gc + step) continue;
            it->second.g = gc + step;
            it->second.parent = c;
          }
          open.push({gc + step + h(q), q});
        }
      }
    }
  }
  // An empty queue means the start's whole component was expanded.
  result.status = open.empty() ? SearchStatus::kNoPath : SearchStatus::kGaveUp;
  result.expansions = expansions;
  return result;
}

double PolylineLength(const std::vector<Eigen::Vector3d>& path) {
  double l = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) l += (path[i] - path[i - 1]).norm();
  return l;
}

bool SegmentClear(const Scene& scene, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                  double clearance_m) {
  const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 0.1)));
  for (int i = 0; i <= n; ++i) {
    if (scene.DistanceToSurface(a + (b - a) * (static_cast<double>(i) / n)) <= clearance_m) {
      return false;
    }
  }
  return true;
}

}  // namespace arcnav
