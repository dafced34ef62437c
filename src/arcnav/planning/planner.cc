#include "arcnav/planning/planner.h"

#include <chrono>

#include "arcnav/common/check.h"

namespace arcnav {

void OdometryMonitor::Check(const Odometry& odometry, const std::string& who) {
  ARCNAV_THROW_UNLESS(odometry.p_WB.allFinite() && odometry.v_WB.allFinite() &&
                          odometry.q_WB.coeffs().allFinite() && odometry.w_B.allFinite(),
                      who << ": odometry at t=" << odometry.stamp_ns << " ns is not finite");
  ARCNAV_THROW_UNLESS(!last_stamp_ns_ || odometry.stamp_ns >= *last_stamp_ns_,
                      who << ": odometry time went backwards (" << odometry.stamp_ns << " ns after "
                          << *last_stamp_ns_ << " ns)");
  last_stamp_ns_ = odometry.stamp_ns;
}

const char* ToString(PlanStatus status) {
  switch (status) {
    case PlanStatus::kCommitted:
      return "committed";
    case PlanStatus::kRecoveryTurn:
      return "recovery_turn";
    case PlanStatus::kNoFeasiblePlan:
      return "no_feasible_plan";
    case PlanStatus::kGoalReached:
      return "goal_reached";
    case PlanStatus::kEmergencyStop:
      return "emergency_stop";
    case PlanStatus::kWaitingForData:
      return "waiting_for_data";
  }
  return "unknown";
}

bool FoundNothingFeasible(PlanStatus status) {
  return status == PlanStatus::kNoFeasiblePlan || status == PlanStatus::kRecoveryTurn;
}

const char* ToString(CandidateVerdict verdict) {
  switch (verdict) {
    case CandidateVerdict::kFeasible:
      return "feasible";
    case CandidateVerdict::kCollision:
      return "collision";
    case CandidateVerdict::kUnknown:
      return "unknown";
    case CandidateVerdict::kLimits:
      return "limits";
    case CandidateVerdict::kNotChecked:
      return "not_checked";
  }
  return "?";
}

void Planner::Reset(const FlatState& start, TimeNs t_ns) {
  ARCNAV_THROW_UNLESS(start.AllFinite(), name() << ": the start state is not finite");
  odometry_.Reset();
  last_frame_ns_.reset();
  last_plan_ns_.reset();
  p_WG_.reset();
  round_ = RoundView();
  DoReset(start, t_ns);
}

void Planner::SetGoal(const Eigen::Vector3d& p_WG) {
  ARCNAV_THROW_UNLESS(p_WG.allFinite(), name() << ": the goal is not finite");
  p_WG_ = p_WG;
  DoSetGoal(p_WG);
}

void Planner::AddDepthFrame(const DepthFrame& frame) {
  try {
    frame.Validate();
  } catch (const InputError& e) {
    throw InputError(name() + ": depth frame rejected: " + e.what());
  }
  ARCNAV_THROW_UNLESS(!last_frame_ns_ || frame.stamp_ns >= *last_frame_ns_,
                      name() << ": depth frame at t=" << frame.stamp_ns
                             << " ns is older than the previous frame at t=" << *last_frame_ns_
                             << " ns (time went backwards)");
  last_frame_ns_ = frame.stamp_ns;
  DoAddDepthFrame(frame);
}

void Planner::AddOdometry(const Odometry& odometry) {
  odometry_.Check(odometry, name());
  DoAddOdometry(odometry);
}

PlanDiagnostics Planner::Plan(TimeNs t_ns) {
  ARCNAV_THROW_UNLESS(!last_plan_ns_ || t_ns >= *last_plan_ns_,
                      name() << ": planning round at t=" << t_ns
                             << " ns is before the previous round at t=" << *last_plan_ns_
                             << " ns (time went backwards)");
  last_plan_ns_ = t_ns;
  const auto wall_start = std::chrono::steady_clock::now();
  round_ = RoundView();
  round_.t_ns = t_ns;
  PlanDiagnostics d = DoPlan(t_ns, &round_);
  d.compute_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall_start)
          .count();
  round_.diagnostics = d;
  return d;
}

FlatState Planner::Reference(TimeNs t_ns) const { return DoReference(t_ns); }

}  // namespace arcnav
