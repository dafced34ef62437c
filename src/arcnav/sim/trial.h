#pragma once
// One trial: a planner in the same process flies the simulator (sim/simulator.h) from start
// to goal. Per physics tick: camera frame -> odometry -> planning round -> controller update
// -> physics step -> collision / goal checks. The planner's k-th round is at the first tick at
// or after k·period (its period_ns()).

#include <functional>
#include <string>

#include "arcnav/planning/planner.h"
#include "arcnav/sim/simulator.h"

namespace arcnav {

/// A simulated flight's result plus what the in-process planner cost.
struct TrialResult : SimulatorResult {
  double wall_time_s = 0.0;     ///< whole trial, wall clock
  double render_wall_s = 0.0;   ///< of which rendering
  double planner_wall_s = 0.0;  ///< of which planner (frames + rounds)
  int frames = 0;
};

/// Observers, all optional: called after each frame insertion and each planning round (the
/// round's view is planner.last_round(), the same for every planner).
struct TrialObservers {
  std::function<void(const DepthFrame&)> on_frame;
  std::function<void(const Planner&)> on_round;
  /// After on_round: the round with the simulator's truth and the planner's estimate of the
  /// vehicle (they differ under the odometry model), for checks against the true scene.
  std::function<void(const Planner&, const QuadrotorState& truth, const QuadrotorState& estimate)>
      on_round_truth;
};

/// Flies `planner` through `setup`. Throws InputError on a bad setup.
TrialResult RunTrial(const SimulatorSetup& setup, Planner* planner,
                     const TrialObservers& observers = {});

}  // namespace arcnav
