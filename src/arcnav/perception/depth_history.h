#pragma once
// A short history of depth frames that answers "has this world point been seen free, and how
// far is the nearest obstacle point": the NanoMap query semantics the paper uses (§III-B;
// DESIGN §5), with a per-frame structure that is ~40x cheaper to build than a k-d tree per
// frame (NanoMap) and still exact (docs/perception.md).
//
// Semantics of a query at p_W (the reference; the brute-force test re-implements it):
//   1. Walk the frames newest to oldest. A frame sees p as *free* when, with p_C = X_CW p_W,
//      either |p_C| <= self_radius_m (the vehicle's own neighbourhood, see the options), or
//      p_C.z > 0 (else kBehind), p projects onto a pixel of the image (else kOutsideView),
//      p_C.z <= max_range_m (else kBeyondRange), and the pixel has a return with
//      p_C.z < depth - occlusion_margin_m (else kOccluded), or no return and either the pixel
//      is flagged beyond_range (a return beyond the range: free to it) or the policy calls
//      no return free (kFreeToRange, kFreePastBlindBand; with kUnknown: kOccluded). With
//      kUnknown and beyond_range_fill_px = h, a pixel without a return is flagged beyond_range
//      at insertion when a flagged pixel and no return lie within h pixels of it (in the
//      frame's own flags: a spread flag spreads no further).
//   2. The first frame that sees p free answers: its obstacle points are the back-projections
//      of its pixels with a return (CameraIntrinsics::BackProject) that the multi-view check
//      did not refute (confirm_frames; off by default: every return). The nearest one (k = 1)
//      gives nearest_distance_m; p is in collision (kNearObstacle) if that distance < r_coll.
//   3. If no frame sees p free, the status is the newest frame's reason; kNoData when empty.
//   The answer rule refines step 2 (answer_rule; NanoMap's by default, the Forward-Arc planner
//   uses kHeldView): with kHeldView the answering frame must also hold the whole r_coll-ball
//   about p in its view and range (with kUnknown and kFreePastBlindBand also beyond its
//   min_range_m: the blind band leaves no return), and a point that no frame holds is answered
//   only in the near field of the newest frame that sees it free, or with those two policies in
//   the take-off zone (within min_range_m + r of the first camera since construction or Clear:
//   its blind band, which no frame can see and the take-off assumes clear), against every kept
//   frame's points.
//   max_keyframes keeps frames that left the window, queried after it.
//
// Structure per frame: a pyramid over 4x4-pixel tiles. Every node bounds the points of its
// pixels by an axis-aligned box in C (the box of its returns, rounded outwards to float); a
// search descends only into nodes whose box is within r_coll of p and tests real points at the
// leaves. Pruning uses a box that contains every point of the node, so it never discards a
// point that could be within r_coll: IsFree is
// exact (the same answer as brute force over all pixels) up to floating-point rounding, below
// 1e-9 m. Nearest-point queries use the same pyramid as a branch-and-bound search, also exact.
//
// Not thread-safe for concurrent queries (the query counter is a plain member); use one
// history per planner.

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "arcnav/common/time.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/perception/depth_frame.h"

