#include "arcnav/perception/depth_history.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "arcnav/common/check.h"
#include "arcnav/common/cpu.h"

namespace arcnav {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr float kInfF = std::numeric_limits<float>::infinity();
constexpr float kNaNF = std::numeric_limits<float>::quiet_NaN();
// Leaf tiles are kLeafPx x kLeafPx pixels; level L tiles are kLeafPx << L.
constexpr int kLeafShift = 2;
constexpr int kLeafPx = 1 << kLeafShift;
// Pruning keeps a node unless its box is farther than r + kSlackM. The boxes are rounded
// outwards to float (Node), so pruning never drops a point within r.
constexpr double kSlackM = 1e-9;
// The search starts at the finest level whose tiles cover the query's image footprint in at
// most this many nodes (measured: 4 beats 1, 2, 6, 16 and 36 on the forest benchmark).
constexpr int kMaxStartNodes = 4;
// The memo of IsFree (DepthHistory::ObstacleWithin): a search that finds no return within
// r + kMemoMarginM of p leaves a ball known free of that radius, which answers the queries
// within kMemoMarginM of p (consecutive samples 0.15 m apart, the library's primitives and stops
// that share their first metres). One that finds a return between r and r + kMemoMarginM (beside
// a wall) searches for the nearest return within r + kNearMarginM, which decides, and leaves a
// ball as far as that return known free (the samples just off the first). A nearest search is
// proven only by opening the tiles about its return, so its margin is the smaller: as the only
// search, on sewer5 pair 6 with adaptive speed, it took 572 ms at 0.2, 322 at 0.1, 292 at 0.05;
// after the grown search, 0.02, 0.05 and 0.1 cost the same within the machine's noise.
// kMemoSlackM absorbs rounding between camera and world coordinates. At most kMemoCap entries
// of each kind are kept (then the older half goes).
constexpr double kMemoMarginM = 0.2;
constexpr double kNearMarginM = 0.05;
constexpr double kMemoSlackM = 1e-9;
constexpr std::size_t kMemoCap = 256;

// A tile of the pyramid: the bounding box, in camera coordinates, of its returns (those not
// refuted), each point (a d, b d, d) as the queries compute it, rounded outwards to float. The
// box of the points, not of the tile's frustum slice: a tile that sees a surface at a grazing
// angle spans a wide depth range but a thin box, so a query beside a wall prunes it.
struct Node {
  float lo;                      // min depth (z) of the tile's returns; +inf when the tile has none
  float hi;                      // max depth of the tile's returns; 0 when none
  float x_lo, x_hi, y_lo, y_hi;  // +inf / -inf when none
};

// Grows *n's box to hold m's.
inline void Grow(Node* n, const Node& m) {
  n->lo = std::min(n->lo, m.lo);
  n->hi = std::max(n->hi, m.hi);
  n->x_lo = std::min(n->x_lo, m.x_lo);
  n->x_hi = std::max(n->x_hi, m.x_hi);
  n->y_lo = std::min(n->y_lo, m.y_lo);
  n->y_hi = std::max(n->y_hi, m.y_hi);
}

// The per-column bounds of one row of leaf tiles (BuildPyramid): z (depth) and y = b z of the
// returns (d > 0) in its rows r0..r3 (repeated where the image ends); x = a z needs none, a
// being the column's. Unaliased arrays and selects, so that the loop vectorises (with
// -fno-trapping-math: CMakeLists.txt).
ARCNAV_ALWAYS_INLINE void TileRowColumns(const float* __restrict r0, const float* __restrict r1,
                                         const float* __restrict r2, const float* __restrict r3,
                                         const float b[4], int w, float* __restrict z_lo,
                                         float* __restrict z_hi, float* __restrict y_lo,
                                         float* __restrict y_hi) {
  static_assert(kLeafPx == 4);
  const float b0 = b[0], b1 = b[1], b2 = b[2], b3 = b[3];
  for (int u = 0; u < w; ++u) {
    float zl = kInfF, zh = 0.0f, yl = kInfF, yh = -kInfF;
    const auto add = [&](float d, float bk) {
      // Not a return (none, or refuted: d <= 0): NaN, which no comparison below takes.
      const float r = d > 0.0f ? d : kNaNF;
      const float y = bk * r;
      zl = r < zl ? r : zl;
      zh = d > zh ? d : zh;  // zh >= 0 >= d when d is not a return
      yl = y < yl ? y : yl;
      yh = y > yh ? y : yh;
    };
    add(r0[u], b0);
    add(r1[u], b1);
    add(r2[u], b2);
    add(r3[u], b3);
    z_lo[u] = zl;
    z_hi[u] = zh;
    y_lo[u] = yl;
    y_hi[u] = yh;
  }
}

// The columns' x = a z bounds from their z bounds (a >= 0: x grows with z; a < 0: falls); none
// where the column has no return.
ARCNAV_ALWAYS_INLINE void ColumnsX(const float* __restrict a, const float* __restrict z_lo,
                                   const float* __restrict z_hi, int w, float* __restrict x_lo,
                                   float* __restrict x_hi) {
  for (int u = 0; u < w; ++u) {
    const bool any = z_lo[u] < kInfF;
    const float near = a[u] * z_lo[u], far = a[u] * z_hi[u];
    const float lo = a[u] >= 0.0f ? near : far, hi = a[u] >= 0.0f ? far : near;
    x_lo[u] = any ? lo : kInfF;
    x_hi[u] = any ? hi : -kInfF;
  }
}

// Per tile of kLeafPx columns, the min (or max) over its columns: n tiles.
ARCNAV_ALWAYS_INLINE void ReduceTiles(const float* __restrict in, int n, bool min,
                                      float* __restrict out) {
  static_assert(kLeafPx == 4);
  if (min) {
    for (int t = 0; t < n; ++t) {
      const float* c = in + 4 * t;
      const float a = c[1] < c[0] ? c[1] : c[0], b = c[3] < c[2] ? c[3] : c[2];
      out[t] = b < a ? b : a;
    }
  } else {
    for (int t = 0; t < n; ++t) {
      const float* c = in + 4 * t;
      const float a = c[1] > c[0] ? c[1] : c[0], b = c[3] > c[2] ? c[3] : c[2];
      out[t] = b > a ? b : a;
    }
  }
}

// Widens the boxes' [lo, hi] (empty: +inf, -inf) by 2e-6 of their magnitude: a float product
// a d is within 2^-23 |a d| of the double one (2^-24 for a in float, 2^-24 for the product),
// and the widening's own rounding is 2^-24 of it.
ARCNAV_ALWAYS_INLINE void Widen(int n, float* __restrict lo, float* __restrict hi) {
  constexpr float kRel = 2e-6f, kAbs = 1e-30f;  // kAbs: underflow
  for (int t = 0; t < n; ++t) {
    lo[t] = lo[t] < kInfF ? lo[t] - (std::abs(lo[t]) * kRel + kAbs) : lo[t];
    hi[t] = hi[t] > -kInfF ? hi[t] + (std::abs(hi[t]) * kRel + kAbs) : hi[t];
  }
}

// The leaf tiles' boxes of a frame (BuildPyramid), one tile row at a time: per pixel column
// over the tile's rows, then per tile over its kLeafPx columns (the row padded to whole tiles
// with columns that have none). In float, so that the loops vectorise; the boxes' x and y are
// widened to hold the double products the searches compute (Widen). Compiled for the baseline
// x86-64 and for AVX2 (common/cpu.h): min, max, products and sums only, and GCC's "avx2" target
// has no FMA, so both give the same bits.
struct LeafBoxCall {
  const float* depth;    // W x H, row-major
  const float *ax, *by;  // per column and row: (u - cx) / fx, (v - cy) / fy
  int W, H, nx, ny;      // image and leaf tiles
  float* scratch;        // 6 (nx kLeafPx + nx) floats
  Node* leaves;          // nx x ny, row-major
};

ARCNAV_ALWAYS_INLINE void LeafBoxesBody(const LeafBoxCall& c) {
  const int W = c.W, H = c.H, n = c.nx, w = n << kLeafShift;
  float* const col = c.scratch;     // z_lo, z_hi, x_lo, x_hi, y_lo, y_hi: w each
  float* const tile = col + 6 * w;  // the same per tile: n each
  constexpr float kNone[6] = {kInfF, 0.0f, kInfF, -kInfF, kInfF, -kInfF};  // a Node with none
  for (int k = 0; k < 6; ++k) std::fill(col + k * w + W, col + (k + 1) * w, kNone[k]);  // pad
  for (int ty = 0; ty < c.ny; ++ty) {
    const float* rows[kLeafPx];
    float b[kLeafPx];
    for (int k = 0; k < kLeafPx; ++k) {
      const int v = std::min((ty << kLeafShift) + k, H - 1);
      rows[k] = c.depth + static_cast<std::size_t>(v) * W;
      b[k] = c.by[v];
    }
    TileRowColumns(rows[0], rows[1], rows[2], rows[3], b, W, col, col + w, col + 4 * w,
                   col + 5 * w);
    ColumnsX(c.ax, col, col + w, W, col + 2 * w, col + 3 * w);
    for (int k = 0; k < 6; ++k) {
      ReduceTiles(col + k * w, n, /*min=*/k % 2 == 0, tile + k * n);
    }
    Widen(n, tile + 2 * n, tile + 3 * n);
    Widen(n, tile + 4 * n, tile + 5 * n);
    Node* nodes = c.leaves + static_cast<std::size_t>(ty) * n;
    for (int t = 0; t < n; ++t) {
      nodes[t] = {tile[t],         tile[n + t],     tile[2 * n + t],
                  tile[3 * n + t], tile[4 * n + t], tile[5 * n + t]};
    }
  }
}

void LeafBoxesDefault(const LeafBoxCall& c) { LeafBoxesBody(c); }

#if defined(__x86_64__) || defined(__i386__)
__attribute__((target("avx2"))) void LeafBoxesAvx2(const LeafBoxCall& c) { LeafBoxesBody(c); }
#else
void LeafBoxesAvx2(const LeafBoxCall& c) { LeafBoxesBody(c); }
#endif

}  // namespace

