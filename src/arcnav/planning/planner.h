#pragma once
// The one interface every planner implements (DESIGN §6; OMPL's base::Planner): depth frames
// and odometry in, a committed reference out, evaluable at any time, with a status and a
// read-only view of each round. The simulator, the campaign runner and the ROS node drive
// planners only through this class, so Forward-Arc, RAPPIDS and Florence are interchangeable,
// and nothing outside planning/ needs to know which one it holds.
//
// The public entry points are not virtual: they validate the caller's input the same way for
// every planner (finite start and goal, well-formed frames, odometry and time that never go
// backwards; InputError naming the planner), time the round, keep the round's view, and then
// call the implementation's Do*() hook. Implementations see only validated input.
//
// Compute budgets are counts (candidates, queries), never wall-clock, so results do not depend
// on the machine. Wall-clock per round is measured here and reported in the diagnostics.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "arcnav/common/flat_state.h"
#include "arcnav/common/odometry.h"
#include "arcnav/common/time.h"
#include "arcnav/perception/depth_frame.h"
#include "arcnav/primitives/trajectory.h"

namespace arcnav {

/// Checks odometry at a planner's boundary, for every planner alike: every field finite, and
/// time never going backwards (an equal stamp is accepted). Throws InputError naming `who`.
class OdometryMonitor {
 public:
  void Check(const Odometry& odometry, const std::string& who);
  void Reset() { last_stamp_ns_.reset(); }
  std::optional<TimeNs> last_stamp_ns() const { return last_stamp_ns_; }

 private:
  std::optional<TimeNs> last_stamp_ns_;
};

/// What a planning round did. Expected outcomes are statuses, never exceptions.
enum class PlanStatus {
  kCommitted,       ///< a new plan (and, for Forward-Arc, its verified stop) was committed
  kRecoveryTurn,    ///< nothing feasible, at rest: a turn in place (and its stop) was committed
  kNoFeasiblePlan,  ///< nothing feasible: nothing new, the committed schedule (ending in a stop)
                    ///< stands
  kGoalReached,     ///< a terminal stop at the goal is committed (or was, in an earlier round)
  kEmergencyStop,   ///< (Florence) an emergency braking manoeuvre was committed or is held
  kWaitingForData,  ///< no depth frame or no goal yet: the committed hover stands
};

/// "committed", "recovery_turn", "no_feasible_plan", "goal_reached", "emergency_stop",
/// "waiting_for_data".
const char* ToString(PlanStatus status);

/// True when the round found no feasible candidate of its own: kNoFeasiblePlan and
/// kRecoveryTurn (a turn in place is what a planner does when nothing is feasible).
bool FoundNothingFeasible(PlanStatus status);

/// Per-round diagnostics. Counts are deterministic; compute_ms is wall-clock.
struct PlanDiagnostics {
  PlanStatus status = PlanStatus::kWaitingForData;
  /// Why, in a few words, when the status alone does not say it ("narrow pass", "no
  /// primitive makes progress", "no goal yet", ...); empty otherwise.
  std::string reason;
  int candidates_evaluated = 0;  ///< primitives / candidates examined
  int feasible_count = 0;        ///< of those, feasible (collision-free and within limits)
  int chosen_index = -1;         ///< index of the committed candidate, -1 if none
  long long queries = 0;         ///< perception queries made
  double cost = 0.0;             ///< cost of the chosen candidate (planner-specific)
  double compute_ms = 0.0;       ///< wall-clock of the round (measured by Planner::Plan)
};

/// Why a candidate of a round was rejected (or that it was not).
enum class CandidateVerdict {
  kFeasible,
  kCollision,   ///< a sample is too near an obstacle point
  kUnknown,     ///< a sample no depth frame has seen free
  kLimits,      ///< outside the dynamic limits (deceleration, jerk, thrust, backward swing)
  kNotChecked,  ///< skipped (the planner stopped at the first feasible one)
};
const char* ToString(CandidateVerdict verdict);

/// One candidate of a round, as any caller can draw it.
struct CandidateView {
  /// The candidate in its own local time, from the takeover state (t = 0 at takeover).
  std::shared_ptr<const Trajectory> trajectory;
  /// Its stopping branch, if the planner has one and it was built (Forward-Arc: for every
  /// primitive that was itself free; local time from where it branches off).
  std::shared_ptr<const Trajectory> stop;
  CandidateVerdict verdict = CandidateVerdict::kNotChecked;
  bool stop_failed = false;  ///< the rejection was on the stop, not on the candidate itself
  double cost = 0.0;
};

/// A read-only view of the last planning round, the same for every planner, for pictures,
/// markers, logs and tests (OMPL's getPlannerData()). The counts and the verified radius are
/// always filled; candidates, the guidance path and cells only when round details are kept
/// (Planner::KeepRoundDetails).
struct RoundView {
  TimeNs t_ns = 0;  ///< the round's time t_k
  PlanDiagnostics diagnostics;
  /// The state the round planned from (Forward-Arc: the schedule at t_k + t_p).
  FlatState takeover;
  /// The pass that produced the committed candidate, or the first pass tried when none did
  /// ("nominal", "narrow"; "" for planners with one pass).
  std::string pass;
  /// The committed candidate's forward speed [m/s] (Forward-Arc: the speed of its library, the
  /// level adaptive speed chose); 0 when the round committed none.
  double speed_mps = 0.0;
  /// The collision radius that verified the part of the reference this round committed [m]:
  /// the committing pass's, or, for a turn in place or the goal stop (which stay inside what
  /// an earlier commit verified), that commit's. 0 for planners that do not verify with a
  /// radius.
  double verified_radius_m = 0.0;
  /// The committed reference is at rest from this time on [s], for planners that commit a
  /// stop every round (Forward-Arc, RAPPIDS); nullopt otherwise (Florence).
  std::optional<double> rest_time_s;
  /// Candidates rejected in this round, by reason.
  int count_collision = 0, count_unknown = 0, count_limits = 0;
  /// This round committed something new to the reference: a plan, a turn in place, the stop
  /// at the goal, an emergency stop.
  bool committed = false;
  /// Details (when kept): every candidate in the planner's order, the chosen one's index.
  std::vector<CandidateView> candidates;
  int chosen = -1;
  /// (Forward-Arc with guidance, when kept) the guidance path and the blocked cells of its map
  /// within 20 m of the takeover state, cells of guidance_cell_m.
  std::vector<Eigen::Vector3d> guidance_path;
  std::vector<Eigen::Vector2d> guidance_blocked;
  double guidance_cell_m = 0.0;
};

class Planner {
 public:
  virtual ~Planner() = default;
  Planner(const Planner&) = delete;
  Planner& operator=(const Planner&) = delete;

