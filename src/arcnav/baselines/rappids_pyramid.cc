#include "arcnav/baselines/rappids_pyramid.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include "arcnav/baselines/mueller_polynomial.h"
#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {
namespace {

std::array<double, 6> Row(const Eigen::Matrix<double, 3, 6>& c, int i) {
  std::array<double, 6> r{};
  for (int k = 0; k < 6; ++k) r[k] = c(i, k);
  return r;
}

std::array<double, 6> Dot(const Eigen::Vector3d& n, const Eigen::Matrix<double, 3, 6>& c) {
  std::array<double, 6> r{};
  for (int k = 0; k < 6; ++k) r[k] = n.dot(c.col(k));
  return r;
}

// Tolerance on margins so that a pyramid grown at a point contains it exactly at the base.
constexpr double kMarginSlack = 1e-9;

}  // namespace

void RappidsCollisionOptions::Validate(const std::string& path) const {
  CheckInRange(path + ".r_plan_m", r_plan_m, 1e-3, 10.0);
  CheckInRange(path + ".min_collision_distance_m", min_collision_distance_m, 0.0, 100.0);
  if (min_collision_distance_m <= r_plan_m) {
    throw InputError(path + ".min_collision_distance_m: must exceed r_plan_m");
  }
  CheckAtLeast(path + ".buffer_px", buffer_px, 0);
  CheckInRange(path + ".max_pyramids_per_section", max_pyramids_per_section, 1, 1000);
}

double Pyramid::SignedDistance(const Eigen::Vector3d& p_C) const {
  double d = base_depth_m - p_C.z();
  for (const Eigen::Vector3d& n : n_C) d = std::min(d, n.dot(p_C));
  return d;
}

Eigen::Vector3d CameraPolynomial::At(double t) const {
  Eigen::Vector3d r = Eigen::Vector3d::Zero();
  for (int k = 5; k >= 0; --k) r = r * t + c_C.col(k);
  return r;
}

CameraPolynomial CameraPolynomial::FromWorld(const MuellerTrajectory& trajectory,
                                             const Eigen::Isometry3d& X_WC) {
  CameraPolynomial p;
  const Eigen::Matrix3d R_CW = X_WC.linear().transpose();
  p.c_C = R_CW * trajectory.coefficients();
  p.c_C.col(0) = R_CW * (trajectory.coefficients().col(0) - X_WC.translation());
  p.duration_s = trajectory.duration_s();
  return p;
}

PyramidPartitioner::PyramidPartitioner(const DepthFrame& frame,
                                       const RappidsCollisionOptions& options)
    : options_(options) {
  options_.Validate();
  Reset(frame);
}

void PyramidPartitioner::Reset(const DepthFrame& frame) {
  const CameraIntrinsics& k = frame.intrinsics;
  ARCNAV_THROW_UNLESS(
      k.width_px > 0 && k.height_px > 0 &&
          frame.depth_m.size() == static_cast<std::size_t>(k.width_px) * k.height_px,
      "PyramidPartitioner: depth image size does not match the intrinsics");
  frame_ = &frame;
  tables_built_ = false;
  pyramids_.clear();
  containment_checks_ = pyramids_grown_ = grow_failures_ = 0;
}

// Built on the first pyramid growth, not per frame: rounds that grow none (goal reached, or
// every examined candidate input-infeasible) skip the ≈ 0.5 ms.
void PyramidPartitioner::BuildTables() const {
  if (tables_built_) return;
  tables_built_ = true;
  // The level buffers are reused from frame to frame (resize keeps their storage): fresh
  // allocations of these ≈ 7 MB page-fault every frame, which cost ≈ 5 ms here.
  const CameraIntrinsics& k = frame_->intrinsics;
  const int w = k.width_px, h = k.height_px;
  const std::size_t size = static_cast<std::size_t>(w) * h;
  const int row_levels = std::bit_width(static_cast<unsigned>(w));
  const int col_levels = std::bit_width(static_cast<unsigned>(h));
  row_min_.resize(row_levels);
  col_min_.resize(col_levels);
  for (auto& level : row_min_) level.resize(size);
  for (auto& level : col_min_) level.resize(size);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * w + u;
      row_min_[0][i] = col_min_[0][i] = EffectiveDepth(u, v);
    }
  }
  for (int l = 1; l < row_levels; ++l) {
    const std::vector<float>& prev = row_min_[l - 1];
    std::vector<float>& next = row_min_[l];
    const int half = 1 << (l - 1);
    for (int v = 0; v < h; ++v) {
      const std::size_t r = static_cast<std::size_t>(v) * w;
      for (int u = 0; u + (1 << l) <= w; ++u)
        next[r + u] = std::min(prev[r + u], prev[r + u + half]);
    }
  }
  for (int l = 1; l < col_levels; ++l) {
    const std::vector<float>& prev = col_min_[l - 1];
    std::vector<float>& next = col_min_[l];
    const std::size_t half = static_cast<std::size_t>(1 << (l - 1)) * w;
    for (int v = 0; v + (1 << l) <= h; ++v) {
      const std::size_t r = static_cast<std::size_t>(v) * w;
      for (int u = 0; u < w; ++u) next[r + u] = std::min(prev[r + u], prev[r + u + half]);
    }
  }
}

