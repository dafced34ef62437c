#include "arcnav/planning/guidance.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <utility>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {
namespace {

constexpr int kSlices = 32;
/// Beyond this many cells (500 m × 500 m at 0.25 m) no map is laid out: the cost is Euclidean.
constexpr std::int64_t kMaxCells = 4'000'000;

}  // namespace

void GuidanceOptions::Validate(const std::string& path) const {
  CheckInRange(path + ".cell_m", cell_m, 0.05, 2.0);
  CheckInRange(path + ".margin_m", margin_m, 0.0, 200.0);
  CheckInRange(path + ".z_extent_m", z_extent_m, 0.5, 100.0);
  CheckInRange(path + ".band_m", band_m, 0.0, 0.5 * z_extent_m);
  CheckInRange(path + ".blocked_radius_m", blocked_radius_m, 0.0, 50.0 * cell_m);
  CheckAtLeast(path + ".pixel_stride", pixel_stride, 1);
  CheckInRange(path + ".edge_window_px", edge_window_px, 0, 16);
  CheckInRange(path + ".edge_jump_fraction", edge_jump_fraction, 0.0, 1.0);
  CheckInRange(path + ".max_depth_m", max_depth_m, 0.0, 1000.0);
  CheckInRange(path + ".replan_period_s", replan_period_s, 0.0, 60.0);
  CheckNonNegative(path + ".switch_margin_m", switch_margin_m);
  CheckPositive(path + ".leave_distance_m", leave_distance_m);
  CheckInRange(path + ".min_progress_m", min_progress_m, -1e3, 1e3);
  CheckInRange(path + ".min_bend_rad", min_bend_rad, 0.0, M_PI);
  CheckNonNegative(path + ".stall_s", stall_s);
  CheckInRange(path + ".stall_block_m", stall_block_m, 1.0, 50.0);
  CheckInRange(path + ".clear_seen_free_m", clear_seen_free_m, 0.0, 50.0);
  CheckInRange(path + ".clear_margin_per_m", clear_margin_per_m, 0.0, 1.0);
}

Guidance::Guidance(const GuidanceOptions& options) : options_(options) {
  options_.Validate();
  const int r = static_cast<int>(std::ceil(options_.blocked_radius_m / options_.cell_m));
  const double reach = options_.blocked_radius_m + 0.5 * options_.cell_m;
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      if (std::hypot(dx, dy) * options_.cell_m <= reach) {
        disk_dx_.push_back(static_cast<std::int8_t>(dx));
        disk_dy_.push_back(static_cast<std::int8_t>(dy));
      }
    }
  }
}

void Guidance::Clear() {
  has_goal_ = false;
  nx_ = ny_ = 0;
  slices_.clear();
  raw_.clear();
  stalled_.clear();
  closed_.clear();
  g_.clear();
  parent_.clear();
  visit_stamp_.clear();
  new_raw_.clear();
  path_.clear();
  remaining_.clear();
  path_cells_.clear();
  path_blocked_ = dirty_ = false;
  last_search_s_ = -1e9;
  mask_ = 0;
  stats_ = GuidanceStats();
}

int Guidance::CellOf(double x, double y) const {
  const double fx = (x - origin_.x()) / options_.cell_m, fy = (y - origin_.y()) / options_.cell_m;
  if (!(fx >= 0.0 && fy >= 0.0 && fx < nx_ && fy < ny_)) return -1;
  return static_cast<int>(fy) * nx_ + static_cast<int>(fx);
}

Eigen::Vector2d Guidance::Centre(int cell) const {
  return origin_ + options_.cell_m * Eigen::Vector2d(cell % nx_ + 0.5, cell / nx_ + 0.5);
}