namespace arcnav {

/// Which frame answers a query for the ball of radius r about p (r: the collision radius the
/// query checks with).
enum class AnswerRule {
  /// NanoMap's (the paper, Florence): the newest frame that sees p free; p is in collision when
  /// that frame has an obstacle point within r.
  kNanoMap,
  /// arcnav's: the newest frame that sees p free AND holds the whole r-ball inside each side
  /// plane of its frustum and within its range (the view margin is the query's own radius), so
  /// an obstacle within r beside a frame's view is never missed (a low ceiling above the
  /// ±29.5° vertical field of view, a wall beside the camera). A point that no frame holds is
  /// answered only within the near field of the newest frame that sees it free, at most
  /// r / sin θ from that camera (θ: the frustum's narrowest half-angle, from that frame's own
  /// intrinsics; 1.22 m for r = 0.6 m on a D455 at 424x240): the band in front of a camera at
  /// rest that no frame taken there can hold, without which a vehicle could not take off. Such
  /// a point is in collision when ANY kept frame, window or keyframe, has an obstacle point
  /// within r (the scenes are static: every return seen is a surface), so a wall that left the
  /// view while the vehicle turned in place beside it is still found. Elsewhere a point no
  /// frame holds is not seen free (kOutsideView). With r = 0 both rules are NanoMap's.
  kHeldView,
};

/// What a pixel without a return (depth 0: nothing within range, or a dropout) means.
enum class NoReturnPolicy {
  kFreeToRange,  ///< free up to max_range_m along the pixel's ray (the paper's simulation)
  /// unknown: points on that ray are not seen free (status kOccluded), unless the pixel is
  /// flagged beyond_range; and no frame answers for a ball reaching into its blind band
  /// (nearer than min_range_m), where a surface leaves no return either.
  kUnknown,
  /// free past the blind band: a pixel without a return is free to the range, as with
  /// kFreeToRange, but no frame answers for a ball reaching into its blind band, as with
  /// kUnknown. The paper's policy without the hazard of surfaces nearer than min_range_m; it
  /// still calls free what a dropout, an occlusion band or open sky hides.
  kFreePastBlindBand,
};

/// Whether `policy` counts a pixel without a return as free along its ray (to the range).
inline bool NoReturnIsFree(NoReturnPolicy policy) { return policy != NoReturnPolicy::kUnknown; }
/// Whether `policy` keeps frames from answering within their blind band (and so needs the
/// take-off zone).
inline bool BlindBandIsUnseen(NoReturnPolicy policy) {
  return policy != NoReturnPolicy::kFreeToRange;
}

struct DepthHistoryOptions {
  /// Length of the history window [s]. A frame is kept while its age relative to the newest
  /// frame is in [0, history_s): a frame exactly history_s older than the newest is dropped,
  /// so a 1 s window at 30 Hz holds 30 frames. The paper: 1 s.
  double history_s = 1.0;
  /// Hard cap on the number of frames kept (memory bound, ~0.48 MB per 424x240 frame);
  /// the oldest are dropped first. Default 30 (1 s at 30 Hz).
  int max_frames = 30;
  /// Meaning of a pixel without a return. Default kFreeToRange (the paper's simulation, and
  /// NanoMap). Use kUnknown on a real D455 whose dropouts can hide close obstacles.
  NoReturnPolicy no_return_policy = NoReturnPolicy::kFreeToRange;
  /// A point seen at a pixel with a return counts as free only if it is nearer than the
  /// measured depth by at least this margin [m] (NanoMap: no margin, which lets noise on a
  /// surface call points on it free). Default 0.1 m.
  double occlusion_margin_m = 0.1;
  /// The vehicle's own neighbourhood [m]: a point within this distance of a frame's camera
  /// centre counts as seen free by that frame, whatever the image says, because the vehicle
  /// occupied that space when it took the frame, and a depth camera sees nothing nearer than
  /// its min_range_m (D455: 0.4 m). Obstacle points are still checked as usual. This replaces
  /// NanoMap's special case for the newest frame (a 0.7 m dead band, 0.5 m behind allowed).
  /// Not a configuration key: it is the vehicle's radius, which lives in one place
  /// (vehicle.radius_m), and the planner that owns the history sets it from there. Default
  /// 0.3 m; 0 disables the rule.
  double self_radius_m = 0.3;
  /// Which frame answers a query (AnswerRule). Default NanoMap's; the Forward-Arc planner
  /// uses held_view.
  AnswerRule answer_rule = AnswerRule::kNanoMap;
  /// Keyframes (arcnav's extension): frames leaving the history_s window are kept, up to
  /// max_keyframes and for keyframe_max_age_s, when their camera is at least
  /// keyframe_spacing_m from, or keyframe_angle_rad rotated from, the newest keyframe. A
  /// vehicle that slows down or stops then still remembers the walls it saw on its way in
  /// (the scenes are static and the poses exact in simulation). Queried after the window's
  /// frames, oldest last. Default 0: NanoMap's window only.
  int max_keyframes = 0;
  double keyframe_spacing_m = 0.75;
  double keyframe_angle_rad = 0.5;
  double keyframe_max_age_s = 10.0;
  /// Multi-view check of returns (arcnav's; flying pixels, docs/perception.md "Returns the
  /// frames before saw through"). When a frame is inserted, each of its returns at a depth
  /// edge (a 4-neighbour's return differs from it by more than the tolerance) is compared with
  /// the confirm_frames frames inserted just before it that are still in the window: a frame
  /// that saw through it (its pixel there reads farther by more than the tolerance, or beyond
  /// the range) and has no return within confirm_window_px pixels of it at its depth (within
  /// the tolerance) refutes it. A refuted return is no obstacle point of its frame; it still
  /// bounds what the frame sees free (points behind it stay occluded). A return where a frame
  /// before could not look (outside its view, nearer than its min_range_m, beyond its range,
  /// behind a nearer surface, or at a pixel without a return) is never refuted. Tolerance at
  /// depth z: confirm_tolerance_m + confirm_tolerance_per_m2 · z² (stereo error grows as z²).
  /// 0 = off (the default, NanoMap's: every return counts). The price: where a frame shows a
  /// structure first (a branch coming into the matcher's reach), its returns at depth edges
  /// count one frame later per refuting frame; its interior counts at once, so only a
  /// structure one or two pixels across is delayed whole.
  int confirm_frames = 0;
  int confirm_window_px = 2;
  double confirm_tolerance_m = 0.1;
  double confirm_tolerance_per_m2 = 0.02;
  /// Returns seen later count (arcnav's; thin obstacles, docs/perception.md "A thin obstacle
  /// seen late"). A frame older than the newest answers only where the newer frames do not
  /// (they see p behind a surface, outside their view, or do not hold its ball); with this on,
  /// the returns of those newer frames within r of p count too, so an obstacle that only the
  /// newer frames show (a branch the matcher loses at a distance, found as the vehicle comes
  /// nearer) is not overruled by the older frames that saw through it. Off by default
  /// (NanoMap's: the answering frame's returns alone).
  bool newer_returns_count = false;
  /// A held view must also see inside the ball (arcnav's; held_view only; docs/perception.md,
  /// "What the held-view rule does not see"): a frame answers only when no return of it lies
  /// nearer its camera than the ray's entry into the ball, along any ray through the ball, so a
  /// surface inside the ball cannot hide behind another one nearer that camera. Exact for the
  /// returns; a pixel without a return counts as no occluder. Off by default (the frames answer
  /// as before; flown in one campaign so far, docs/perception.md).
  bool held_view_sees_inside = false;
  /// The horizon past a far floor (arcnav's; unknown policy only; docs/perception.md, "The
  /// horizon past a far floor"): a pixel without a return counts as beyond range (free to the
  /// range) when a beyond-range return lies within this many pixels of it and no return
  /// within range does. 0 = off (the default); at most 100.
  int beyond_range_fill_px = 0;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("history_s", &history_s);
    a->Visit("max_frames", &max_frames);
    a->VisitEnum(
        "no_return_policy", &no_return_policy,
        EnumNames<NoReturnPolicy>{{NoReturnPolicy::kFreeToRange, "free_to_range"},
                                  {NoReturnPolicy::kUnknown, "unknown"},
                                  {NoReturnPolicy::kFreePastBlindBand, "free_past_blind_band"}});
    a->Visit("occlusion_margin_m", &occlusion_margin_m);
    a->VisitEnum("answer_rule", &answer_rule,
                 EnumNames<AnswerRule>{{AnswerRule::kNanoMap, "nanomap"},
                                       {AnswerRule::kHeldView, "held_view"}});
    a->Visit("max_keyframes", &max_keyframes);
    a->Visit("keyframe_spacing_m", &keyframe_spacing_m);
    a->Visit("keyframe_angle_rad", &keyframe_angle_rad);
    a->Visit("keyframe_max_age_s", &keyframe_max_age_s);
    a->Visit("confirm_frames", &confirm_frames);
    a->Visit("confirm_window_px", &confirm_window_px);
    a->Visit("confirm_tolerance_m", &confirm_tolerance_m);
    a->Visit("confirm_tolerance_per_m2", &confirm_tolerance_per_m2);
    a->Visit("newer_returns_count", &newer_returns_count);
    a->Visit("held_view_sees_inside", &held_view_sees_inside);
    a->Visit("beyond_range_fill_px", &beyond_range_fill_px);
  }
  /// Throws InputError naming the key: history_s in (0, 60], max_frames in [1, 1000],
  /// occlusion_margin_m and self_radius_m finite and >= 0, confirm_frames in [0, 10],
  /// confirm_window_px in [0, 8], the confirm tolerances finite and >= 0, beyond_range_fill_px
  /// in [0, 100].
  void Validate(const std::string& path = "depth_history") const;
};