float PyramidPartitioner::RowMin(int v, int u0, int u1) const {
  const int l = std::bit_width(static_cast<unsigned>(u1 - u0 + 1)) - 1;
  const std::vector<float>& t = row_min_[l];
  const std::size_t r = static_cast<std::size_t>(v) * frame_->intrinsics.width_px;
  return std::min(t[r + u0], t[r + u1 - (1 << l) + 1]);
}

float PyramidPartitioner::ColMin(int u, int v0, int v1) const {
  const int l = std::bit_width(static_cast<unsigned>(v1 - v0 + 1)) - 1;
  const std::vector<float>& t = col_min_[l];
  const std::size_t w = frame_->intrinsics.width_px;
  return std::min(t[v0 * w + u], t[(v1 - (1 << l) + 1) * w + u]);
}

float PyramidPartitioner::EffectiveDepth(int u, int v) const {
  const float d = frame_->Depth(u, v);
  if (d > 0.0f) return d;
  return options_.no_return_is_free ? static_cast<float>(frame_->intrinsics.max_range_m) : 0.0f;
}

bool PyramidPartitioner::RectFree(int u0, int u1, int v0, int v1, float base) const {
  if (u1 - u0 >= v1 - v0) {
    for (int v = v0; v <= v1; ++v) {
      if (RowMin(v, u0, u1) < base) return false;
    }
  } else {
    for (int u = u0; u <= u1; ++u) {
      if (ColMin(u, v0, v1) < base) return false;
    }
  }
  return true;
}

Pyramid PyramidPartitioner::MakePyramid(int u0, int u1, int v0, int v1, double base) const {
  const CameraIntrinsics& k = frame_->intrinsics;
  Pyramid p;
  p.u_min = u0;
  p.u_max = u1;
  p.v_min = v0;
  p.v_max = v1;
  p.base_depth_m = base;
  // Side planes through the outer pixel edges (pixel u covers [u − 0.5, u + 0.5]).
  const double xl = (u0 - 0.5 - k.cx_px) / k.fx_px;
  const double xr = (u1 + 0.5 - k.cx_px) / k.fx_px;
  const double yt = (v0 - 0.5 - k.cy_px) / k.fy_px;
  const double yb = (v1 + 0.5 - k.cy_px) / k.fy_px;
  p.n_C[0] = Eigen::Vector3d(1.0, 0.0, -xl).normalized();
  p.n_C[1] = Eigen::Vector3d(-1.0, 0.0, xr).normalized();
  p.n_C[2] = Eigen::Vector3d(0.0, 1.0, -yt).normalized();
  p.n_C[3] = Eigen::Vector3d(0.0, -1.0, yb).normalized();
  return p;
}