struct DepthHistory::Frame {
  struct Level {
    int nx = 0, ny = 0;
    std::vector<Node> nodes;  // row-major nx * ny
    const Node& at(int tx, int ty) const { return nodes[static_cast<std::size_t>(ty) * nx + tx]; }
  };

  TimeNs stamp_ns = 0;
  std::int64_t serial = 0;  // the order of insertion (frames_ holds them newest first)
  CameraIntrinsics K;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d R_CW = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_CW = Eigen::Vector3d::Zero();  // translation of X_CW
  int W = 0, H = 0;
  // Row-major, 0 = no return; a return the multi-view check refuted is stored negated (it
  // bounds what the frame sees free, at |depth|, and is no obstacle point).
  std::vector<float> depth;
  std::vector<std::uint8_t> beyond_range;  // DepthFrame::beyond_range (empty: none flagged)
  std::vector<double> ax, by;              // (u - cx) / fx per column, (v - cy) / fy per row
  std::vector<float> axf, byf;             // the same in float (the pyramid's boxes)
  std::vector<float> box_scratch;          // BuildPyramid's (LeafBoxCall::scratch)
  std::vector<Level> levels;               // levels[0] = leaves, back() = the 1x1 root

  /// Copies the frame (depth, pose, rays, the pyramid's geometry); BuildPyramid then fills
  /// the pyramid's depth bounds from the returns not refuted.
  void Build(const DepthFrame& f);
  void SpreadBeyondRange(int h, std::vector<std::uint32_t>* scratch);
  void BuildPyramid();
  QueryStatus See(const Eigen::Vector3d& p_C, const DepthHistoryOptions& o) const;
  /// The pixel p_C (z > 0) projects onto, pixel = round(coordinate), as a row-major index in
  /// *i; false when it falls outside the image.
  bool PixelOf(const Eigen::Vector3d& p_C, std::size_t* i) const;
  /// True when the ball of radius m about p_C lies inside each side plane of the frustum and
  /// within range (m = 0: always).
  bool HoldsBall(const Eigen::Vector3d& p_C, double m, const DepthHistoryOptions& o) const;
  /// 1 / sin θ, θ the frustum's narrowest half-angle (its side planes against the optical
  /// axis): a ball of radius r about a point on the axis is held only beyond r / sin θ.
  /// 0 when the principal point lies outside the image (no point of the axis is held).
  double near_field_per_m = 0.0;
  /// The side planes through the optical centre and the outer pixel edges, x = a z and
  /// y = b z, and the lengths of their normals (a, 0, -1) and (0, b, -1) (HoldsBall).
  struct Sides {
    double a0, a1, b0, b1, n_a0, n_a1, n_b0, n_b1;
  } sides{};
  /// Whether a return lies within r of p_C; the first found in *hit_C when given.
  bool AnyWithin(const Eigen::Vector3d& p_C, double r, Eigen::Vector3d* hit_C = nullptr) const;
  /// Whether a return lies nearer the camera than the entry of its pixel's ray into the ball
  /// of radius r about p_C (by more than `margin_m`): what hides part of the ball from this
  /// frame. True for a ball that reaches the camera's plane.
  bool HidesPartOfBall(const Eigen::Vector3d& p_C, double r, double margin_m) const;
  // The exact nearest distance when below max_m, else +inf; the nearest return in *nearest_C
  // when one is that near and nearest_C is given.
  double NearestDistance(const Eigen::Vector3d& p_C, double max_m = kInf,
                         Eigen::Vector3d* nearest_C = nullptr) const;
  std::size_t Bytes() const;

 private:
  [[gnu::always_inline]] static double BoxDist2(const Node& n, const Eigen::Vector3d& p);
  // The nodes (at `level`, [tx0, tx1] x [ty0, ty1]) a search of the ball of radius rp about
  // p_C starts from; false when no pixel's ray can meet the ball.
  struct Start {
    int level, tx0, tx1, ty0, ty1;
  };
  // [u0, u1] x [v0, v1] in *pixels when given: the pixels whose rays can meet the ball.
  bool StartNodes(const Eigen::Vector3d& p_C, double rp, Start* start,
                  std::array<int, 4>* pixels = nullptr) const;
  bool LeafAnyWithin(int tx, int ty, const Eigen::Vector3d& p, double r2,
                     Eigen::Vector3d* hit) const;
  // min(best2, the squared distances of the leaf's returns); *best_i (row-major pixel) is set
  // when one of them is nearer than best2.
  double LeafNearest2(int tx, int ty, const Eigen::Vector3d& p, double best2,
                      std::size_t* best_i) const;
};

