// Goal guidance in closed loop (planning/guidance.h): the vehicle starts in a dead-end pocket
// whose closed end lies between it and the goal. The paper's straight-line cost keeps pulling
// it back into the pocket; the guidance map remembers the pocket's walls and leads around.
// (Since the recovery turn goes on at its rate, the straight-line cost gets out too, turning
// round at the end wall and wandering: 68 m against guidance's 51 m.)

#include <gtest/gtest.h>

#include "arcnav/planning/forward_arc_planner.h"
#include "arcnav/sim/trial.h"

namespace arcnav {
namespace {

void AddWall(Scene* scene, const Eigen::Vector3d& centre, const Eigen::Vector3d& half) {
  Box box;
  box.X_WO.translation() = centre;
  box.half_extents_m = half;
  scene->AddBox(box);
}

// A pocket open toward −x: its end wall at x = 8 (|y| <= 6), side walls at y = ±6 from
// x = −2 to 8; walls 4 m high on a ground plane. Start at the origin, goal at (20, 0).
Scene PocketScene() {
  Scene scene;
  scene.SetGroundPlane(true);
  AddWall(&scene, {8.25, 0, 2}, {0.25, 6.25, 2});
  AddWall(&scene, {3, 6.25, 2}, {5, 0.25, 2});
  AddWall(&scene, {3, -6.25, 2}, {5, 0.25, 2});
  scene.Commit();
  return scene;
}

TrialResult FlyPocket(bool guidance) {
  static const Scene scene = PocketScene();
  ForwardArcOptions options;
  options.guidance.enabled = guidance;
  ForwardArcPlanner planner(options);
  SimulatorSetup setup;
  setup.scene = &scene;
  setup.start_W = Eigen::Vector3d(0, 0, 1.5);
  setup.goal_W = Eigen::Vector3d(20, 0, 1.5);
  setup.speed_mps = options.library.speed_mps;
  setup.trial.record_rate_hz = 10.0;
  return RunTrial(setup, &planner);
}

TEST(GuidanceTrial, LeavesADeadEndPocketByAShorterWayThanTheStraightLineCost) {
  const TrialResult with = FlyPocket(true);
  EXPECT_EQ(with.metrics.outcome, TrialOutcome::kSuccess) << with.failure_mode;
  EXPECT_GT(with.metrics.min_clearance_m, 0.0);
  // It went around a side wall: at some point beyond |y| = 6.5.
  double max_abs_y = 0.0;
  for (const TrialSample& s : with.trajectory)
    max_abs_y = std::max(max_abs_y, std::abs(s.p_WB.y()));
  EXPECT_GT(max_abs_y, 6.5);

  const TrialResult without = FlyPocket(false);
  EXPECT_NE(without.metrics.outcome, TrialOutcome::kCollision);
  if (without.metrics.outcome == TrialOutcome::kSuccess) {
    EXPECT_GT(without.metrics.path_length_m, 1.2 * with.metrics.path_length_m);
  }
}

}  // namespace
}  // namespace arcnav