/// Outcome of a query. Only kFree means "verified free"; everything else is infeasible for a
/// planner.
enum class QueryStatus {
  kFree,          ///< seen free by some frame and no obstacle point within r_coll there
  kNearObstacle,  ///< seen free, but an obstacle point of the answering frame is within r_coll
  kOccluded,      ///< (newest frame) at or behind the measured surface, or no return + kUnknown
  kOutsideView,   ///< (newest frame) projects outside the image
  kBeyondRange,   ///< (newest frame) farther along z_C than max_range_m
  kBehind,        ///< (newest frame) behind the camera (z_C <= 0)
  kNoData,        ///< the history is empty
};

/// "free", "near_obstacle", "occluded", "outside_view", "beyond_range", "behind", "no_data".
const char* ToString(QueryStatus status);

/// Full answer of DepthHistory::Query.
struct QueryResult {
  QueryStatus status = QueryStatus::kNoData;
  /// Distance [m] from p to the nearest obstacle point of the answering frame; +inf if that
  /// frame has no point; 0 when no frame answered (treat as blocked).
  double nearest_distance_m = 0.0;
  /// Index of the answering frame, 0 = newest; -1 when no frame sees the point free.
  int frame_index = -1;
  /// Stamp of the answering frame; 0 when frame_index == -1.
  TimeNs frame_stamp_ns = 0;
};