std::uint32_t Guidance::SliceMask(double z) const {
  const double h = options_.z_extent_m / kSlices;
  const double lo = z0_ - 0.5 * options_.z_extent_m;
  const int s0 = static_cast<int>(std::floor((z - options_.band_m - lo) / h));
  const int s1 = static_cast<int>(std::floor((z + options_.band_m - lo) / h));
  std::uint32_t mask = 0;
  for (int s = std::max(s0, 0); s <= std::min(s1, kSlices - 1); ++s) mask |= 1u << s;
  return mask;
}

void Guidance::SetGoal(const Eigen::Vector3d& p_WG, const Eigen::Vector3d& p_WV) {
  ARCNAV_THROW_UNLESS(p_WG.allFinite(), "guidance: non-finite goal");
  ARCNAV_THROW_UNLESS(p_WV.allFinite(), "guidance: non-finite vehicle position");
  if (!has_goal_) z0_ = p_WV.z();
  has_goal_ = true;
  p_WG_ = p_WG;
  path_.clear();
  remaining_.clear();
  path_cells_.clear();
  last_search_s_ = -1e9;
  if (!options_.enabled) return;
  const Eigen::Vector2d lo = p_WG.head<2>().cwiseMin(p_WV.head<2>()).array() - options_.margin_m;
  const Eigen::Vector2d hi = p_WG.head<2>().cwiseMax(p_WV.head<2>()).array() + options_.margin_m;
  LayOut(lo, hi);
}

void Guidance::LayOut(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  const double c = options_.cell_m;
  // Origins on multiples of the cell size, so that cells of an old and a new layout coincide.
  const Eigen::Vector2d origin = (lo / c).array().floor() * c;
  // Counted in double before the cast: a far goal (1e13 m) would overflow int (UB).
  const Eigen::Array2d n_d = ((hi - origin) / c).array().ceil().max(1.0);
  if (!(n_d.x() * n_d.y() <= static_cast<double>(kMaxCells))) {
    nx_ = ny_ = 0;  // too large: no map, the Euclidean cost
    slices_.clear();
    return;
  }
  const Eigen::Vector2i n = n_d.cast<int>().matrix();
  std::vector<std::uint32_t> slices(static_cast<std::size_t>(n.x()) * n.y(), 0);
  std::vector<std::uint8_t> stalled(slices.size(), 0);
  for (int cell = 0; cell < nx_ * ny_; ++cell) {
    if (slices_[cell] == 0 && stalled_[cell] == 0) continue;
    const Eigen::Vector2d p = Centre(cell);
    const Eigen::Vector2i q = ((p - origin) / c).array().floor().cast<int>();
    if (q.x() >= 0 && q.y() >= 0 && q.x() < n.x() && q.y() < n.y()) {
      const std::size_t k = static_cast<std::size_t>(q.y()) * n.x() + q.x();
      slices[k] |= slices_[cell];
      stalled[k] |= stalled_[cell];
    }
  }
  origin_ = origin;
  nx_ = n.x();
  ny_ = n.y();
  slices_ = std::move(slices);
  stalled_ = std::move(stalled);
  const std::size_t cells = slices_.size();
  raw_.assign(cells, 0);
  closed_.assign(cells, 0);
  best_cost_ = std::numeric_limits<double>::infinity();
  best_t_s_ = -1e9;
  g_.assign(cells, 0.0f);
  parent_.assign(cells, -1);
  visit_stamp_.assign(cells, 0);
  stamp_ = 0;
  new_raw_.clear();
  mask_ = 0;  // the next Update rebuilds the blocked cells for its altitude
}