void DepthHistory::Frame::Build(const DepthFrame& f) {
  stamp_ns = f.stamp_ns;
  K = f.intrinsics;
  X_WC = f.X_WC;
  const Eigen::Isometry3d X_CW = f.X_WC.inverse(Eigen::Isometry);
  R_CW = X_CW.linear();
  p_CW = X_CW.translation();
  W = K.width_px;
  H = K.height_px;
  depth.assign(f.depth_m.begin(), f.depth_m.end());
  beyond_range.assign(f.beyond_range.begin(), f.beyond_range.end());
  ax.resize(W);
  by.resize(H);
  for (int u = 0; u < W; ++u) ax[u] = (u - K.cx_px) / K.fx_px;
  for (int v = 0; v < H; ++v) by[v] = (v - K.cy_px) / K.fy_px;
  axf.assign(ax.begin(), ax.end());
  byf.assign(by.begin(), by.end());
  {
    // Side planes through the optical centre and the outer pixel edges: x = a z, y = b z. The
    // angle between the axis and the plane x = a z is atan|a|.
    const double a0 = (-0.5 - K.cx_px) / K.fx_px, a1 = (W - 0.5 - K.cx_px) / K.fx_px;
    const double b0 = (-0.5 - K.cy_px) / K.fy_px, b1 = (H - 0.5 - K.cy_px) / K.fy_px;
    const double t = std::min({-a0, a1, -b0, b1});  // tan of the narrowest half-angle
    near_field_per_m = t > 0.0 ? std::sqrt(1.0 + t * t) / t : 0.0;
    sides = {a0,
             a1,
             b0,
             b1,
             std::sqrt(1.0 + a0 * a0),
             std::sqrt(1.0 + a1 * a1),
             std::sqrt(1.0 + b0 * b0),
             std::sqrt(1.0 + b1 * b1)};
  }

  int nlevels = 1;
  while (((W - 1) >> (kLeafShift + nlevels - 1)) > 0 ||
         ((H - 1) >> (kLeafShift + nlevels - 1)) > 0) {
    ++nlevels;
  }
  levels.resize(nlevels);
  for (int L = 0; L < nlevels; ++L) {
    Level& l = levels[L];
    const int shift = kLeafShift + L;
    l.nx = ((W - 1) >> shift) + 1;
    l.ny = ((H - 1) >> shift) + 1;
    l.nodes.resize(static_cast<std::size_t>(l.nx) * l.ny);
  }
}

// A pixel without a return, within h pixels (a (2h+1)-square) of a beyond-range return and
// with no return within range that near, is flagged beyond range too. One summed-area table
// counts both (flags in the high 16 bits, returns in the low: a square's counts are at most
// 201^2 < 2^16 for h <= 100, and unsigned wrap-around leaves a square's differences exact),
// so the cost is O(W H) whatever h, and the differences of a row vectorise.
void DepthHistory::Frame::SpreadBeyondRange(int h, std::vector<std::uint32_t>* scratch) {
  if (beyond_range.empty()) return;  // nothing far to spread
  // Locals, not members: a byte store may alias anything, so members would be reloaded per pixel.
  const int w = W, rows = H, w1 = W + 1;
  const std::size_t m = static_cast<std::size_t>(w1) * (rows + 1);
  scratch->resize(m + static_cast<std::size_t>(w));  // every entry is written below
  std::uint32_t* const sat = scratch->data();
  std::fill(sat, sat + w1, 0u);                    // row 0; column 0 per row below
  std::uint32_t* const box = scratch->data() + m;  // one row: pixel counts, then square counts
  const float* const depth_px = depth.data();
  std::uint8_t* const flags = beyond_range.data();
  for (int v = 0; v < rows; ++v) {
    const float* d = depth_px + static_cast<std::size_t>(v) * w;
    const std::uint8_t* b = flags + static_cast<std::size_t>(v) * w;
    const std::uint32_t* above = sat + static_cast<std::size_t>(v) * w1 + 1;
    std::uint32_t* here = sat + static_cast<std::size_t>(v + 1) * w1 + 1;
    here[-1] = 0u;
    // The pixels' counts first, in a loop that vectorises (a refuted return, negated, is a
    // return within range too); then the running sum, whose chain is one add per pixel.
    for (int u = 0; u < w; ++u) {
      box[u] = (b[u] != 0 ? 0x10000u : 0u) + (d[u] != 0.0f ? 1u : 0u);
    }
    std::uint32_t row = 0;
    for (int u = 0; u < w; ++u) {
      row += box[u];
      here[u] = above[u] + row;
    }
  }
  const int inner_lo = std::min(h, w), inner_hi = std::max(inner_lo, w - h - 1);
  for (int v = 0; v < rows; ++v) {
    const std::uint32_t* s0 = sat + static_cast<std::size_t>(std::max(v - h, 0)) * w1;
    const std::uint32_t* s1 = sat + static_cast<std::size_t>(std::min(v + h + 1, rows)) * w1;
    const auto clamped = [&](int u) {
      const int u0 = std::max(u - h, 0), u1 = std::min(u + h + 1, w);
      box[u] = s1[u1] - s0[u1] - s1[u0] + s0[u0];
    };
    for (int u = 0; u < inner_lo; ++u) clamped(u);
    for (int u = inner_lo; u < inner_hi; ++u) {  // the square inside the row: vectorises
      box[u] = s1[u + h + 1] - s0[u + h + 1] - s1[u - h] + s0[u - h];
    }
    for (int u = inner_hi; u < w; ++u) clamped(u);
    const float* d = depth_px + static_cast<std::size_t>(v) * w;
    std::uint8_t* b = flags + static_cast<std::size_t>(v) * w;
    // The table was summed before any flag is added here: a new flag spreads no further.
    for (int u = 0; u < w; ++u) {
      const std::uint32_t c = box[u];
      b[u] = static_cast<std::uint8_t>(b[u] | ((d[u] == 0.0f) & ((c & 0xFFFFu) == 0) & (c != 0)));
    }
  }
}

void DepthHistory::Frame::BuildPyramid() {
  const int nlevels = static_cast<int>(levels.size());
  // Leaves: the box of the returns (no return or refuted: none), LeafBoxes.
  Level& leaf = levels[0];
  box_scratch.resize(6 * static_cast<std::size_t>((leaf.nx << kLeafShift) + leaf.nx));
  const LeafBoxCall call{depth.data(), axf.data(),         byf.data(),       W, H, leaf.nx,
                         leaf.ny,      box_scratch.data(), leaf.nodes.data()};
  (CpuHasAvx2() ? LeafBoxesAvx2 : LeafBoxesDefault)(call);
  for (int L = 1; L < nlevels; ++L) {
    const Level& c = levels[L - 1];
    Level& l = levels[L];
    // A node's box holds its (up to) four children's.
    for (int ty = 0; ty < l.ny; ++ty) {
      const Node* row0 = &c.at(0, 2 * ty);
      const Node* row1 = 2 * ty + 1 < c.ny ? row0 + c.nx : nullptr;
      Node* out = l.nodes.data() + static_cast<std::size_t>(ty) * l.nx;
      for (int tx = 0; tx < l.nx; ++tx) {
        const int cx = 2 * tx;
        const bool right = cx + 1 < c.nx;
        Node n = row0[cx];
        if (right) Grow(&n, row0[cx + 1]);
        if (row1 != nullptr) {
          Grow(&n, row1[cx]);
          if (right) Grow(&n, row1[cx + 1]);
        }
        out[tx] = n;
      }
    }
  }
}

QueryStatus DepthHistory::Frame::See(const Eigen::Vector3d& p_C,
                                     const DepthHistoryOptions& o) const {
  if (p_C.squaredNorm() <= o.self_radius_m * o.self_radius_m) return QueryStatus::kFree;
  const double z = p_C.z();
  if (!(z > 0.0)) return QueryStatus::kBehind;
  std::size_t i;
  if (!PixelOf(p_C, &i)) return QueryStatus::kOutsideView;
  if (z > K.max_range_m) return QueryStatus::kBeyondRange;
  const double d = std::abs(depth[i]);  // a refuted return still bounds the free space
  if (d > 0.0) return z < d - o.occlusion_margin_m ? QueryStatus::kFree : QueryStatus::kOccluded;
  // A return beyond the range: the ray is free up to it (z <= max_range_m here).
  if (!beyond_range.empty() && beyond_range[i] != 0) return QueryStatus::kFree;
  return NoReturnIsFree(o.no_return_policy) ? QueryStatus::kFree : QueryStatus::kOccluded;
}