  /// Short name: "forward_arc", "rappids", "florence".
  virtual std::string name() const = 0;

  /// Period between rounds [ns]: the caller invokes Plan() at Reset time + k·period.
  virtual TimeNs period_ns() const = 0;

  /// Starts a flight: the vehicle is at `start` at time t_ns (the simulator starts at hover;
  /// RAPPIDS also continues a moving start, see its header). Clears all memory, the goal and
  /// the last round. Throws InputError on a non-finite start.
  void Reset(const FlatState& start, TimeNs t_ns);

  /// Sets the goal position p_WG [m] in W. Throws InputError on non-finite input.
  void SetGoal(const Eigen::Vector3d& p_WG);

  /// Adds a depth frame. Throws InputError on a malformed frame (DepthFrame::Validate) or a
  /// stamp older than the previous frame's.
  void AddDepthFrame(const DepthFrame& frame);

  /// Adds an odometry sample. Throws InputError on NaN or time going backwards.
  void AddOdometry(const Odometry& odometry);

  /// Runs one planning round at time t_ns (not before the previous round: InputError), times
  /// it and keeps its view (last_round()).
  PlanDiagnostics Plan(TimeNs t_ns);

  /// The committed reference at time t_ns (any t; before the first plan: the start hover;
  /// past the end of the schedule: at rest at its end). Callers that hand it to a vehicle
  /// still guard against a non-finite state (the ROS node's ReferenceGuard).
  FlatState Reference(TimeNs t_ns) const;

  /// The last round (empty before the first).
  const RoundView& last_round() const { return round_; }

  /// Keep per-candidate details in last_round() (for pictures and markers; costs a copy of
  /// every candidate per round). Off by default.
  void KeepRoundDetails(bool keep) { keep_details_ = keep; }
  bool keeps_round_details() const { return keep_details_; }

  /// The goal, once set.
  const std::optional<Eigen::Vector3d>& goal() const { return p_WG_; }

 protected:
  Planner() = default;

  // The implementation's hooks; the public functions above have validated their input.
  virtual void DoReset(const FlatState& start, TimeNs t_ns) = 0;
  virtual void DoSetGoal(const Eigen::Vector3d& p_WG) = 0;
  virtual void DoAddDepthFrame(const DepthFrame& frame) = 0;
  /// Odometry is validated for every planner; the paper's planners plan on their own reference
  /// and do not use it.
  virtual void DoAddOdometry(const Odometry& /*odometry*/) {}
  /// One round: fills `round` (t_ns set, everything else default; the diagnostics are copied
  /// in afterwards) and returns the diagnostics (compute_ms is filled by Plan()).
  virtual PlanDiagnostics DoPlan(TimeNs t_ns, RoundView* round) = 0;
  virtual FlatState DoReference(TimeNs t_ns) const = 0;

 private:
  OdometryMonitor odometry_;
  std::optional<TimeNs> last_frame_ns_;
  std::optional<TimeNs> last_plan_ns_;
  std::optional<Eigen::Vector3d> p_WG_;
  RoundView round_;
  bool keep_details_ = false;
};

}  // namespace arcnav
