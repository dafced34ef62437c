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
// Block size of the minimum tables [px].
constexpr int kBlockPx = 16;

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

// Built on the first footprint test, not per frame: rounds that test none (goal reached, or
// every examined candidate rejected by its limits) skip it.
void PyramidPartitioner::BuildTables() const {
  if (tables_built_) return;
  tables_built_ = true;
  const CameraIntrinsics& k = frame_->intrinsics;
  const int w = k.width_px, h = k.height_px;
  const int nu = (w + kBlockPx - 1) / kBlockPx, nv = (h + kBlockPx - 1) / kBlockPx;
  // resize keeps the storage from frame to frame.
  depth_.resize(static_cast<std::size_t>(w) * h);
  row_blocks_.resize(static_cast<std::size_t>(nu) * h);
  col_blocks_.resize(static_cast<std::size_t>(nv) * w);
  const float no_return = options_.no_return_is_free ? static_cast<float>(k.max_range_m) : 0.0f;
  const float* in = frame_->depth_m.data();
  for (std::size_t i = 0; i < depth_.size(); ++i) depth_[i] = in[i] > 0.0f ? in[i] : no_return;
  for (int v = 0; v < h; ++v) {
    const float* row = depth_.data() + static_cast<std::size_t>(v) * w;
    for (int b = 0; b < nu; ++b) {
      float m = row[b * kBlockPx];
      for (int u = b * kBlockPx + 1; u < std::min((b + 1) * kBlockPx, w); ++u) {
        m = std::min(m, row[u]);
      }
      row_blocks_[static_cast<std::size_t>(v) * nu + b] = m;
    }
  }
  for (int b = 0; b < nv; ++b) {
    float* out = col_blocks_.data() + static_cast<std::size_t>(b) * w;
    std::copy_n(depth_.data() + static_cast<std::size_t>(b) * kBlockPx * w, w, out);
    for (int v = b * kBlockPx + 1; v < std::min((b + 1) * kBlockPx, h); ++v) {
      const float* row = depth_.data() + static_cast<std::size_t>(v) * w;
      for (int u = 0; u < w; ++u) out[u] = std::min(out[u], row[u]);
    }
  }
}

bool PyramidPartitioner::RowFree(int v, int u0, int u1, float base) const {
  const int w = frame_->intrinsics.width_px;
  const float* row = depth_.data() + static_cast<std::size_t>(v) * w;
  const int b0 = u0 / kBlockPx, b1 = u1 / kBlockPx;
  if (b1 - b0 <= 1) {
    for (int u = u0; u <= u1; ++u) {
      if (row[u] < base) return false;
    }
    return true;
  }
  for (int u = u0; u < (b0 + 1) * kBlockPx; ++u) {
    if (row[u] < base) return false;
  }
  const int nu = (w + kBlockPx - 1) / kBlockPx;
  const float* blocks = row_blocks_.data() + static_cast<std::size_t>(v) * nu;
  for (int b = b0 + 1; b < b1; ++b) {
    if (blocks[b] < base) return false;
  }
  for (int u = b1 * kBlockPx; u <= u1; ++u) {
    if (row[u] < base) return false;
  }
  return true;
}

bool PyramidPartitioner::ColFree(int u, int v0, int v1, float base) const {
  const std::size_t w = frame_->intrinsics.width_px;
  const float* col = depth_.data() + u;
  const int b0 = v0 / kBlockPx, b1 = v1 / kBlockPx;
  if (b1 - b0 <= 1) {
    for (int v = v0; v <= v1; ++v) {
      if (col[v * w] < base) return false;
    }
    return true;
  }
  for (int v = v0; v < (b0 + 1) * kBlockPx; ++v) {
    if (col[v * w] < base) return false;
  }
  const float* blocks = col_blocks_.data() + u;
  for (int b = b0 + 1; b < b1; ++b) {
    if (blocks[b * w] < base) return false;
  }
  for (int v = b1 * kBlockPx; v <= v1; ++v) {
    if (col[v * w] < base) return false;
  }
  return true;
}

float PyramidPartitioner::EffectiveDepth(int u, int v) const {
  const float d = frame_->Depth(u, v);
  if (d > 0.0f) return d;
  return options_.no_return_is_free ? static_cast<float>(frame_->intrinsics.max_range_m) : 0.0f;
}