bool DepthHistory::Frame::PixelOf(const Eigen::Vector3d& p_C, std::size_t* i) const {
  const double inv_z = 1.0 / p_C.z();
  const double uf = K.fx_px * p_C.x() * inv_z + K.cx_px;
  const double vf = K.fy_px * p_C.y() * inv_z + K.cy_px;
  // Pixel = round(coordinate): inside iff coordinate in [-0.5, size - 0.5).
  if (!(uf >= -0.5 && uf < W - 0.5 && vf >= -0.5 && vf < H - 0.5)) return false;
  const int u = static_cast<int>(std::floor(uf + 0.5));
  const int v = static_cast<int>(std::floor(vf + 0.5));
  *i = static_cast<std::size_t>(v) * W + u;
  return true;
}

bool DepthHistory::Frame::HoldsBall(const Eigen::Vector3d& p_C, double m,
                                    const DepthHistoryOptions& o) const {
  if (!(m > 0.0)) return true;
  // A point within the self radius is seen free, but the frame does not see the space about
  // it (beside and behind the camera): it does not hold the ball.
  const double x = p_C.x(), y = p_C.y(), z = p_C.z();
  // The far side of the ball must be within range too: beyond it nothing is measured.
  if (z + m > K.max_range_m) return false;
  // A surface nearer than min_range_m leaves no return: with kUnknown and kFreePastBlindBand
  // the ball must lie beyond it, or an obstacle inside the blind band would not be among the
  // frame's points.
  if (BlindBandIsUnseen(o.no_return_policy) && z - m < K.min_range_m) return false;
  const Sides& s = sides;
  return (x - s.a0 * z) >= m * s.n_a0 && (s.a1 * z - x) >= m * s.n_a1 &&
         (y - s.b0 * z) >= m * s.n_b0 && (s.b1 * z - y) >= m * s.n_b1;
}

inline double DepthHistory::Frame::BoxDist2(const Node& n, const Eigen::Vector3d& p) {
  const double dx = std::max({n.x_lo - p.x(), p.x() - n.x_hi, 0.0});
  const double dy = std::max({n.y_lo - p.y(), p.y() - n.y_hi, 0.0});
  const double dz = std::max({n.lo - p.z(), p.z() - n.hi, 0.0});
  return dx * dx + dy * dy + dz * dz;
}

bool DepthHistory::Frame::LeafAnyWithin(int tx, int ty, const Eigen::Vector3d& p, double r2,
                                        Eigen::Vector3d* hit) const {
  const int u0 = tx << kLeafShift, u1 = std::min(u0 + kLeafPx, W);
  const int v0 = ty << kLeafShift, v1 = std::min(v0 + kLeafPx, H);
  for (int v = v0; v < v1; ++v) {
    const float* row = depth.data() + static_cast<std::size_t>(v) * W;
    const double b = by[v];
    for (int u = u0; u < u1; ++u) {
      const double d = row[u];
      if (d <= 0.0) continue;
      const double dx = ax[u] * d - p.x(), dy = b * d - p.y(), dz = d - p.z();
      if (dx * dx + dy * dy + dz * dz < r2) {
        if (hit != nullptr) *hit = Eigen::Vector3d(ax[u] * d, b * d, d);
        return true;
      }
    }
  }
  return false;
}

double DepthHistory::Frame::LeafNearest2(int tx, int ty, const Eigen::Vector3d& p, double best2,
                                         std::size_t* best_i) const {
  const int u0 = tx << kLeafShift, u1 = std::min(u0 + kLeafPx, W);
  const int v0 = ty << kLeafShift, v1 = std::min(v0 + kLeafPx, H);
  for (int v = v0; v < v1; ++v) {
    const float* row = depth.data() + static_cast<std::size_t>(v) * W;
    const double b = by[v];
    for (int u = u0; u < u1; ++u) {
      const double d = row[u];
      if (d <= 0.0) continue;
      const double dx = ax[u] * d - p.x(), dy = b * d - p.y(), dz = d - p.z();
      const double d2 = dx * dx + dy * dy + dz * dz;
      if (d2 < best2) {
        best2 = d2;
        *best_i = static_cast<std::size_t>(v) * W + u;
      }
    }
  }
  return best2;
}

bool DepthHistory::Frame::StartNodes(const Eigen::Vector3d& p, double rp, Start* start,
                                     std::array<int, 4>* pixels) const {
  // Where the sphere lies in front of the camera, the tangent cone bounds the pixels whose rays
  // can meet it (x/z of any point within rp of p lies in [t_lo, t_hi]); else the root.
  *start = {static_cast<int>(levels.size()) - 1, 0, 0, 0, 0};
  const double z = p.z();
  if (!(z > rp + 1e-6)) return true;
  const double den = z * z - rp * rp;
  const double inv_den = 1.0 / den;
  const double sx = std::sqrt(std::max(0.0, p.x() * p.x() + den));
  const double sy = std::sqrt(std::max(0.0, p.y() * p.y() + den));
  // floor(c) for c clamped to [-2, size + 1] (clamped in double first: far-off slopes would
  // overflow an int), widened by one pixel on each side to absorb rounding of the slopes.
  const auto floor_px = [](double c, int size) {
    return static_cast<int>(std::clamp(c, -2.0, static_cast<double>(size) + 1.0) + 2.0) - 2;
  };
  const double fxd = K.fx_px * inv_den, fyd = K.fy_px * inv_den;
  const int u0 = std::max(0, floor_px(fxd * (p.x() * z - rp * sx) + K.cx_px, W) - 1);
  const int u1 = std::min(W - 1, floor_px(fxd * (p.x() * z + rp * sx) + K.cx_px, W) + 1);
  const int v0 = std::max(0, floor_px(fyd * (p.y() * z - rp * sy) + K.cy_px, H) - 1);
  const int v1 = std::min(H - 1, floor_px(fyd * (p.y() * z + rp * sy) + K.cy_px, H) + 1);
  if (u0 > u1 || v0 > v1) return false;
  if (pixels != nullptr) *pixels = {u0, u1, v0, v1};
  for (int L = 0; L < static_cast<int>(levels.size()); ++L) {
    const int shift = kLeafShift + L;
    const int a0 = u0 >> shift, a1 = u1 >> shift, b0 = v0 >> shift, b1 = v1 >> shift;
    if ((a1 - a0 + 1) * (b1 - b0 + 1) <= kMaxStartNodes) {
      *start = {L, a0, a1, b0, b1};
      break;
    }
  }
  return true;
}

