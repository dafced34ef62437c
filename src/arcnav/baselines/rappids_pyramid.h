#pragma once
// Rectangular pyramid partitioning of one depth frame (Bucki, Lee, Mueller, "Rectangular
// Pyramid Partitioning using Integrated Depth Sensors", RA-L 2020, §III–IV), reimplemented
// from the paper's description and DESIGN §6.
//
// A pyramid has its apex at the camera's optical centre, a rectangle of pixels
// [u_min, u_max] × [v_min, v_max] and a base plane z_C = base_depth_m. Every pixel inside the
// rectangle has a depth ≥ the base (a no-return pixel counts as free up to the sensing range
// when `no_return_is_free`), so the pyramid holds no observed surface: any point whose
// distance to the four side planes and to the base is ≥ r_plan is at least r_plan from every
// depth point of the frame (a depth point of an outside pixel lies beyond a side plane, one of
// an inside pixel beyond the base).
//
// Growing a pyramid for a query point p_C (depth z):
//   1. the base is z + r_plan ("at least r_plan beyond the point's depth");
//   2. the footprint — the narrowest pixel rectangle whose side planes keep r_plan from p_C
//      (the planes through the optical centre tangent to the sphere of radius r_plan at p_C)
//      — padded by the search buffer must hold no pixel nearer than the base, else no pyramid;
//   3. the four edges grow outward one pixel row/column at a time, round robin, while the new
//      row/column holds no pixel nearer than the base (and stop at the image border);
//   4. each edge that stopped on an obstacle is pulled back by the search buffer (2 px), so
//      side planes keep a margin from sub-pixel parts of the obstacle, but never inside the
//      footprint (which, with its buffer, was verified free in step 2).
//
// Collision check of a trajectory (§IV-B): the trajectory is expressed in C and split at the
// roots of dz_C/dt into sections monotonic in depth. Each section is walked from its deepest
// point toward its shallow end through a chain of pyramids (the paper's Fig. 4: a trajectory
// passes through several pyramids): a pyramid holding the current point with margin r_plan (a
// pyramid already built for this frame, as the paper reuses them, else one grown at that
// point) covers the section until the trajectory comes within r_plan of one of its side
// planes (the first root of that plane's distance quintic minus r_plan); the base needs no
// test on the way, since the depth only decreases. The exit point starts the next pyramid,
// which — grown at a shallower point — has a shallower base and can reach wider. A section is
// free when the walk reaches its shallow end; it is blocked when no pyramid holds a point,
// when a pyramid gives no progress, or after `max_pyramids_per_section` pyramids.
//
// Near-field rule: the parts of a trajectory whose depth is below `min_collision_distance_m`
// (1.25 m; the original's 1 m leaves a ±2.5° vertical window at 1 m in a 59° image, see
// docs/rappids.md) are not checked: a pyramid is too narrow there to hold the vehicle's
// sphere, the camera sees nothing nearer than its minimum range, and the vehicle is where it
// is (RAPPIDS' single-frame assumption; planners must not sample end points nearer than this).

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "arcnav/baselines/mueller_trajectory.h"
#include "arcnav/perception/depth_frame.h"

namespace arcnav {

/// Parameters of pyramid generation and the collision check. Defaults: DESIGN §6.
struct RappidsCollisionOptions {
  double r_plan_m = 0.46;                  ///< planning radius: margin to side planes and base [m]
  double min_collision_distance_m = 1.25;  ///< depth below which a trajectory is not checked [m]
  int buffer_px = 2;  ///< search buffer around the footprint and obstacle edges [px]
  bool no_return_is_free =
      true;  ///< a 0 (no return) pixel is free up to max range (the paper's sim)
  int max_pyramids_per_section =
      8;  ///< pyramids one depth-monotonic section may pass through; more = blocked

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("r_plan_m", &r_plan_m);
    a->Visit("min_collision_distance_m", &min_collision_distance_m);
    a->Visit("buffer_px", &buffer_px);
    a->Visit("no_return_is_free", &no_return_is_free);
    a->Visit("max_pyramids_per_section", &max_pyramids_per_section);
  }
  /// Throws InputError naming `path`.field.
  void Validate(const std::string& path = "collision") const;
};