void Guidance::Insert(const DepthFrame& frame) {
  if (!options_.enabled || !has_goal_ || nx_ == 0) return;
  const CameraIntrinsics& K = frame.intrinsics;
  const double h = options_.z_extent_m / kSlices;
  const double z_lo = z0_ - 0.5 * options_.z_extent_m;
  const Eigen::Matrix3d R = frame.X_WC.linear();
  const Eigen::Vector3d t = frame.X_WC.translation();
  const int stride = options_.pixel_stride;
  const float max_depth = static_cast<float>(options_.max_depth_m);
  for (int v = 0; v < K.height_px; v += stride) {
    for (int u = 0; u < K.width_px; u += stride) {
      const float d = frame.Depth(u, v);
      if (d <= 0.0f) continue;
      if (max_depth > 0.0f && d > max_depth) {
        ++stats_.beyond_depth;
        continue;
      }
      const Eigen::Vector3d p = R * K.BackProject(u, v, d) + t;
      const int cell = CellOf(p.x(), p.y());
      if (cell < 0) continue;
      const int s = static_cast<int>(std::floor((p.z() - z_lo) / h));
      if (s < 0 || s >= kSlices) continue;
      if (BehindAnEdge(frame, u, v, d)) {
        ++stats_.behind_edges;
        continue;
      }
      ++stats_.points_inserted;
      const std::uint32_t bit = 1u << s;
      if (slices_[cell] & bit) continue;
      slices_[cell] |= bit;
      if ((bit & mask_) && !raw_[cell]) {
        raw_[cell] = 1;
        new_raw_.push_back(cell);
      }
    }
  }
}

bool Guidance::BehindAnEdge(const DepthFrame& frame, int u, int v, float d) const {
  const int w = options_.edge_window_px;
  if (w == 0) return false;
  const CameraIntrinsics& K = frame.intrinsics;
  const float nearer = static_cast<float>(d * (1.0 - options_.edge_jump_fraction));
  const auto in_front = [&](int uu, int vv) {
    const float n = frame.Depth(uu, vv);
    return n > 0.0f && n < nearer;
  };
  for (int k = 1; k <= w; ++k) {
    if ((u - k >= 0 && in_front(u - k, v)) || (u + k < K.width_px && in_front(u + k, v)) ||
        (v - k >= 0 && in_front(u, v - k)) || (v + k < K.height_px && in_front(u, v + k))) {
      return true;
    }
  }
  return false;
}

void Guidance::MarkBlocked(int cell, int delta) {
  const int x = cell % nx_, y = cell / nx_;
  for (std::size_t k = 0; k < disk_dx_.size(); ++k) {
    const int xx = x + disk_dx_[k], yy = y + disk_dy_[k];
    if (xx >= 0 && yy >= 0 && xx < nx_ && yy < ny_) {
      std::uint16_t& n = closed_[yy * nx_ + xx];
      n = static_cast<std::uint16_t>(n + delta);
    }
  }
}

void Guidance::ClearSeenFree(const Eigen::Vector3d& p_WV, const DepthHistory& history) {
  if (history.size() == 0) return;
  const double c = options_.cell_m, h = options_.z_extent_m / kSlices;
  const double z_lo = z0_ - 0.5 * options_.z_extent_m;
  const double r = 0.5 * std::sqrt(2.0 * c * c + h * h);  // the ball holds the cell-slice
  const double R = options_.clear_seen_free_m;
  const int x0 = std::max(0, static_cast<int>(std::floor((p_WV.x() - R - origin_.x()) / c)));
  const int y0 = std::max(0, static_cast<int>(std::floor((p_WV.y() - R - origin_.y()) / c)));
  const int x1 = std::min(nx_ - 1, static_cast<int>(std::floor((p_WV.x() + R - origin_.x()) / c)));
  const int y1 = std::min(ny_ - 1, static_cast<int>(std::floor((p_WV.y() + R - origin_.y()) / c)));
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const int cell = y * nx_ + x;
      // Only cells blocked by returns alone: the stall escape's closures stay.
      if (!raw_[cell] || stalled_[cell]) continue;
      const Eigen::Vector2d centre = Centre(cell);
      const double d = (centre - p_WV.head<2>()).norm();
      if (d > R) continue;
      const double ball = r + options_.clear_margin_per_m * d * d;
      for (std::uint32_t bits = slices_[cell] & mask_; bits != 0; bits &= bits - 1) {
        const int s = __builtin_ctz(bits);
        const Eigen::Vector3d p(centre.x(), centre.y(), z_lo + (s + 0.5) * h);
        // The newest frame must see the centre, so that only what is in view is cleared.
        if (history.Visibility(p, 0) == QueryStatus::kFree &&
            history.IsFree(p, ball) == QueryStatus::kFree) {
          slices_[cell] &= ~(1u << s);
          ++stats_.cleared_slices;
        }
      }
      if ((slices_[cell] & mask_) == 0) {
        raw_[cell] = 0;
        MarkBlocked(cell, -1);
        --stats_.blocked_cells;
        ++stats_.cleared_cells;
        dirty_ = true;
      }
    }
  }
}