bool DepthHistory::Frame::HidesPartOfBall(const Eigen::Vector3d& p, double r,
                                          double margin_m) const {
  // A return nearer than the ray's entry into the ball lies nearer than the ball's centre
  // (the entry is on the near hemisphere): tiles whose nearest return is at least that far are
  // skipped, the others opened down to their pixels, whose rays are intersected with the ball.
  const double z = p.z();
  if (!(z > r + 1e-6)) return true;
  Start start;
  std::array<int, 4> px;
  if (!StartNodes(p, r, &start, &px)) return false;
  const double c = p.squaredNorm() - r * r;
  struct Item {
    int level, tx, ty;
  };
  // Depth first: at most the start's 4 nodes and 3 siblings per level are waiting.
  std::array<Item, 64> stack;
  int top = 0;
  for (int ty = start.ty0; ty <= start.ty1; ++ty) {
    for (int tx = start.tx0; tx <= start.tx1; ++tx) stack[top++] = {start.level, tx, ty};
  }
  while (top > 0) {
    const Item it = stack[--top];
    const Level& level = levels[it.level];
    if (it.tx >= level.nx || it.ty >= level.ny) continue;
    if (!(level.at(it.tx, it.ty).lo < z)) continue;
    const int shift = kLeafShift + it.level;
    const int u_lo = std::max(px[0], it.tx << shift),
              u_hi = std::min(px[1], ((it.tx + 1) << shift) - 1);
    const int v_lo = std::max(px[2], it.ty << shift),
              v_hi = std::min(px[3], ((it.ty + 1) << shift) - 1);
    if (u_lo > u_hi || v_lo > v_hi) continue;  // outside the ball's footprint
    if (it.level > 0) {
      for (int dy = 0; dy < 2; ++dy) {
        for (int dx = 0; dx < 2; ++dx)
          stack[top++] = {it.level - 1, 2 * it.tx + dx, 2 * it.ty + dy};
      }
      continue;
    }
    for (int v = v_lo; v <= v_hi; ++v) {
      for (int u = u_lo; u <= u_hi; ++u) {
        const float d = depth[static_cast<std::size_t>(v) * W + u];
        if (!(d > 0.0f)) continue;  // no return (or one refuted): nothing hides the ball there
        // The ray (ax, by, 1) t meets the ball where |t dir − p|² = r²; t is the depth.
        const Eigen::Vector3d dir(ax[u], by[v], 1.0);
        const double a = dir.squaredNorm(), b = dir.dot(p);
        const double disc = b * b - a * c;
        if (disc < 0.0) continue;  // the ray misses the ball
        const double entry = (b - std::sqrt(disc)) / a;
        if (d < entry - margin_m) return true;
      }
    }
  }
  return false;
}

bool DepthHistory::Frame::AnyWithin(const Eigen::Vector3d& p, double r,
                                    Eigen::Vector3d* hit_C) const {
  if (!(r > 0.0)) return false;
  const double r2 = r * r;
  const double rp = r + kSlackM;
  const double rp2 = rp * rp;
  Start start;
  if (!StartNodes(p, rp, &start)) return false;
  const double z = p.z();
  struct Item {
    int level, tx, ty;
  };
  Item stack[4 * 32 + kMaxStartNodes];
  for (int ty = start.ty0; ty <= start.ty1; ++ty) {
    for (int tx = start.tx0; tx <= start.tx1; ++tx) {
      int top = 0;
      stack[top++] = {start.level, tx, ty};
      while (top > 0) {
        const Item it = stack[--top];
        const Level& l = levels[it.level];
        const Node& n = l.at(it.tx, it.ty);
        if (z + rp < n.lo || z - rp > n.hi) continue;
        if (BoxDist2(n, p) > rp2) continue;
        if (it.level == 0) {
          if (LeafAnyWithin(it.tx, it.ty, p, r2, hit_C)) return true;
          continue;
        }
        const Level& c = levels[it.level - 1];
        const int cx1 = std::min(2 * it.tx + 2, c.nx), cy1 = std::min(2 * it.ty + 2, c.ny);
        for (int cy = 2 * it.ty; cy < cy1; ++cy) {
          for (int cx = 2 * it.tx; cx < cx1; ++cx) stack[top++] = {it.level - 1, cx, cy};
        }
      }
    }
  }
  return false;
}

double DepthHistory::Frame::NearestDistance(const Eigen::Vector3d& p, double max_m,
                                            Eigen::Vector3d* nearest_C) const {
  struct Item {
    int level, tx, ty;
    double lb2;
  };
  const Node& rn = levels.back().at(0, 0);
  if (!(rn.lo <= rn.hi)) return kInf;  // no returns at all
  const double cutoff2 = max_m * max_m;
  double best2 = cutoff2;  // nodes and points at or beyond the cutoff are never searched
  std::size_t best_i = depth.size();
  // A finite cutoff starts where the ball of that radius does (AnyWithin); the pruning by the
  // nodes' boxes makes it exact either way.
  Start start{static_cast<int>(levels.size()) - 1, 0, 0, 0, 0};
  if (std::isfinite(max_m) && !StartNodes(p, max_m + kSlackM, &start)) return kInf;
  Item stack[4 * 32 + kMaxStartNodes];
  int top = 0;
  for (int ty = start.ty0; ty <= start.ty1; ++ty) {
    for (int tx = start.tx0; tx <= start.tx1; ++tx) {
      const Node& n = levels[start.level].at(tx, ty);
      if (n.lo <= n.hi) stack[top++] = {start.level, tx, ty, BoxDist2(n, p)};
    }
  }
  while (top > 0) {
    const Item it = stack[--top];
    if (it.lb2 >= best2) continue;
    if (it.level == 0) {
      best2 = LeafNearest2(it.tx, it.ty, p, best2, &best_i);
      continue;
    }
    const Level& c = levels[it.level - 1];
    Item kids[4];
    int nk = 0;
    const int cx1 = std::min(2 * it.tx + 2, c.nx), cy1 = std::min(2 * it.ty + 2, c.ny);
    for (int cy = 2 * it.ty; cy < cy1; ++cy) {
      for (int cx = 2 * it.tx; cx < cx1; ++cx) {
        const Node& n = c.at(cx, cy);
        if (!(n.lo <= n.hi)) continue;
        const double lb2 = BoxDist2(n, p);
        if (lb2 < best2) kids[nk++] = {it.level - 1, cx, cy, lb2};
      }
    }
    // Push farthest first so the nearest child is searched next (tightens best2 early).
    for (int a = 1; a < nk; ++a) {  // insertion sort, descending lb2 (at most 4 items)
      for (int b = a; b > 0 && kids[b - 1].lb2 < kids[b].lb2; --b) std::swap(kids[b - 1], kids[b]);
    }
    for (int k = 0; k < nk; ++k) stack[top++] = kids[k];
  }
  if (!(best2 < cutoff2)) return kInf;
  if (nearest_C != nullptr) {
    const double d = depth[best_i];
    const int u = static_cast<int>(best_i % W), v = static_cast<int>(best_i / W);
    *nearest_C = Eigen::Vector3d(ax[u] * d, by[v] * d, d);
  }
  return std::sqrt(best2);
}

std::size_t DepthHistory::Frame::Bytes() const {
  std::size_t b = depth.capacity() * sizeof(float) + beyond_range.capacity() +
                  (ax.capacity() + by.capacity()) * sizeof(double);
  for (const Level& l : levels) {
    b += l.nodes.capacity() * sizeof(Node);
  }
  return b + levels.capacity() * sizeof(Level) + sizeof(Frame);
}

// ---------------------------------------------------------------------------------------------