/// Answer of DepthHistory::IsFreeBatch.
struct BatchResult {
  int first_failure = -1;  ///< index of the first sample that is not kFree; -1 if all are
  QueryStatus status = QueryStatus::kFree;  ///< that sample's status; kFree if all are free
  int samples_checked = 0;                  ///< samples queried (first_failure + 1 on failure)
};

class DepthHistory {
 public:
  /// Throws InputError if the options do not validate.
  explicit DepthHistory(const DepthHistoryOptions& options = {});
  ~DepthHistory();
  DepthHistory(DepthHistory&&) noexcept;
  DepthHistory& operator=(DepthHistory&&) noexcept;
  DepthHistory(const DepthHistory&) = delete;
  DepthHistory& operator=(const DepthHistory&) = delete;

  /// Adds a frame as the newest and drops frames that fall out of the window (or beyond
  /// max_frames). Throws InputError if the frame does not validate (DepthFrame::Validate: size
  /// mismatch, bad intrinsics, NaN or non-rigid pose, bad depth) or if its stamp is older than
  /// the newest frame's (an equal stamp is accepted). Cost: O(pixels), ~0.2 ms at 424x240.
  void Insert(const DepthFrame& frame);

  /// Moves the frames stamped at or before through_ns by delta_W in W (their camera poses; the
  /// take-off zone with them when its frame is among them): they were registered with an
  /// odometry estimate that has since jumped by delta_W (a VIO correction), and the frames after
  /// it see the scene moved by that much. Throws InputError on a non-finite offset.
  void Reregister(const Eigen::Vector3d& delta_W, TimeNs through_ns);

  /// Drops every frame (queries then return kNoData). Keeps the query count.
  void Clear();

