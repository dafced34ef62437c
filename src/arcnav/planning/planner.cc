#include "arcnav/planning/planner.h"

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

}  // namespace arcnav