void DepthHistoryOptions::Validate(const std::string& path) const {
  CheckInRange(path + ".history_s", history_s, 1e-9, 60.0);
  ARCNAV_THROW_UNLESS(max_frames >= 1 && max_frames <= 1000,
                      path << ".max_frames (" << max_frames << ") must be in [1, 1000]");
  CheckFinite(path + ".occlusion_margin_m", occlusion_margin_m);
  CheckNonNegative(path + ".occlusion_margin_m", occlusion_margin_m);
  CheckFinite(path + ".self_radius_m", self_radius_m);
  CheckNonNegative(path + ".self_radius_m", self_radius_m);
  ARCNAV_THROW_UNLESS(answer_rule == AnswerRule::kNanoMap || answer_rule == AnswerRule::kHeldView,
                      path << ".answer_rule: unknown value");
  ARCNAV_THROW_UNLESS(max_keyframes >= 0 && max_keyframes <= 1000,
                      path << ".max_keyframes (" << max_keyframes << ") must be in [0, 1000]");
  CheckInRange(path + ".keyframe_spacing_m", keyframe_spacing_m, 0.0, 1000.0);
  CheckInRange(path + ".keyframe_angle_rad", keyframe_angle_rad, 0.0, 4.0);
  CheckInRange(path + ".keyframe_max_age_s", keyframe_max_age_s, 0.0, 3600.0);
  ARCNAV_THROW_UNLESS(confirm_frames >= 0 && confirm_frames <= 10,
                      path << ".confirm_frames (" << confirm_frames << ") must be in [0, 10]");
  ARCNAV_THROW_UNLESS(confirm_window_px >= 0 && confirm_window_px <= 8,
                      path << ".confirm_window_px (" << confirm_window_px << ") must be in [0, 8]");
  CheckInRange(path + ".confirm_tolerance_m", confirm_tolerance_m, 0.0, 100.0);
  CheckInRange(path + ".confirm_tolerance_per_m2", confirm_tolerance_per_m2, 0.0, 100.0);
  ARCNAV_THROW_UNLESS(
      beyond_range_fill_px >= 0 && beyond_range_fill_px <= 100,
      path << ".beyond_range_fill_px (" << beyond_range_fill_px << ") must be in [0, 100]");
  ARCNAV_THROW_UNLESS(no_return_policy == NoReturnPolicy::kFreeToRange ||
                          no_return_policy == NoReturnPolicy::kUnknown ||
                          no_return_policy == NoReturnPolicy::kFreePastBlindBand,
                      path << ".no_return_policy: unknown value");
}

const char* ToString(QueryStatus status) {
  switch (status) {
    case QueryStatus::kFree:
      return "free";
    case QueryStatus::kNearObstacle:
      return "near_obstacle";
    case QueryStatus::kOccluded:
      return "occluded";
    case QueryStatus::kOutsideView:
      return "outside_view";
    case QueryStatus::kBeyondRange:
      return "beyond_range";
    case QueryStatus::kBehind:
      return "behind";
    case QueryStatus::kNoData:
      return "no_data";
  }
  return "unknown";
}

DepthHistory::DepthHistory(const DepthHistoryOptions& options) : options_(options) {
  options_.Validate();
  window_ns_ = FromSeconds(options_.history_s);
}

DepthHistory::~DepthHistory() = default;
DepthHistory::DepthHistory(DepthHistory&&) noexcept = default;
DepthHistory& DepthHistory::operator=(DepthHistory&&) noexcept = default;

void DepthHistory::Insert(const DepthFrame& frame) {
  frame.Validate();
  if (!frames_.empty()) {
    const TimeNs newest = frames_.front()->stamp_ns;
    ARCNAV_THROW_UNLESS(frame.stamp_ns >= newest,
                        "depth history: frame at t=" << frame.stamp_ns
                                                     << " ns is older than the newest frame at t="
                                                     << newest << " ns (time went backwards)");
  }
  std::unique_ptr<Frame> f;
  if (!pool_.empty()) {
    f = std::move(pool_.back());
    pool_.pop_back();
  } else {
    f = std::make_unique<Frame>();
  }
  f->Build(frame);
  if (options_.no_return_policy == NoReturnPolicy::kUnknown && options_.beyond_range_fill_px > 0) {
    f->SpreadBeyondRange(options_.beyond_range_fill_px, &spread_scratch_);
  }
  if (options_.confirm_frames > 0) ConfirmReturns(f.get());
  f->BuildPyramid();
  f->serial = next_serial_++;
  if (!have_takeoff_) {
    have_takeoff_ = true;
    takeoff_c_W_ = frame.X_WC.translation();
    takeoff_stamp_ns_ = frame.stamp_ns;
    takeoff_min_range_m_ = frame.intrinsics.min_range_m;
  }
  frames_.push_front(std::move(f));
  const TimeNs newest = frames_.front()->stamp_ns;
  // The window is frames_[0, n_window); keyframes follow it, newest first.
  for (;;) {
    const std::size_t n_window = frames_.size() - keyframes_;
    const Frame& oldest = *frames_[n_window - 1];
    if (!(static_cast<int>(n_window) > options_.max_frames ||
          newest - oldest.stamp_ns >= window_ns_)) {
      break;
    }
    bool keep = false;
    if (options_.max_keyframes > 0) {
      if (keyframes_ == 0) {
        keep = true;
      } else {
        const Frame& last = *frames_[n_window];
        const double moved = (oldest.X_WC.translation() - last.X_WC.translation()).norm();
        const double turned =
            Eigen::AngleAxisd(oldest.X_WC.linear().transpose() * last.X_WC.linear()).angle();
        keep = moved >= options_.keyframe_spacing_m || turned >= options_.keyframe_angle_rad;
      }
    }
    if (keep) {
      ++keyframes_;  // it stays where it is: the newest keyframe
    } else {
      ForgetFrame(frames_[n_window - 1].get());
      pool_.push_back(std::move(frames_[n_window - 1]));
      frames_.erase(frames_.begin() + static_cast<std::ptrdiff_t>(n_window - 1));
    }
  }
  const TimeNs max_age_ns = FromSeconds(options_.keyframe_max_age_s);
  while (keyframes_ > 0 &&
         (keyframes_ > options_.max_keyframes || newest - frames_.back()->stamp_ns >= max_age_ns)) {
    ForgetFrame(frames_.back().get());
    pool_.push_back(std::move(frames_.back()));
    frames_.pop_back();
    --keyframes_;
  }
}

void DepthHistory::ConfirmReturns(Frame* f) {
  const DepthHistoryOptions& o = options_;
  const auto tolerance = [&o](double z) {
    return o.confirm_tolerance_m + o.confirm_tolerance_per_m2 * z * z;
  };
  const int W = f->W, H = f->H;
  // The frame's returns at a depth edge: a 4-neighbour's return differs by more than the
  // tolerance (flying pixels lie between a foreground and its background).
  edge_pixels_.clear();
  for (int v = 0; v < H; ++v) {
    const float* row = f->depth.data() + static_cast<std::size_t>(v) * W;
    const float* up = v > 0 ? row - W : nullptr;
    const float* down = v + 1 < H ? row + W : nullptr;
    for (int u = 0; u < W; ++u) {
      const double d = row[u];
      if (!(d > 0.0)) continue;
      const double tol = tolerance(d);
      const auto differs = [&](double n) { return n > 0.0 && std::abs(n - d) > tol; };
      if ((u > 0 && differs(row[u - 1])) || (u + 1 < W && differs(row[u + 1])) ||
          (up != nullptr && differs(up[u])) || (down != nullptr && differs(down[u]))) {
        edge_pixels_.push_back(v * W + u);
      }
    }
  }
  compared_returns_ += static_cast<std::int64_t>(edge_pixels_.size());
  if (edge_pixels_.empty()) return;
  // The frames inserted just before f that are still in the window (newest first).
  const int n_window = static_cast<int>(frames_.size()) - keyframes_;
  const int before = std::min(o.confirm_frames, n_window);
  const int w = o.confirm_window_px;
  for (int k = 0; k < before; ++k) {
    const Frame& g = *frames_[static_cast<std::size_t>(k)];
    // X_GF: f's camera in g's.
    const Eigen::Matrix3d R = g.R_CW * f->X_WC.linear();
    const Eigen::Vector3d t = g.R_CW * f->X_WC.translation() + g.p_CW;
    for (const int i : edge_pixels_) {
      const double d = f->depth[static_cast<std::size_t>(i)];
      if (!(d > 0.0)) continue;  // refuted by a frame before
      const int u = i % W, v = i / W;
      const Eigen::Vector3d p = R * Eigen::Vector3d(f->ax[u] * d, f->by[v] * d, d) + t;
      const double z = p.z();
      if (!(z >= g.K.min_range_m && z <= g.K.max_range_m && z > 0.0)) continue;
      std::size_t c;
      if (!g.PixelOf(p, &c)) continue;
      const int uc = static_cast<int>(c % g.W), vc = static_cast<int>(c / g.W);
      const double tol = tolerance(z);
      const double dc = std::abs(g.depth[c]);
      const bool saw_through =
          dc > 0.0 ? dc > z + tol : (!g.beyond_range.empty() && g.beyond_range[c] != 0);
      if (!saw_through) continue;
      bool supported = false;
      for (int vv = std::max(0, vc - w); vv <= std::min(g.H - 1, vc + w) && !supported; ++vv) {
        const float* row = g.depth.data() + static_cast<std::size_t>(vv) * g.W;
        for (int uu = std::max(0, uc - w); uu <= std::min(g.W - 1, uc + w); ++uu) {
          const double dq = std::abs(row[uu]);
          if (dq > 0.0 && std::abs(dq - z) <= tol) {
            supported = true;
            break;
          }
        }
      }
      if (!supported) {
        f->depth[static_cast<std::size_t>(i)] = static_cast<float>(-d);
        ++refuted_returns_;
      }
    }
  }
}