  /// Frames held: the window's and then the keyframes (index 0 = newest).
  int size() const { return static_cast<int>(frames_.size()); }
  int keyframe_count() const { return keyframes_; }
  bool empty() const { return frames_.empty(); }
  /// Stamp of frame i (0 = newest). Throws InputError if i is out of range.
  TimeNs stamp_ns(int i) const;
  /// Pose of the camera of frame i in W. Throws InputError if i is out of range.
  const Eigen::Isometry3d& X_WC(int i) const;
  /// Relative transform X_CiCj between the cameras of frames i and j (NanoMap's edges).
  Eigen::Isometry3d X_CiCj(int i, int j) const;

  /// How frame i alone sees p_W: kFree ("seen free", step 1 above), kOccluded, kOutsideView,
  /// kBeyondRange or kBehind. Does not look at obstacle points and is not counted.
  QueryStatus Visibility(const Eigen::Vector3d& p_W, int i) const;

  /// Full query with the exact nearest obstacle distance (branch and bound, ~1-5 µs), for the
  /// ball of radius r_coll_m (the answer rule's radius; default 0: NanoMap's rule, never
  /// kNearObstacle). kNearObstacle if that distance < r_coll_m. With kHeldView and an answer
  /// from the near field the distance is the smallest over every kept frame. Throws InputError
  /// on a non-finite p_W or a negative / non-finite r_coll_m.
  QueryResult Query(const Eigen::Vector3d& p_W, double r_coll_m = 0.0) const;

  /// Query with NanoMap's rule (radius 0) whose nearest-point search stops at a distance the
  /// caller chooses once the answering frame is known: `cutoff_m(frame_index, p_C)` (p_C: the point
  /// in that frame's camera) returns a distance [m]; nearest_distance_m is then exact when it is
  /// below that distance and +inf otherwise (status as Query with r_coll_m = 0). For callers that
  /// need the distance only nearby, e.g. a probability that vanishes beyond a few σ: the bound
  /// prunes the branch and bound from the start. `cutoff_m` is not called when no frame answers.
  QueryResult Query(const Eigen::Vector3d& p_W,
                    const std::function<double(int, const Eigen::Vector3d&)>& cutoff_m) const;

  /// The collision fast path: the status of Query(p_W, r_coll_m) without computing the
  /// distance (a search that stops at the first obstacle point within r_coll_m). Exact. The
  /// answer rule's ball is the query's: r_coll_m is the view margin and sets the near field.
  QueryStatus IsFree(const Eigen::Vector3d& p_W, double r_coll_m) const;

  /// IsFree over the samples of a trajectory in order; stops at the first sample that is not
  /// kFree. An empty span gives {-1, kFree, 0}.
  BatchResult IsFreeBatch(std::span<const Eigen::Vector3d> p_W, double r_coll_m) const;

  /// Number of point queries made (Query, IsFree, each sample IsFreeBatch checked), for
  /// deterministic compute budgets.
  std::int64_t query_count() const { return query_count_; }
  void ResetQueryCount() { query_count_ = 0; }
  /// IsFree answers given by its memo (no search), since construction.
  std::int64_t memo_answers() const { return memo_answers_; }
  /// Returns refuted by the multi-view check (confirm_frames) and returns it compared, since
  /// construction.
  std::int64_t refuted_returns() const { return refuted_returns_; }
  std::int64_t compared_returns() const { return compared_returns_; }

  /// Heap bytes held for frame i (depth copy, pyramid, tables).
  std::size_t FrameMemoryBytes(int i) const;

  const DepthHistoryOptions& options() const { return options_; }