std::optional<Pyramid> PyramidPartitioner::GrowPyramid(const Eigen::Vector3d& p_C) const {
  const CameraIntrinsics& k = frame_->intrinsics;
  const double r = options_.r_plan_m;
  const double z = p_C.z();
  if (!p_C.allFinite() || z - r <= 0.0) return std::nullopt;
  const double base = z + r;
  if (base > k.max_range_m) return std::nullopt;  // nothing is known beyond the range
  const double u_c = k.cx_px + k.fx_px * p_C.x() / z;
  const double v_c = k.cy_px + k.fy_px * p_C.y() / z;
  if (u_c < -0.5 || u_c >= k.width_px - 0.5 || v_c < -0.5 || v_c >= k.height_px - 0.5) {
    return std::nullopt;
  }
  // Footprint: the narrowest pixel rectangle whose side planes (through the optical centre)
  // keep distance r from p_C — the planes tangent to the sphere. For a plane x = s·z the
  // distance of (x, z) is |x − s z| / √(1 + s²); equal to r at the two roots of
  // (z² − r²) s² − 2 x z s + x² − r² = 0 (same in y).
  auto tangents = [&](double x, double* lo, double* hi) {
    const double a = z * z - r * r;
    const double q = r * std::sqrt(std::max(x * x + a, 0.0));
    *lo = (x * z - q) / a;
    *hi = (x * z + q) / a;
  };
  double x_lo, x_hi, y_lo, y_hi;
  tangents(p_C.x(), &x_lo, &x_hi);
  tangents(p_C.y(), &y_lo, &y_hi);
  auto to_px = [](double c, double f, double x, int size) {
    return static_cast<int>(std::clamp(std::floor(c + f * x + 0.5), 0.0, size - 1.0));
  };
  const int fu0 = to_px(k.cx_px, k.fx_px, x_lo, k.width_px);
  const int fu1 = to_px(k.cx_px, k.fx_px, x_hi, k.width_px);
  const int fv0 = to_px(k.cy_px, k.fy_px, y_lo, k.height_px);
  const int fv1 = to_px(k.cy_px, k.fy_px, y_hi, k.height_px);
  BuildTables();
  const int b = options_.buffer_px;
  const float base_f = static_cast<float>(base);
  if (!RectFree(std::max(fu0 - b, 0), std::min(fu1 + b, k.width_px - 1), std::max(fv0 - b, 0),
                std::min(fv1 + b, k.height_px - 1), base_f)) {
    return std::nullopt;
  }
  int u0 = fu0, u1 = fu1, v0 = fv0, v1 = fv1;
  // grow[e]: edge e (left, right, top, bottom) may still grow; hit[e]: it stopped on an obstacle.
  std::array<bool, 4> grow{true, true, true, true};
  std::array<bool, 4> hit{false, false, false, false};
  while (grow[0] || grow[1] || grow[2] || grow[3]) {
    if (grow[0]) {
      if (u0 == 0)
        grow[0] = false;
      else if (RectFree(u0 - 1, u0 - 1, v0, v1, base_f))
        --u0;
      else
        grow[0] = false, hit[0] = true;
    }
    if (grow[1]) {
      if (u1 == k.width_px - 1)
        grow[1] = false;
      else if (RectFree(u1 + 1, u1 + 1, v0, v1, base_f))
        ++u1;
      else
        grow[1] = false, hit[1] = true;
    }
    if (grow[2]) {
      if (v0 == 0)
        grow[2] = false;
      else if (RectFree(u0, u1, v0 - 1, v0 - 1, base_f))
        --v0;
      else
        grow[2] = false, hit[2] = true;
    }
    if (grow[3]) {
      if (v1 == k.height_px - 1)
        grow[3] = false;
      else if (RectFree(u0, u1, v1 + 1, v1 + 1, base_f))
        ++v1;
      else
        grow[3] = false, hit[3] = true;
    }
  }
  // Shrink: keep the search buffer between each side plane and the obstacle that stopped it.
  if (hit[0]) u0 = std::min(u0 + b, fu0);
  if (hit[1]) u1 = std::max(u1 - b, fu1);
  if (hit[2]) v0 = std::min(v0 + b, fv0);
  if (hit[3]) v1 = std::max(v1 - b, fv1);
  return MakePyramid(u0, u1, v0, v1, base);
}

bool PyramidPartitioner::SectionInside(const Pyramid& pyramid, const CameraPolynomial& poly,
                                       double t_a, double t_b, double margin_m) {
  const Eigen::Vector3d pa = poly.At(t_a), pb = poly.At(t_b);
  const double limit = margin_m - kMarginSlack;
  // Depth is monotonic on the section: the deeper end is the deepest point.
  if (pyramid.base_depth_m - std::max(pa.z(), pb.z()) < limit) return false;
  // Cheap rejection at the ends before the root-based minima.
  for (const Eigen::Vector3d& n : pyramid.n_C) {
    if (n.dot(pa) < limit || n.dot(pb) < limit) return false;
  }
  for (const Eigen::Vector3d& n : pyramid.n_C) {
    if (MinimumOnInterval(Dot(n, poly.c_C), t_a, t_b).value < limit) return false;
  }
  return true;
}