void DepthHistory::Reregister(const Eigen::Vector3d& delta_W, TimeNs through_ns) {
  ARCNAV_THROW_UNLESS(delta_W.allFinite(), "depth history: the re-registration offset "
                                               << delta_W.transpose() << " is not finite");
  // X_WC' = T(delta) X_WC, so p_C = R_CW (p_W − delta) + p_CW.
  for (const auto& f : frames_) {
    if (f->stamp_ns > through_ns) continue;
    f->X_WC.translation() += delta_W;
    f->p_CW -= f->R_CW * delta_W;
  }
  if (have_takeoff_ && takeoff_stamp_ns_ <= through_ns) takeoff_c_W_ += delta_W;
  ForgetMemo();
}

void DepthHistory::Clear() {
  ForgetMemo();
  keyframes_ = 0;
  have_takeoff_ = false;
  while (!frames_.empty()) {
    pool_.push_back(std::move(frames_.back()));
    frames_.pop_back();
  }
}

const DepthHistory::Frame& DepthHistory::frame(int i) const {
  ARCNAV_THROW_UNLESS(i >= 0 && i < size(),
                      "depth history: frame index " << i << " out of range [0, " << size() << ")");
  return *frames_[static_cast<std::size_t>(i)];
}

TimeNs DepthHistory::stamp_ns(int i) const { return frame(i).stamp_ns; }
const Eigen::Isometry3d& DepthHistory::X_WC(int i) const { return frame(i).X_WC; }

Eigen::Isometry3d DepthHistory::X_CiCj(int i, int j) const {
  return frame(i).X_WC.inverse(Eigen::Isometry) * frame(j).X_WC;
}

QueryStatus DepthHistory::Visibility(const Eigen::Vector3d& p_W, int i) const {
  ARCNAV_THROW_UNLESS(p_W.allFinite(), "depth history: query point is not finite");
  const Frame& f = frame(i);
  return f.See(f.R_CW * p_W + f.p_CW, options_);
}

bool DepthHistory::SeesInside(const Frame& f, const Eigen::Vector3d& p_C, double r) const {
  return !options_.held_view_sees_inside || !f.HidesPartOfBall(p_C, r, options_.occlusion_margin_m);
}

QueryStatus DepthHistory::FirstFree(const Eigen::Vector3d& p_W, double r, int* index,
                                    Eigen::Vector3d* p_C, bool* near_field) const {
  ARCNAV_THROW_UNLESS(p_W.allFinite(), "depth history: query point is not finite");
  ++query_count_;
  *index = -1;
  *near_field = false;
  if (frames_.empty()) return QueryStatus::kNoData;
  const bool held_view = options_.answer_rule == AnswerRule::kHeldView && r > 0.0;
  QueryStatus newest_status = QueryStatus::kNoData;
  int fallback = -1;
  Eigen::Vector3d fallback_p_C;
  for (std::size_t i = 0; i < frames_.size(); ++i) {
    const Frame& f = *frames_[i];
    const Eigen::Vector3d q = f.R_CW * p_W + f.p_CW;
    if (fallback >= 0) {
      // A frame sees p free (the fallback): only a frame that holds the ball can answer now,
      // so the cheap test first, then the depth image.
      if (f.HoldsBall(q, r, options_) && f.See(q, options_) == QueryStatus::kFree &&
          SeesInside(f, q, r)) {
        *index = static_cast<int>(i);
        *p_C = q;
        return QueryStatus::kFree;
      }
      continue;
    }
    const QueryStatus s = f.See(q, options_);
    if (s == QueryStatus::kFree) {
      if (!held_view || (f.HoldsBall(q, r, options_) && SeesInside(f, q, r))) {
        *index = static_cast<int>(i);
        *p_C = q;
        return s;
      }
      fallback = static_cast<int>(i);
      fallback_p_C = q;
    }
    if (i == 0) newest_status = s;
  }
  if (fallback >= 0) {
    // No frame holds the ball: only the near field of the newest frame that sees p free.
    const Frame& f = *frames_[fallback];
    // With kUnknown and kFreePastBlindBand no frame holds a ball that reaches into its blind
    // band (nearer than min_range_m). At take-off nothing else can either: the take-off
    // camera's blind band is assumed clear (the take-off zone), and balls reaching into it are
    // answered like the near field's.
    const bool takeoff_zone = BlindBandIsUnseen(options_.no_return_policy) && have_takeoff_ &&
                              (p_W - takeoff_c_W_).norm() <= takeoff_min_range_m_ + r;
    if (!takeoff_zone && fallback_p_C.norm() > r * f.near_field_per_m) {
      return newest_status == QueryStatus::kFree ? QueryStatus::kOutsideView : newest_status;
    }
    *index = fallback;
    *p_C = fallback_p_C;
    *near_field = true;
    return QueryStatus::kFree;
  }
  return newest_status;
}

void DepthHistory::ForgetMemo() const {
  free_balls_.clear();
  obstacles_.clear();
}

void DepthHistory::ForgetFrame(const Frame* f) const {
  std::erase_if(free_balls_, [f](const FreeBall& b) { return b.frame == f; });
  std::erase_if(obstacles_, [f](const Obstacle& o) { return o.frame == f; });
}

double DepthHistory::NearestOfFrames(const Eigen::Vector3d& p_W, double cutoff_m, double enough_m,
                                     std::int64_t after_serial, Obstacle* nearest) const {
  // Each frame searches only nearer than the nearest return so far.
  Eigen::Vector3d n_C;
  double best = kInf;
  for (const auto& f : frames_) {
    if (f->serial <= after_serial) break;  // newest first: the rest are older
    const Eigen::Vector3d q = f->R_CW * p_W + f->p_CW;
    const double d =
        f->NearestDistance(q, std::min(best, cutoff_m), nearest != nullptr ? &n_C : nullptr);
    if (d < kInf) {
      best = d;
      if (nearest != nullptr) *nearest = {f->X_WC * n_C, (n_C - q).squaredNorm(), f.get()};
      if (best < enough_m) break;
    }
  }
  return best;
}

bool DepthHistory::Search(const Eigen::Vector3d& p_W, const Eigen::Vector3d& p_C, double r,
                          const Frame* only, Obstacle* hit) const {
  Eigen::Vector3d hit_C;
  if (only != nullptr) {
    if (!only->AnyWithin(p_C, r, &hit_C)) return false;
    *hit = {only->X_WC * hit_C, (hit_C - p_C).squaredNorm(), only};
    return true;
  }
  for (const auto& f : frames_) {
    const Eigen::Vector3d q = f->R_CW * p_W + f->p_CW;
    if (f->AnyWithin(q, r, &hit_C)) {
      *hit = {f->X_WC * hit_C, (hit_C - q).squaredNorm(), f.get()};
      return true;
    }
  }
  return false;
}