/// A rectangular pyramid in the camera frame C (apex at the optical centre).
struct Pyramid {
  int u_min = 0, u_max = 0, v_min = 0, v_max = 0;  ///< inclusive pixel rectangle
  double base_depth_m = 0.0;                       ///< base plane z_C [m]
  /// Inward unit normals of the side planes (left, right, top, bottom), all through the
  /// origin of C: a point p_C is inside iff n·p_C >= 0 for all four and z <= base.
  std::array<Eigen::Vector3d, 4> n_C;

  /// Signed distance of p_C to the nearest face (side planes and base), positive inside.
  double SignedDistance(const Eigen::Vector3d& p_C) const;
};

/// A trajectory's position polynomial in the camera frame: p_C(t) = Σ_k c_C.col(k) t^k.
struct CameraPolynomial {
  Eigen::Matrix<double, 3, 6> c_C = Eigen::Matrix<double, 3, 6>::Zero();
  double duration_s = 0.0;
  Eigen::Vector3d At(double t_s) const;
  static CameraPolynomial FromWorld(const MuellerTrajectory& trajectory,
                                    const Eigen::Isometry3d& X_WC);
};

/// Why a trajectory (or a point) is or is not covered by the frame's pyramids.
enum class PyramidVerdict {
  kFree,             ///< every checked part lies in a pyramid with margin r_plan
  kObstacle,         ///< an observed surface is too near: a footprint holds a pixel nearer
                     ///< than its base, or the trajectory leaves through a face that stopped
                     ///< on an obstacle
  kOutsideView,      ///< the trajectory (or point) leaves what the frame sees: behind the
                     ///< camera, outside the image, a face on the image border, beyond range
  kTooManyPyramids,  ///< a section needs more than max_pyramids_per_section (conservative)
};
const char* ToString(PyramidVerdict verdict);

/// Pyramid partitioning of one frame. Holds a reference to the frame: it must outlive this
/// object. Not thread-safe (it caches the pyramids built so far).
class PyramidPartitioner {
 public:
  /// Throws InputError on invalid options or a malformed frame.
  PyramidPartitioner(const DepthFrame& frame, const RappidsCollisionOptions& options);

  /// Starts over on another frame (which must outlive this object): drops the pyramids and
  /// counters, keeps the table storage. Throws InputError on a malformed frame.
  void Reset(const DepthFrame& frame);

  /// Grows a pyramid around p_C (steps 1–4 above), without storing it. nullopt when the point
  /// is behind the camera, projects outside the image, or its footprint holds a pixel nearer
  /// than z + r_plan.
  std::optional<Pyramid> GrowPyramid(const Eigen::Vector3d& p_C) const;

  /// A necessary condition for any pyramid of this frame to hold p_C with margin r_plan, and
  /// so for a trajectory through p_C (at a checked depth) to be free: p_C lies in front of the
  /// camera, inside the image and within range, and its footprint (without the search buffer)
  /// holds no pixel nearer than z + r_plan — a pyramid holding the sphere contains the
  /// footprint's pixels, all at least its base ≥ z + r_plan deep. Costs one footprint test,
  /// no trajectory: planners use it on a candidate's end point before building anything.
  /// kFree when the condition holds (the point may still be unholdable).
  PyramidVerdict PointHoldable(const Eigen::Vector3d& p_C) const;

  /// True iff the polynomial on [t_a, t_b] (depth-monotonic) stays inside `pyramid` with
  /// margin `margin_m` to every face.
  static bool SectionInside(const Pyramid& pyramid, const CameraPolynomial& poly, double t_a,
                            double t_b, double margin_m);