void Guidance::RebuildBlocked() {
  std::fill(closed_.begin(), closed_.end(), 0);
  stats_.blocked_cells = 0;
  for (int cell = 0; cell < nx_ * ny_; ++cell) {
    raw_[cell] = (slices_[cell] & mask_) != 0 || stalled_[cell] != 0;
    if (raw_[cell]) {
      MarkBlocked(cell);
      ++stats_.blocked_cells;
    }
  }
  new_raw_.clear();
}

bool Guidance::Blocked(const Eigen::Vector3d& p_W) const {
  if (nx_ == 0) return false;
  const int cell = CellOf(p_W.x(), p_W.y());
  return cell >= 0 && closed_[cell] > 0;
}

std::vector<Eigen::Vector2d> Guidance::BlockedCells(const Eigen::Vector2d& centre,
                                                    double radius) const {
  std::vector<Eigen::Vector2d> cells;
  if (nx_ == 0) return cells;
  const double c = options_.cell_m;
  const int x0 = std::max(0, static_cast<int>(std::floor((centre.x() - radius - origin_.x()) / c)));
  const int y0 = std::max(0, static_cast<int>(std::floor((centre.y() - radius - origin_.y()) / c)));
  const int x1 = std::min(nx_ - 1, static_cast<int>((centre.x() + radius - origin_.x()) / c));
  const int y1 = std::min(ny_ - 1, static_cast<int>((centre.y() + radius - origin_.y()) / c));
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const int cell = y * nx_ + x;
      if (raw_[cell] && (Centre(cell) - centre).norm() <= radius) cells.push_back(Centre(cell));
    }
  }
  return cells;
}

bool Guidance::PathOpen() const {
  // The first cells may lie within the radius of a wall the vehicle stands beside.
  for (std::size_t i = 0; i < path_cells_.size(); ++i) {
    if (closed_[path_cells_[i]] > 0 && i > 0 && i + 1 < path_cells_.size()) return false;
  }
  return true;
}

double Guidance::DistanceToPath(const Eigen::Vector2d& p, int* nearest) const {
  double best = std::numeric_limits<double>::infinity();
  *nearest = 0;
  for (std::size_t i = 0; i < path_.size(); ++i) {
    const double d = (path_[i].head<2>() - p).norm();
    if (d < best) {
      best = d;
      *nearest = static_cast<int>(i);
    }
  }
  return best;
}

int Guidance::NearestOpen(int cell) const {
  if (closed_[cell] == 0) return cell;
  const int r = static_cast<int>(std::ceil((options_.blocked_radius_m + 1.0) / options_.cell_m));
  const int x = cell % nx_, y = cell / nx_;
  int best = -1;
  int best_d2 = std::numeric_limits<int>::max();
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      const int xx = x + dx, yy = y + dy;
      if (xx < 0 || yy < 0 || xx >= nx_ || yy >= ny_) continue;
      const int n = yy * nx_ + xx;
      const int d2 = dx * dx + dy * dy;
      if (closed_[n] == 0 && d2 < best_d2) {
        best_d2 = d2;
        best = n;
      }
    }
  }
  return best;
}