double DepthHistory::Nearest(const Eigen::Vector3d& p_W, const Eigen::Vector3d& p_C,
                             double cutoff_m, double enough_m, const Frame* only,
                             Obstacle* nearest) const {
  if (only == nullptr) return NearestOfFrames(p_W, cutoff_m, enough_m, -1, nearest);
  Eigen::Vector3d n_C;
  const double d = only->NearestDistance(p_C, cutoff_m, &n_C);
  if (d < kInf) *nearest = {only->X_WC * n_C, (n_C - p_C).squaredNorm(), only};
  return d;
}

bool DepthHistory::ObstacleWithin(const Eigen::Vector3d& p_W, const Eigen::Vector3d& p_C, double r,
                                  const Frame* only) const {
  // Known free: a ball about c with no return of the frames that count (`only`, or a ball of
  // every frame) nearer than R to c holds the r-ball about p when |p - c| + r <= R. A ball of
  // every frame known before the newest frames came is shrunk to hold none of their returns
  // either (dropping frames only takes returns away).
  const std::int64_t newest = frames_.front()->serial;
  for (auto it = free_balls_.rbegin(); it != free_balls_.rend(); ++it) {
    FreeBall& b = *it;
    if (!(b.frame == nullptr || b.frame == only)) continue;
    const double reach = (p_W - b.c_W).norm() + r;
    if (reach > b.clear_m - kMemoSlackM) continue;
    if (b.frame == nullptr && b.through_serial < newest) {
      b.clear_m =
          std::min(b.clear_m, NearestOfFrames(b.c_W, b.clear_m, 0.0, b.through_serial, nullptr));
      b.through_serial = newest;
      if (reach > b.clear_m - kMemoSlackM) continue;
    }
    ++memo_answers_;
    return false;
  }
  // Known obstacle: a return found earlier, of a frame that counts, within r.
  const double r2 = r * r;
  for (auto it = obstacles_.rbegin(); it != obstacles_.rend(); ++it) {
    if ((only == nullptr || it->frame == only) && (p_W - it->p_W).squaredNorm() < r2) {
      ++memo_answers_;
      return true;
    }
  }
  // Full: the older half goes (the lists are searched newest first).
  if (free_balls_.size() >= kMemoCap) {
    free_balls_.erase(free_balls_.begin(), free_balls_.begin() + kMemoCap / 2);
  }
  if (obstacles_.size() >= kMemoCap) {
    obstacles_.erase(obstacles_.begin(), obstacles_.begin() + kMemoCap / 2);
  }
  // Search once with the radius grown by the memo's margin: nothing there leaves a free ball;
  // a return within r answers; one between r and the grown radius leaves the nearest search.
  const double grown = r + kMemoMarginM;
  Obstacle hit;
  if (!Search(p_W, p_C, grown, only, &hit)) {
    free_balls_.push_back({p_W, grown, only, newest});
    return false;
  }
  obstacles_.push_back(hit);
  if (hit.dist2_at_query < r2) return true;
  const double near = r + kNearMarginM;
  const double d = Nearest(p_W, p_C, near, r, only, &hit);
  if (d == kInf) {
    free_balls_.push_back({p_W, near, only, newest});
    return false;
  }
  obstacles_.push_back(hit);
  if (hit.dist2_at_query < r2) return true;
  free_balls_.push_back({p_W, d, only, newest});
  return false;
}

namespace {
void CheckRadius(double r_coll_m) {
  ARCNAV_THROW_UNLESS(std::isfinite(r_coll_m) && r_coll_m >= 0.0,
                      "depth history: r_coll_m (" << r_coll_m << ") must be finite and >= 0");
}
}  // namespace

QueryResult DepthHistory::Query(const Eigen::Vector3d& p_W, double r_coll_m) const {
  CheckRadius(r_coll_m);
  QueryResult out =
      QueryWithCutoff(p_W, r_coll_m, [](int, const Eigen::Vector3d&) { return kInf; });
  if (out.frame_index >= 0 && out.nearest_distance_m < r_coll_m) {
    out.status = QueryStatus::kNearObstacle;
  }
  return out;
}

QueryResult DepthHistory::Query(
    const Eigen::Vector3d& p_W,
    const std::function<double(int, const Eigen::Vector3d&)>& cutoff_m) const {
  return QueryWithCutoff(p_W, 0.0, cutoff_m);
}

QueryResult DepthHistory::QueryWithCutoff(
    const Eigen::Vector3d& p_W, double r,
    const std::function<double(int, const Eigen::Vector3d&)>& cutoff_m) const {
  QueryResult out;
  Eigen::Vector3d p_C;
  bool near_field;
  out.status = FirstFree(p_W, r, &out.frame_index, &p_C, &near_field);
  if (out.frame_index < 0) return out;
  const Frame& f = *frames_[static_cast<std::size_t>(out.frame_index)];
  out.frame_stamp_ns = f.stamp_ns;
  const double cutoff_raw = cutoff_m(out.frame_index, p_C);
  ARCNAV_THROW_UNLESS(!std::isnan(cutoff_raw), "depth history: the query cutoff is NaN");
  const double cutoff = std::max(cutoff_raw, 0.0);
  if (!near_field) {
    out.nearest_distance_m = f.NearestDistance(p_C, cutoff);
    if (options_.newer_returns_count) {
      for (int j = 0; j < out.frame_index; ++j) {  // as IsFree: the newer frames' returns too
        const Frame& g = *frames_[static_cast<std::size_t>(j)];
        out.nearest_distance_m = std::min(
            out.nearest_distance_m,
            g.NearestDistance(g.R_CW * p_W + g.p_CW, std::min(out.nearest_distance_m, cutoff)));
      }
    }
    return out;
  }
  // Every kept frame's points count (the answering frame's among them); the answering frame's
  // cutoff bounds the search, and each frame searches only nearer than the best so far.
  out.nearest_distance_m = NearestOfFrames(p_W, cutoff, 0.0, -1, nullptr);
  return out;
}

QueryStatus DepthHistory::IsFree(const Eigen::Vector3d& p_W, double r_coll_m) const {
  CheckRadius(r_coll_m);
  int index;
  Eigen::Vector3d p_C;
  bool near_field;
  const QueryStatus s = FirstFree(p_W, r_coll_m, &index, &p_C, &near_field);
  if (index < 0) return s;
  const Frame* only = near_field ? nullptr : frames_[static_cast<std::size_t>(index)].get();
  if (ObstacleWithin(p_W, p_C, r_coll_m, only)) return QueryStatus::kNearObstacle;
  if (options_.newer_returns_count && only != nullptr) {
    // The frames newer than the answering one did not see p free with its ball: their
    // returns near p still count.
    for (int j = 0; j < index; ++j) {
      const Frame& g = *frames_[static_cast<std::size_t>(j)];
      if (g.AnyWithin(g.R_CW * p_W + g.p_CW, r_coll_m)) return QueryStatus::kNearObstacle;
    }
  }
  return QueryStatus::kFree;
}

BatchResult DepthHistory::IsFreeBatch(std::span<const Eigen::Vector3d> p_W, double r_coll_m) const {
  BatchResult out;
  for (std::size_t k = 0; k < p_W.size(); ++k) {
    const QueryStatus s = IsFree(p_W[k], r_coll_m);
    ++out.samples_checked;
    if (s != QueryStatus::kFree) {
      out.first_failure = static_cast<int>(k);
      out.status = s;
      return out;
    }
  }
  return out;
}

std::size_t DepthHistory::FrameMemoryBytes(int i) const { return frame(i).Bytes(); }

}  // namespace arcnav