 private:
  struct Frame;
  const Frame& frame(int i) const;
  /// With held_view_sees_inside, whether frame f sees inside the ball of radius r about p_C
  /// (Frame::HidesPartOfBall); true without it.
  bool SeesInside(const Frame& f, const Eigen::Vector3d& p_C, double r) const;
  /// The frame that answers for the r-ball about p_W under the answer rule (index -1 if none);
  /// *near_field tells whether it answers by the near-field rule (no frame holds the ball).
  QueryStatus FirstFree(const Eigen::Vector3d& p_W, double r, int* index, Eigen::Vector3d* p_C,
                        bool* near_field) const;
  /// A return found by IsFree: where it is, its squared distance from the query point (in
  /// the frame's camera), and its frame.
  struct Obstacle {
    Eigen::Vector3d p_W;
    double dist2_at_query = 0.0;
    const Frame* frame = nullptr;
  };
  /// A ball about c_W with no return nearer than clear_m: of `frame`, or of every kept frame
  /// (frame == nullptr).
  struct FreeBall {
    Eigen::Vector3d c_W;
    double clear_m = 0.0;
    const Frame* frame = nullptr;
    std::int64_t through_serial = 0;  // (frame == nullptr) the newest frame it holds for
  };
  /// Whether a return lies within r of p_W: of frame `only` (p_C: p_W in its camera), or of any
  /// kept frame (only == nullptr: near-field answers). Exact, and memoized: the free balls and
  /// returns it found answer later queries they decide, across insertions (a ball of every
  /// frame is shrunk to hold the newer frames' returns too before it answers).
  bool ObstacleWithin(const Eigen::Vector3d& p_W, const Eigen::Vector3d& p_C, double r,
                      const Frame* only) const;
  /// Whether a return of `only` (or of any kept frame) lies within r of p_W (no memo); the
  /// first found in *hit.
  bool Search(const Eigen::Vector3d& p_W, const Eigen::Vector3d& p_C, double r, const Frame* only,
              Obstacle* hit) const;
  /// The nearest search behind ObstacleWithin (no memo): the distance of the nearest return of
  /// `only` (or of every kept frame) nearer than cutoff_m, +inf if none, and that return in
  /// *nearest. Over every frame it stops at the first return nearer than enough_m.
  double Nearest(const Eigen::Vector3d& p_W, const Eigen::Vector3d& p_C, double cutoff_m,
                 double enough_m, const Frame* only, Obstacle* nearest) const;
  /// The same over the kept frames inserted after `after_serial` (-1: all), newest first, each
  /// searching only nearer than the best so far; *nearest only when given.
  double NearestOfFrames(const Eigen::Vector3d& p_W, double cutoff_m, double enough_m,
                         std::int64_t after_serial, Obstacle* nearest) const;
  void ForgetMemo() const;
  /// Drops the memo's entries of a frame that leaves the history.
  void ForgetFrame(const Frame* f) const;
  /// The multi-view check of a new frame's returns against the frames before it
  /// (confirm_frames): marks the refuted ones.
  void ConfirmReturns(Frame* f);
  QueryResult QueryWithCutoff(
      const Eigen::Vector3d& p_W, double r,
      const std::function<double(int, const Eigen::Vector3d&)>& cutoff_m) const;

  DepthHistoryOptions options_;
  TimeNs window_ns_ = 0;
  std::deque<std::unique_ptr<Frame>> frames_;  // newest first: the window, then keyframes
  int keyframes_ = 0;                          // how many of frames_ (at the back) are keyframes
  std::int64_t next_serial_ = 0;               // Frame::serial of the next frame inserted
  // The first frame since construction or Clear: the take-off camera and its blind band.
  bool have_takeoff_ = false;
  Eigen::Vector3d takeoff_c_W_ = Eigen::Vector3d::Zero();
  TimeNs takeoff_stamp_ns_ = 0;
  double takeoff_min_range_m_ = 0.0;
  std::vector<std::unique_ptr<Frame>> pool_;   // dropped frames, reused to avoid allocation
  std::vector<std::uint32_t> spread_scratch_;  // beyond_range_fill_px's summed-area tables
  mutable std::int64_t query_count_ = 0;
  // IsFree's memo (ObstacleWithin): kept across insertions (a frame's entries go with it),
  // cleared when the frames move (Reregister) or go (Clear). Queries are const but fill it: a
  // DepthHistory is used from one thread at a time, like its planner.
  mutable std::vector<FreeBall> free_balls_;
  mutable std::vector<Obstacle> obstacles_;
  mutable std::int64_t memo_answers_ = 0;
  std::int64_t refuted_returns_ = 0;
  std::int64_t compared_returns_ = 0;
  std::vector<int> edge_pixels_;  // ConfirmReturns' scratch
};

}  // namespace arcnav