bool Guidance::Search(const Eigen::Vector3d& p_WV, std::vector<Eigen::Vector3d>* path,
                      std::vector<double>* remaining, std::vector<int>* cells) {
  ++stats_.searches;
  stats_.last_expansions = 0;
  path->clear();
  remaining->clear();
  cells->clear();
  const int c0 = CellOf(p_WV.x(), p_WV.y());
  const int c1 = CellOf(p_WG_.x(), p_WG_.y());
  if (c0 < 0 || c1 < 0) return false;
  const int start = NearestOpen(c0), goal = NearestOpen(c1);
  if (start < 0 || goal < 0) return false;
  if (++stamp_ == 0) {  // wrapped: forget every stamp
    std::fill(visit_stamp_.begin(), visit_stamp_.end(), 0);
    stamp_ = 1;
  }
  // A* in cell units, octile heuristic; the stamp marks cells seen in this search, the sign
  // bit of g marks closed ones (g < 0: expanded).
  const int gx = goal % nx_, gy = goal / nx_;
  auto h = [&](int cell) {
    const int dx = std::abs(cell % nx_ - gx), dy = std::abs(cell / nx_ - gy);
    return static_cast<float>(std::max(dx, dy) + (std::sqrt(2.0) - 1.0) * std::min(dx, dy));
  };
  using Entry = std::pair<float, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  visit_stamp_[start] = stamp_;
  g_[start] = 0.0f;
  parent_[start] = -1;
  open.push({h(start), start});
  constexpr float kDiagonal = 1.41421356f;
  bool found = false;
  while (!open.empty()) {
    const auto [f, cell] = open.top();
    open.pop();
    if (g_[cell] < 0.0f) continue;  // already expanded
    const float g = g_[cell];
    if (f > g + h(cell) + 1e-4f) continue;  // stale entry
    g_[cell] = -g - 1.0f;                   // expanded; -(g + 1) keeps 0 distinguishable
    ++stats_.last_expansions;
    if (cell == goal) {
      found = true;
      break;
    }
    const int x = cell % nx_, y = cell / nx_;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const int xx = x + dx, yy = y + dy;
        if (xx < 0 || yy < 0 || xx >= nx_ || yy >= ny_) continue;
        const int n = yy * nx_ + xx;
        if (closed_[n] > 0) continue;
        if (dx != 0 && dy != 0 && (closed_[y * nx_ + xx] > 0 || closed_[yy * nx_ + x] > 0)) {
          continue;  // no corner cutting
        }
        const float gn = g + (dx != 0 && dy != 0 ? kDiagonal : 1.0f);
        if (visit_stamp_[n] == stamp_) {
          if (g_[n] < 0.0f || g_[n] <= gn) continue;
        }
        visit_stamp_[n] = stamp_;
        g_[n] = gn;
        parent_[n] = cell;
        open.push({gn + h(n), n});
      }
    }
  }
  if (!found) return false;
  for (int cell = goal; cell >= 0; cell = parent_[cell]) cells->push_back(cell);
  std::reverse(cells->begin(), cells->end());
  const double z = p_WV.z();
  for (int cell : *cells) {
    const Eigen::Vector2d c = Centre(cell);
    path->emplace_back(c.x(), c.y(), z);
  }
  path->emplace_back(p_WG_.x(), p_WG_.y(), z);
  remaining->assign(path->size(), 0.0);
  for (int i = static_cast<int>(path->size()) - 2; i >= 0; --i) {
    (*remaining)[i] = (*remaining)[i + 1] + ((*path)[i + 1] - (*path)[i]).head<2>().norm();
  }
  return true;
}

