#include "arcnav/planning/planner.h"

namespace arcnav {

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
