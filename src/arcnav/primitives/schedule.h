#pragma once
// The committed reference schedule Σ (the paper §III-A, Fig. 3; DESIGN §4): time-stamped
// segments in absolute time (double seconds on the simulation clock), evaluable at any t.
//
// At planning round k (time t_k, period t_p) the planner takes the reference S = Σ(t_k + t_p),
// builds a primitive γ from S and a stop from γ(t_p), verifies both, and commits:
//   new Σ = old Σ on [.., t_k + t_p),  γ on [t_k + t_p, t_k + 2t_p),  stop from t_k + 2t_p.
// If nothing is feasible it commits nothing and the vehicle runs out the old schedule, which
// ends in a stop. Since every commit ends with a stop, Σ always ends at rest (EndsAtRest()).
//
// Segment i covers [t_start_i, t_start_{i+1}); the last one covers [t_start, ∞) and is
// evaluated past its duration through its own continuation (a stop: at rest). Before the first
// segment, the first segment's start state (after Reset: the hover) is returned.

#include <deque>
#include <memory>
#include <string>

#include "arcnav/common/flat_state.h"
#include "arcnav/primitives/trajectory.h"

namespace arcnav {

/// What a segment is (for diagnostics and pictures).
enum class SegmentKind { kHover, kPrimitive, kStop };
const char* ToString(SegmentKind kind);

/// One piece of the schedule: `trajectory` evaluated at local time t − t_start_s.
struct ScheduleSegment {
  double t_start_s = 0.0;
  SegmentKind kind = SegmentKind::kHover;
  std::shared_ptr<const Trajectory> trajectory;
};

/// Parameters of a Schedule.
struct ScheduleOptions {
  /// Segments that ended more than this long before the latest commit time are dropped [s],
  /// >= 0 (memory stays bounded; evaluate the past only within this window).
  double retention_s = 5.0;
  /// Commit() checks that γ starts at Σ(t_k + t_p) and the stop at γ(t_p).
  bool check_seams = true;
  /// Per-quantity tolerance of that check: |x − y| <= tol·(1 + |y|) [SI units], > 0.
  double seam_tolerance = 1e-6;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("retention_s", &retention_s);
    a->Visit("check_seams", &check_seams);
    a->Visit("seam_tolerance", &seam_tolerance);
  }
  void Validate(const std::string& path = "schedule") const;
};

class Schedule {
 public:
  /// A schedule hovering at the origin (yaw 0) from t = 0; call Reset to place it.
  explicit Schedule(const ScheduleOptions& options = {});

  /// Drops everything; hovers at `hover`'s position and yaw (its derivatives are ignored)
  /// from t0_s on. Throws InputError on non-finite input.
  void Reset(const FlatState& hover, double t0_s);

  /// Commits round k (see the file comment). Pre-conditions (InputError): finite t_k_s >= the
  /// previous commit's t_k and >= the Reset time; t_p_s > 0; primitive and stop non-null;
  /// primitive->duration_s() >= t_p_s; with check_seams, the seams match within tolerance.
  void Commit(double t_k_s, double t_p_s, std::shared_ptr<const Trajectory> primitive,
              std::shared_ptr<const Trajectory> stop);

  /// The reference at absolute time t_s (any finite t). Allocation-free.
  FlatState Evaluate(double t_s) const;

  /// Start of the first kept segment and end of the last one's duration [s].
  double start_time_s() const { return segments_.front().t_start_s; }
  double end_time_s() const;

  /// True when the state at end_time_s() (and so forever after) is at rest: |v|, |a|, |j|,
  /// |snap|, |yaw rate|, |yaw acc| all <= tolerance.
  bool EndsAtRest(double tolerance = 1e-6) const;

  /// Moves every segment by delta_W (position only; times and derivatives unchanged): the
  /// whole reference re-expressed in an odometry frame that jumped by delta_W, so that a vehicle
  /// tracking its estimate stays where it physically was. Throws InputError on non-finite input.
  void Translate(const Eigen::Vector3d& delta_W);

  /// Drops segments that end at or before t_s (the one covering t_s stays).
  void PruneBefore(double t_s);

  /// The segments, ordered by start time (never empty).
  const std::deque<ScheduleSegment>& segments() const { return segments_; }
  int commit_count() const { return commit_count_; }
  /// The t_k of the last Commit (or the Reset time before any).
  double last_commit_s() const { return last_commit_s_; }

 private:
  ScheduleOptions options_;
  std::deque<ScheduleSegment> segments_;
  double reset_time_s_ = 0.0;
  double last_commit_s_ = 0.0;
  int commit_count_ = 0;
};

/// Largest normalised mismatch max |x − y| / (1 + |y|) over p, v, a, j, snap, yaw (mod 2π),
/// yaw rate and yaw acc of two flat states (0 when equal).
double FlatStateMismatch(const FlatState& x, const FlatState& y);

}  // namespace arcnav