void Guidance::Update(const Eigen::Vector3d& p_WV, double t_s, const DepthHistory* history) {
  if (!options_.enabled || !has_goal_ || nx_ == 0) return;
  ARCNAV_THROW_UNLESS(p_WV.allFinite(), "guidance: non-finite vehicle position");
  if (options_.stall_s > 0.0 && !path_.empty()) {
    const double cost = CostToGo(p_WV);
    if (cost < best_cost_ - 1.0 || best_t_s_ > t_s) {
      best_cost_ = cost;
      best_t_s_ = t_s;
    } else if (t_s - best_t_s_ > options_.stall_s) {
      Stall(p_WV);
      best_cost_ = std::numeric_limits<double>::infinity();
      best_t_s_ = t_s;
    }
  }
  const std::uint32_t mask = SliceMask(p_WV.z());
  if (mask != mask_) {
    mask_ = mask;
    RebuildBlocked();
    dirty_ = true;
    path_blocked_ = !PathOpen();
  } else if (!new_raw_.empty()) {
    for (int cell : new_raw_) MarkBlocked(cell);
    stats_.blocked_cells += static_cast<int>(new_raw_.size());
    new_raw_.clear();
    dirty_ = true;
    path_blocked_ = path_blocked_ || !PathOpen();
  }
  if (options_.clear_seen_free_m > 0.0 && history != nullptr) ClearSeenFree(p_WV, *history);
  int nearest = 0;
  const double off_path = path_.empty() ? 0.0 : DistanceToPath(p_WV.head<2>(), &nearest);
  const bool due = dirty_ && t_s - last_search_s_ >= options_.replan_period_s;
  const bool left = !path_.empty() && off_path > options_.leave_distance_m;
  const bool must =
      path_blocked_ || left || (path_.empty() && t_s - last_search_s_ >= options_.replan_period_s);
  if (!must && !due) {
    DropBehind(nearest);  // keep the path
    return;
  }
  last_search_s_ = t_s;
  dirty_ = false;
  std::vector<Eigen::Vector3d> path;
  std::vector<double> remaining;
  std::vector<int> cells;
  const bool found = Search(p_WV, &path, &remaining, &cells);
  const bool keep_old =
      found && !path_.empty() && !path_blocked_ && !left &&
      remaining.front() + options_.switch_margin_m >= remaining_[nearest] + off_path;
  path_blocked_ = false;
  if (keep_old) {
    DropBehind(nearest);
    return;
  }
  if (found && !path_.empty()) ++stats_.path_switches;
  path_.swap(path);
  remaining_.swap(remaining);
  path_cells_.swap(cells);
}

void Guidance::DropBehind(int nearest) {
  if (nearest <= 0) return;
  path_.erase(path_.begin(), path_.begin() + nearest);
  remaining_.erase(remaining_.begin(), remaining_.begin() + nearest);
  const int cells = static_cast<int>(path_cells_.size());
  path_cells_.erase(path_cells_.begin(), path_cells_.begin() + std::min(nearest, cells));
}

void Guidance::Stall(const Eigen::Vector3d& p_WV) {
  ++stats_.stalls;
  int nearest = 0;
  DistanceToPath(p_WV.head<2>(), &nearest);
  const int cells = static_cast<int>(path_cells_.size());
  for (int i = std::min(nearest, cells); i < cells; ++i) {
    const double along = remaining_[nearest] - remaining_[i];
    if (along > options_.stall_block_m) break;
    const int cell = path_cells_[i];
    if (along < 0.75 || stalled_[cell]) continue;
    stalled_[cell] = 1;
    if (!raw_[cell]) {
      raw_[cell] = 1;
      new_raw_.push_back(cell);
    }
  }
  path_blocked_ = true;
}