  /// The collision check described above, with the reason when it fails. Grown pyramids are
  /// kept for later calls on the same frame.
  PyramidVerdict Check(const CameraPolynomial& poly);
  PyramidVerdict Check(const MuellerTrajectory& trajectory_W);
  /// Check(...) == kFree.
  bool IsCollisionFree(const MuellerTrajectory& trajectory_W);
  bool IsCollisionFree(const CameraPolynomial& poly);

  /// Effective depth of a pixel [m]: its depth, or max range for a no-return pixel when
  /// `no_return_is_free` (else 0, i.e. an obstacle at the camera).
  float EffectiveDepth(int u, int v) const;

  const std::vector<Pyramid>& pyramids() const { return pyramids_; }
  long long containment_checks() const { return containment_checks_; }
  long long pyramids_grown() const { return pyramids_grown_; }
  long long grow_failures() const { return grow_failures_; }
  const DepthFrame& frame() const { return *frame_; }
  const RappidsCollisionOptions& options() const { return options_; }

 private:
  // The footprint of p_C for radius r: the pixel rectangle of the planes tangent to its sphere
  // (clamped to the image). False when p_C is behind, outside the image, or its sphere reaches
  // the camera.
  bool Footprint(const Eigen::Vector3d& p_C, double r, int* u0, int* u1, int* v0, int* v1) const;
  std::optional<Pyramid> Grow(const Eigen::Vector3d& p_C, PyramidVerdict* why) const;
  bool RectFree(int u0, int u1, int v0, int v1, float base) const;
  bool RowFree(int v, int u0, int u1, float base) const;
  bool ColFree(int u, int v0, int v1, float base) const;
  Pyramid MakePyramid(int u0, int u1, int v0, int v1, double base) const;
  // A stored pyramid other than `exclude` holding p_C with margin r_plan, else one grown at
  // p_C (stored); its index, or -1 when none can be grown (the reason in *why).
  int PyramidAt(const Eigen::Vector3d& p_C, int exclude, PyramidVerdict* why);
  // A pyramid grown at p_C, stored; its index, or -1 (the reason in *why).
  int GrowAt(const Eigen::Vector3d& p_C, PyramidVerdict* why);
  // Where the walk from t toward t_end leaves `pyramid`: the first time within r_plan of a
  // side face (t_end and face −1 if none); stuck when that is at once (no progress).
  struct Exit {
    double t;
    int face;
    bool stuck;
  };
  Exit ExitFrom(const Pyramid& pyramid, const CameraPolynomial& poly, double t, double t_end) const;
  // The pyramid walk over one depth-monotonic section [t_a, t_b] (see the file comment).
  PyramidVerdict SectionCovered(const CameraPolynomial& poly, double t_a, double t_b,
                                bool deep_at_a);
  // The reason a walk leaving `pyramid` through side face `face` (left, right, top, bottom)
  // fails: outside the view when that face lies on the image border, else an obstacle.
  PyramidVerdict FaceVerdict(const Pyramid& pyramid, int face) const;
  void BuildTables() const;

  const DepthFrame* frame_ = nullptr;
  mutable bool tables_built_ = false;
  RappidsCollisionOptions options_;
  // The effective depth image and its minima over blocks of kBlockPx pixels, for minima over
  // row and column segments in O(kBlockPx + size / kBlockPx): row_blocks_[v·nu + b] = min of
  // row v over columns [b·kBlockPx, (b+1)·kBlockPx), col_blocks_[b·W + u] = min of column u
  // over rows [b·kBlockPx, (b+1)·kBlockPx). Built lazily, once per frame, on the first
  // footprint test (one pass over the image, ≈ 0.05 ms at 424×240); the storage is kept across
  // Reset(). (The sparse tables this replaced answered a segment in O(1) but cost ≈ 6 M
  // instructions to build per frame, 60 % of a round at 1000 candidates: docs/rappids.md.)
  mutable std::vector<float> depth_;
  mutable std::vector<float> row_blocks_;
  mutable std::vector<float> col_blocks_;
  std::vector<Pyramid> pyramids_;
  long long containment_checks_ = 0;
  long long pyramids_grown_ = 0;
  long long grow_failures_ = 0;
};

}  // namespace arcnav
