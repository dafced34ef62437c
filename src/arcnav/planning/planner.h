#pragma once
// The one interface every planner implements (DESIGN §6): depth frames and odometry in, a
// committed reference out, evaluable at any time, with a status and diagnostics per round.
// The simulator's trial runner, the campaign runner and the ROS node drive planners only
// through this interface, so Forward-Arc, RAPPIDS and Florence are interchangeable.
//
// Compute budgets are counts (candidates, queries), never wall-clock, so results do not depend
// on the machine. Wall-clock per round is measured and reported in the diagnostics.

#include <memory>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "arcnav/common/flat_state.h"
#include "arcnav/common/time.h"
#include "arcnav/perception/depth_frame.h"

namespace arcnav {

/// Vehicle state estimate: pose of the body frame B (FLU) in W (ENU), velocity in W, body
/// rates in B.
struct Odometry {
  TimeNs stamp_ns = 0;
  Eigen::Vector3d p_WB = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v_WB = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_B = Eigen::Vector3d::Zero();
};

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

/// What a planning round did. Expected failures are statuses, never exceptions.
enum class PlanStatus {
  kCommitted,       ///< a new plan was committed
  kNoFeasiblePlan,  ///< nothing feasible: the committed schedule (ending in a stop) stands
  kGoalReached,     ///< a terminal stop at the goal is committed
  kEmergencyStop,   ///< (Florence) an emergency braking manoeuvre was committed
  kWaitingForData,  ///< no depth frame or no goal yet: the committed hover stands
};

const char* ToString(PlanStatus status);

/// Per-round diagnostics. Counts are deterministic; compute_ms is wall-clock.
struct PlanDiagnostics {
  PlanStatus status = PlanStatus::kWaitingForData;
  int candidates_evaluated = 0;  ///< primitives / candidates examined
  int feasible_count = 0;        ///< of those, feasible (collision-free and within limits)
  int chosen_index = -1;         ///< index of the committed candidate, -1 if none
  long long queries = 0;         ///< perception queries made
  double cost = 0.0;             ///< cost of the chosen candidate (planner-specific)
  double compute_ms = 0.0;       ///< wall-clock of the round
};

class Planner {
 public:
  virtual ~Planner() = default;

  /// Short name: "forward_arc", "rappids", "florence".
  virtual std::string name() const = 0;

  /// Starts a flight: the vehicle hovers at `start` at time t_ns. Clears all memory.
  virtual void Reset(const FlatState& start, TimeNs t_ns) = 0;

  /// Sets the goal position p_WG [m] in W. Throws InputError on non-finite input.
  virtual void SetGoal(const Eigen::Vector3d& p_WG) = 0;

  /// Adds a depth frame. Throws InputError on a malformed frame or time going backwards.
  virtual void AddDepthFrame(const DepthFrame& frame) = 0;

  /// Adds an odometry sample. Throws InputError on NaN or time going backwards.
  virtual void AddOdometry(const Odometry& odometry) = 0;

  /// Period between rounds [ns]: the caller invokes Plan() at Reset time + k·period.
  virtual TimeNs period_ns() const = 0;

  /// Runs one planning round at time t_ns.
  virtual PlanDiagnostics Plan(TimeNs t_ns) = 0;

  /// The committed reference at time t_ns (any t; before the first plan: the start hover;
  /// past the end of the schedule: at rest at its end).
  virtual FlatState Reference(TimeNs t_ns) const = 0;
};

}  // namespace arcnav