bool PyramidPartitioner::IsCollisionFree(const MuellerTrajectory& trajectory_W) {
  return IsCollisionFree(CameraPolynomial::FromWorld(trajectory_W, frame_->X_WC));
}

bool PyramidPartitioner::IsCollisionFree(const CameraPolynomial& poly) {
  const double T = poly.duration_s;
  const double d_min = options_.min_collision_distance_m;
  const std::array<double, 6> z = Row(poly.c_C, 2);
  std::array<double, 5> dz{};
  for (int k = 1; k < 6; ++k) dz[k - 1] = k * z[k];
  std::vector<double> knots{0.0};
  for (double t : RealRootsInInterval(dz, 0.0, T)) {
    if (t > knots.back() && t < T) knots.push_back(t);
  }
  if (T > knots.back()) knots.push_back(T);
  for (std::size_t i = 1; i < knots.size(); ++i) {
    double t_a = knots[i - 1], t_b = knots[i];
    const double za = EvaluatePolynomial(z, t_a), zb = EvaluatePolynomial(z, t_b);
    if (std::max(za, zb) < d_min) continue;  // near field: not checked
    if (std::min(za, zb) < d_min) {
      // Keep only the part at depth >= d_min (one crossing: the section is monotonic).
      std::array<double, 6> shifted = z;
      shifted[0] -= d_min;
      const PolynomialRoots cross = RealRootsInInterval(shifted, t_a, t_b);
      const double t_c = cross.empty() ? (za < zb ? t_a : t_b) : cross.front();
      if (za < zb)
        t_a = t_c;
      else
        t_b = t_c;
    }
    if (!SectionCovered(poly, t_a, t_b, za > zb)) return false;
  }
  return true;
}

int PyramidPartitioner::PyramidAt(const Eigen::Vector3d& p_C, int exclude) {
  const double limit = options_.r_plan_m - kMarginSlack;
  for (int i = static_cast<int>(pyramids_.size()) - 1; i >= 0; --i) {
    ++containment_checks_;
    if (i != exclude && pyramids_[i].SignedDistance(p_C) >= limit) return i;
  }
  std::optional<Pyramid> grown = GrowPyramid(p_C);
  if (!grown || grown->SignedDistance(p_C) < limit) {
    ++grow_failures_;
    return -1;
  }
  ++pyramids_grown_;
  pyramids_.push_back(*grown);
  return static_cast<int>(pyramids_.size()) - 1;
}

bool PyramidPartitioner::SectionCovered(const CameraPolynomial& poly, double t_a, double t_b,
                                        bool deep_at_a) {
  const double r = options_.r_plan_m;
  // Walk from the deepest point toward the shallow end: each pyramid (one holding the current
  // point with margin r, an existing one or one grown there) covers the section until the
  // trajectory comes within r of one of its side planes; the base needs no test on the way,
  // the depth only decreases. The exit point starts the next pyramid.
  double t = deep_at_a ? t_a : t_b;
  const double t_end = deep_at_a ? t_b : t_a;
  int previous = -1;
  for (int step = 0; step < options_.max_pyramids_per_section; ++step) {
    const int index = PyramidAt(poly.At(t), previous);
    if (index < 0) return false;
    const Pyramid* pyramid = &pyramids_[index];
    ++containment_checks_;
    const double lo = std::min(t, t_end), hi = std::max(t, t_end);
    double exit = t_end;
    bool exits = false;
    for (const Eigen::Vector3d& n : pyramid->n_C) {
      std::array<double, 6> f = Dot(n, poly.c_C);
      f[0] -= r - kMarginSlack;
      // Leaving at once (tangent at the start, heading out): no progress with this pyramid.
      const double probe = deep_at_a ? std::min(t + 1e-7, hi) : std::max(t - 1e-7, lo);
      if (EvaluatePolynomial(f, probe) < 0.0) return false;
      for (double root : RealRootsInInterval(f, lo, hi)) {
        if (std::abs(root - t) <= 1e-9) continue;
        if (deep_at_a ? root < exit : root > exit) exit = root, exits = true;
      }
    }
    if (!exits) return true;
    if (std::abs(exit - t) <= 1e-6) return false;  // no progress
    t = exit;
    previous = index;
  }
  return false;  // more pyramids than allowed: treated as blocked (conservative)
}

}  // namespace arcnav