bool PyramidPartitioner::RectFree(int u0, int u1, int v0, int v1, float base) const {
  if (u1 - u0 >= v1 - v0) {
    for (int v = v0; v <= v1; ++v) {
      if (!RowFree(v, u0, u1, base)) return false;
    }
  } else {
    for (int u = u0; u <= u1; ++u) {
      if (!ColFree(u, v0, v1, base)) return false;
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

bool PyramidPartitioner::Footprint(const Eigen::Vector3d& p_C, double r, int* u0, int* u1, int* v0,
                                   int* v1) const {
  const CameraIntrinsics& k = frame_->intrinsics;
  const double z = p_C.z();
  if (!p_C.allFinite() || z - r <= 0.0) return false;
  const double u_c = k.cx_px + k.fx_px * p_C.x() / z;
  const double v_c = k.cy_px + k.fy_px * p_C.y() / z;
  if (u_c < -0.5 || u_c >= k.width_px - 0.5 || v_c < -0.5 || v_c >= k.height_px - 0.5) {
    return false;
  }
  // The narrowest pixel rectangle whose side planes (through the optical centre) keep distance
  // r from p_C — the planes tangent to the sphere. For a plane x = s·z the distance of (x, z)
  // is |x − s z| / √(1 + s²); equal to r at the two roots of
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
  *u0 = to_px(k.cx_px, k.fx_px, x_lo, k.width_px);
  *u1 = to_px(k.cx_px, k.fx_px, x_hi, k.width_px);
  *v0 = to_px(k.cy_px, k.fy_px, y_lo, k.height_px);
  *v1 = to_px(k.cy_px, k.fy_px, y_hi, k.height_px);
  return true;
}

std::optional<Pyramid> PyramidPartitioner::GrowPyramid(const Eigen::Vector3d& p_C) const {
  PyramidVerdict why;
  return Grow(p_C, &why);
}

std::optional<Pyramid> PyramidPartitioner::Grow(const Eigen::Vector3d& p_C,
                                                PyramidVerdict* why) const {
  const CameraIntrinsics& k = frame_->intrinsics;
  const double r = options_.r_plan_m;
  *why = PyramidVerdict::kOutsideView;
  const double base = p_C.z() + r;
  if (!(base <= k.max_range_m)) return std::nullopt;  // nothing is known beyond the range
  int fu0, fu1, fv0, fv1;
  if (!Footprint(p_C, r, &fu0, &fu1, &fv0, &fv1)) return std::nullopt;
  BuildTables();
  const int b = options_.buffer_px;
  const float base_f = static_cast<float>(base);
  if (!RectFree(std::max(fu0 - b, 0), std::min(fu1 + b, k.width_px - 1), std::max(fv0 - b, 0),
                std::min(fv1 + b, k.height_px - 1), base_f)) {
    *why = PyramidVerdict::kObstacle;
    return std::nullopt;
  }
  *why = PyramidVerdict::kFree;
  int u0 = fu0, u1 = fu1, v0 = fv0, v1 = fv1;
  // grow[e]: edge e (left, right, top, bottom) may still grow; hit[e]: it stopped on an obstacle.
  std::array<bool, 4> grow{true, true, true, true};
  std::array<bool, 4> hit{false, false, false, false};
  while (grow[0] || grow[1] || grow[2] || grow[3]) {
    if (grow[0]) {
      if (u0 == 0)
        grow[0] = false;
      else if (ColFree(u0 - 1, v0, v1, base_f))
        --u0;
      else
        grow[0] = false, hit[0] = true;
    }
    if (grow[1]) {
      if (u1 == k.width_px - 1)
        grow[1] = false;
      else if (ColFree(u1 + 1, v0, v1, base_f))
        ++u1;
      else
        grow[1] = false, hit[1] = true;
    }
    if (grow[2]) {
      if (v0 == 0)
        grow[2] = false;
      else if (RowFree(v0 - 1, u0, u1, base_f))
        --v0;
      else
        grow[2] = false, hit[2] = true;
    }
    if (grow[3]) {
      if (v1 == k.height_px - 1)
        grow[3] = false;
      else if (RowFree(v1 + 1, u0, u1, base_f))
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

PyramidVerdict PyramidPartitioner::PointHoldable(const Eigen::Vector3d& p_C) const {
  // A pyramid holding p_C with margin r − slack (PyramidAt's test) has its base at least
  // z + r − slack deep, at most at the range, and side planes outside the tangent planes of
  // that radius: its rectangle contains this footprint, every pixel of which is therefore at
  // least that deep.
  const double r = options_.r_plan_m - kMarginSlack;
  const double base = p_C.z() + r;
  if (!(base <= frame_->intrinsics.max_range_m)) return PyramidVerdict::kOutsideView;
  int u0, u1, v0, v1;
  if (!Footprint(p_C, r, &u0, &u1, &v0, &v1)) return PyramidVerdict::kOutsideView;
  BuildTables();
  return RectFree(u0, u1, v0, v1, static_cast<float>(base)) ? PyramidVerdict::kFree
                                                            : PyramidVerdict::kObstacle;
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

PyramidVerdict PyramidPartitioner::Check(const MuellerTrajectory& trajectory_W) {
  return Check(CameraPolynomial::FromWorld(trajectory_W, frame_->X_WC));
}

bool PyramidPartitioner::IsCollisionFree(const MuellerTrajectory& trajectory_W) {
  return Check(trajectory_W) == PyramidVerdict::kFree;
}

bool PyramidPartitioner::IsCollisionFree(const CameraPolynomial& poly) {
  return Check(poly) == PyramidVerdict::kFree;
}

PyramidVerdict PyramidPartitioner::Check(const CameraPolynomial& poly) {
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
    const PyramidVerdict section = SectionCovered(poly, t_a, t_b, za > zb);
    if (section != PyramidVerdict::kFree) return section;
  }
  return PyramidVerdict::kFree;
}

int PyramidPartitioner::PyramidAt(const Eigen::Vector3d& p_C, int exclude, PyramidVerdict* why) {
  const double limit = options_.r_plan_m - kMarginSlack;
  for (int i = static_cast<int>(pyramids_.size()) - 1; i >= 0; --i) {
    ++containment_checks_;
    if (i != exclude && pyramids_[i].SignedDistance(p_C) >= limit) return i;
  }
  return GrowAt(p_C, why);
}

int PyramidPartitioner::GrowAt(const Eigen::Vector3d& p_C, PyramidVerdict* why) {
  const double limit = options_.r_plan_m - kMarginSlack;
  std::optional<Pyramid> grown = Grow(p_C, why);
  if (!grown || grown->SignedDistance(p_C) < limit) {
    // A grown pyramid that does not hold its own point: its footprint was clamped at the
    // image border.
    if (grown) *why = PyramidVerdict::kOutsideView;
    ++grow_failures_;
    return -1;
  }
  ++pyramids_grown_;
  pyramids_.push_back(*grown);
  return static_cast<int>(pyramids_.size()) - 1;
}

PyramidVerdict PyramidPartitioner::FaceVerdict(const Pyramid& pyramid, int face) const {
  const CameraIntrinsics& k = frame_->intrinsics;
  const bool on_border = face == 0   ? pyramid.u_min == 0
                         : face == 1 ? pyramid.u_max == k.width_px - 1
                         : face == 2 ? pyramid.v_min == 0
                                     : pyramid.v_max == k.height_px - 1;
  return on_border ? PyramidVerdict::kOutsideView : PyramidVerdict::kObstacle;
}

PyramidPartitioner::Exit PyramidPartitioner::ExitFrom(const Pyramid& pyramid,
                                                      const CameraPolynomial& poly, double t,
                                                      double t_end) const {
  const double r = options_.r_plan_m;
  const bool deeper_first = t_end > t;  // walking forward in time
  const double lo = std::min(t, t_end), hi = std::max(t, t_end);
  Exit out{t_end, -1, false};
  for (int face = 0; face < 4; ++face) {
    std::array<double, 6> f = Dot(pyramid.n_C[face], poly.c_C);
    f[0] -= r - kMarginSlack;
    // Leaving at once (tangent at the start, heading out): no progress with this pyramid.
    const double probe = deeper_first ? std::min(t + 1e-7, hi) : std::max(t - 1e-7, lo);
    if (EvaluatePolynomial(f, probe) < 0.0) return {t, face, true};
    for (double root : RealRootsInInterval(f, lo, hi)) {
      if (std::abs(root - t) <= 1e-9) continue;
      if (deeper_first ? root < out.t : root > out.t) out.t = root, out.face = face;
    }
  }
  out.stuck = out.face >= 0 && std::abs(out.t - t) <= 1e-6;
  return out;
}

PyramidVerdict PyramidPartitioner::SectionCovered(const CameraPolynomial& poly, double t_a,
                                                  double t_b, bool deep_at_a) {
  // Walk from the deepest point toward the shallow end: each pyramid (one holding the current
  // point with margin r: the newest stored one, else one grown there) covers the section until
  // the trajectory comes within r of one of its side planes; the base needs no test on the
  // way, the depth only decreases. The exit point starts the next pyramid. A stored pyramid
  // that the trajectory leaves at once (it was grown elsewhere, and the point sits on one of
  // its faces) is no verdict: a pyramid grown at the point itself is tried before giving up.
  double t = deep_at_a ? t_a : t_b;
  const double t_end = deep_at_a ? t_b : t_a;
  int previous = -1;
  for (int step = 0; step < options_.max_pyramids_per_section; ++step) {
    PyramidVerdict why = PyramidVerdict::kObstacle;
    const Eigen::Vector3d p_C = poly.At(t);
    const long long grown_before = pyramids_grown_;
    int index = PyramidAt(p_C, previous, &why);
    if (index < 0) return why;
    ++containment_checks_;
    Exit exit = ExitFrom(pyramids_[index], poly, t, t_end);
    if (exit.stuck && pyramids_grown_ == grown_before) {
      const int fresh = GrowAt(p_C, &why);
      if (fresh >= 0) {
        ++containment_checks_;
        const Exit fresh_exit = ExitFrom(pyramids_[fresh], poly, t, t_end);
        if (!fresh_exit.stuck) index = fresh, exit = fresh_exit;
      }
    }
    if (exit.face < 0) return PyramidVerdict::kFree;
    if (exit.stuck) return FaceVerdict(pyramids_[index], exit.face);  // no progress
    t = exit.t;
    previous = index;
  }
  return PyramidVerdict::kTooManyPyramids;  // treated as blocked (conservative)
}

const char* ToString(PyramidVerdict verdict) {
  switch (verdict) {
    case PyramidVerdict::kFree:
      return "free";
    case PyramidVerdict::kObstacle:
      return "obstacle";
    case PyramidVerdict::kOutsideView:
      return "outside_view";
    case PyramidVerdict::kTooManyPyramids:
      return "too_many_pyramids";
  }
  return "?";
}

}  // namespace arcnav