bool Guidance::Visible(const Eigen::Vector3d& a_W, const Eigen::Vector3d& b_W) const {
  if (nx_ == 0) return true;
  const Eigen::Vector2d a = a_W.head<2>(), b = b_W.head<2>();
  const double length = (b - a).norm();
  const double skip = options_.blocked_radius_m + options_.cell_m;
  const double step = 0.5 * options_.cell_m;
  const int n = static_cast<int>(std::ceil(length / step));
  if (n == 0) return true;
  // Samples every half cell along a–b, the ends' skip left out, walked in cell coordinates
  // (one multiply-add per axis and sample: this is the hottest loop of a planning round).
  const double inv_cell = 1.0 / options_.cell_m;
  const double fx0 = (a.x() - origin_.x()) * inv_cell, fy0 = (a.y() - origin_.y()) * inv_cell;
  const double dfx = (b.x() - a.x()) * inv_cell / n, dfy = (b.y() - a.y()) * inv_cell / n;
  const int first = static_cast<int>(std::ceil(skip / length * n));
  const int last = n - first;
  for (int i = first; i <= last; ++i) {
    const double fx = fx0 + dfx * i, fy = fy0 + dfy * i;
    if (!(fx >= 0.0 && fy >= 0.0 && fx < nx_ && fy < ny_)) continue;
    if (closed_[static_cast<int>(fy) * nx_ + static_cast<int>(fx)] > 0) return false;
  }
  return true;
}

double Guidance::SightDistance(const Eigen::Vector3d& p_W, double max_length_m,
                               double min_bend_rad) const {
  if (path_.empty()) return max_length_m;
  double seen = 0.0;
  std::size_t last = 0;
  for (std::size_t i = 0; i < path_.size(); ++i) {
    const double along = remaining_.front() - remaining_[i];
    if (along > max_length_m) return max_length_m;
    if (!Visible(p_W, path_[i])) break;
    seen = along;
    last = i;
    if (i + 1 == path_.size()) return max_length_m;  // the goal is in sight
  }
  // The bend where the path leaves the view.
  std::size_t next = last;
  while (next + 1 < path_.size() && remaining_[last] - remaining_[next] < 2.0) ++next;
  const Eigen::Vector2d in = (path_[last] - p_W).head<2>(),
                        out = (path_[next] - path_[last]).head<2>();
  if (in.norm() < 1e-6 || out.norm() < 1e-6) return seen;
  const double bend = std::acos(std::clamp(in.dot(out) / (in.norm() * out.norm()), -1.0, 1.0));
  return bend > min_bend_rad ? seen : max_length_m;
}

Eigen::Vector3d Guidance::PointAhead(double along_m) const {
  for (std::size_t i = 0; i < path_.size(); ++i) {
    if (remaining_.front() - remaining_[i] >= along_m) return path_[i];
  }
  return path_.empty() ? p_WG_ : path_.back();
}

double Guidance::CostToGo(const Eigen::Vector3d& p_W) const {
  const double dz = p_WG_.z() - p_W.z();
  if (path_.empty()) return (p_WG_ - p_W).norm();
  // Candidates in increasing order of |p − q| + L(q); the first visible one is the minimum.
  // A heap, not a sort: the first few candidates are usually visible.
  const Eigen::Vector2d p = p_W.head<2>();
  std::vector<std::pair<double, int>>& keys = cost_keys_;
  keys.resize(path_.size());
  for (std::size_t i = 0; i < path_.size(); ++i) {
    keys[i] = {(path_[i].head<2>() - p).norm() + remaining_[i], static_cast<int>(i)};
  }
  const auto later = [](const std::pair<double, int>& x, const std::pair<double, int>& y) {
    return x > y;  // a min-heap of (key, index): ties by index, as a sort would order them
  };
  std::make_heap(keys.begin(), keys.end(), later);
  for (auto end = keys.end(); end != keys.begin(); --end) {
    std::pop_heap(keys.begin(), end, later);
    const auto& [key, i] = *(end - 1);
    if (Visible(p_W, path_[i])) return std::hypot(key, dz);
  }
  // Nothing of the path in sight: back to its start, then along it.
  return std::hypot(2.0 * (path_.front().head<2>() - p).norm() + remaining_.front(), dz);
}

}  // namespace arcnav
