#include "arcnav/sim/trial.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/sim/flight.h"
#include "arcnav/sim/metrics.h"

namespace arcnav {
namespace {

// Flies a fixed smooth reference: hover, then along +x with v(t) = v (1 − e^{−t/τ}).
class StraightLinePlanner final : public Planner {
 public:
  explicit StraightLinePlanner(double speed_mps) : speed_(speed_mps) {}
  std::string name() const override { return "straight"; }
  TimeNs period_ns() const override { return FromSeconds(1.0 / 12.0); }
  int frames_ = 0;
  int rounds_ = 0;
  /// The status every round reports (tests of the failure modes).
  PlanStatus status_ = PlanStatus::kCommitted;

 private:
  void DoReset(const FlatState& start, TimeNs t_ns) override {
    start_ = start;
    t0_ = ToSeconds(t_ns);
  }
  void DoSetGoal(const Eigen::Vector3d&) override {}
  void DoAddDepthFrame(const DepthFrame& frame) override {
    ASSERT_GE(frame.stamp_ns, last_frame_ns_);
    last_frame_ns_ = frame.stamp_ns;
    ++frames_;
  }
  PlanDiagnostics DoPlan(TimeNs, RoundView*) override {
    ++rounds_;
    PlanDiagnostics d;
    d.status = status_;
    return d;
  }
  FlatState DoReference(TimeNs t_ns) const override {
    const double t = ToSeconds(t_ns) - t0_;
    FlatState s = start_;
    if (t <= 0.0 || speed_ == 0.0) return s;
    const double e = std::exp(-t / kTau);
    s.p_W.x() += speed_ * (t - kTau * (1.0 - e));
    s.v_W.x() = speed_ * (1.0 - e);
    s.a_W.x() = speed_ / kTau * e;
    s.j_W.x() = -speed_ / (kTau * kTau) * e;
    s.s_W.x() = speed_ / (kTau * kTau * kTau) * e;
    return s;
  }

  static constexpr double kTau = 0.8;
  double speed_;
  FlatState start_;
  double t0_ = 0.0;
  TimeNs last_frame_ns_ = 0;
};

Scene WallScene(double wall_x) {
  Scene scene;
  scene.SetGroundPlane(true);
  Box wall;
  wall.X_WO.translation() = Eigen::Vector3d(wall_x + 0.5, 0.0, 2.5);
  wall.half_extents_m = Eigen::Vector3d(0.5, 10.0, 2.5);
  scene.AddBox(wall);
  scene.Commit();
  return scene;
}

SimulatorSetup MakeSetup(const Scene* scene, const Eigen::Vector3d& goal,
                         const TrialOptions& trial = {}) {
  SimulatorSetup setup;
  setup.trial = trial;
  setup.scene = scene;
  setup.start_W = Eigen::Vector3d(0, 0, 1.5);
  setup.goal_W = goal;
  setup.speed_mps = 2.0;
  return setup;
}

TEST(Trial, CollisionIsDetectedWhenTheSphereTouches) {
  const Scene scene = WallScene(6.0);
  StraightLinePlanner planner(2.0);
  const TrialResult r = RunTrial(MakeSetup(&scene, {20, 0, 1.5}), &planner);
  EXPECT_EQ(r.metrics.outcome, TrialOutcome::kCollision);
  // The reference itself ran into the wall while moving.
  EXPECT_EQ(r.failure_mode, "collision_while_committed");
  EXPECT_LT(r.collision_tracking_error_m, FailureRules().tracking_error_m);
  // The sphere (r = 0.3) touches the wall face x = 6 when the centre reaches x = 5.7; the
  // vehicle moves < 2.1 m/s · 1 ms per tick, so it stops within that of the contact point.
  const Eigen::Vector3d p_end = r.trajectory.back().p_WB;
  EXPECT_LT(r.metrics.min_clearance_m, 0.0);
  EXPECT_GT(r.metrics.min_clearance_m, -0.003);
  EXPECT_LT(p_end.x(), 5.7);
  EXPECT_NEAR(r.metrics.final_goal_distance_m, 20.0 - 5.7, 0.05);
  EXPECT_GT(planner.frames_, 0);
  // Camera at 30 Hz and planner at 12 Hz on the lock-step clock.
  EXPECT_NEAR(planner.frames_ / r.sim_time_s, 30.0, 30.0 / r.sim_time_s + 0.01);
  EXPECT_NEAR(planner.rounds_ / r.sim_time_s, 12.0, 12.0 / r.sim_time_s + 0.01);
}

// A collision says what was hit: a capsule (a branch) gives its diameter, a wall 0.
TEST(Trial, ACollisionWithABranchRecordsItsDiameter) {
  const Scene wall = WallScene(6.0);
  StraightLinePlanner wall_planner(2.0);
  EXPECT_EQ(RunTrial(MakeSetup(&wall, {20, 0, 1.5}), &wall_planner).collision_branch_diameter_m,
            0.0);
  Scene branch;
  branch.SetGroundPlane(true);
  Capsule rod;  // a 3 cm rod across the path at x = 4, flight altitude
  rod.a_W = Eigen::Vector3d(4.0, -2.0, 1.5);
  rod.b_W = Eigen::Vector3d(4.0, 2.0, 1.5);
  rod.radius_m = 0.015;
  branch.AddCapsule(rod);
  branch.Commit();
  StraightLinePlanner planner(2.0);
  const TrialResult r = RunTrial(MakeSetup(&branch, {20, 0, 1.5}), &planner);
  ASSERT_EQ(r.metrics.outcome, TrialOutcome::kCollision);
  EXPECT_DOUBLE_EQ(r.collision_branch_diameter_m, 0.03);
  EXPECT_LT(r.trajectory.back().p_WB.x(), 4.0 - 0.015 - 0.3 + 1e-3);
}

TEST(Trial, SuccessWithinToleranceAndTimeoutAtTheLimit) {
  Scene open;
  open.SetGroundPlane(true);
  open.Commit();
  {
    StraightLinePlanner planner(2.0);
    const TrialResult r = RunTrial(MakeSetup(&open, {10, 0.5, 1.5}), &planner);
    EXPECT_EQ(r.metrics.outcome, TrialOutcome::kSuccess);
    EXPECT_EQ(r.failure_mode, "");
    EXPECT_LT(r.metrics.final_goal_distance_m, 1.0);
    EXPECT_GT(r.metrics.final_goal_distance_m, 0.99);
    EXPECT_NEAR(r.metrics.path_length_m, 10.0 - std::sqrt(1.0 - 0.25), 0.05);
    EXPECT_GT(r.metrics.control_effort, 0.0);
    // Where the time went: the parts sum to the flight time; v(t) = 2 (1 − e^{−t/0.8}) reaches
    // 80 % of 2 m/s at 0.8 ln 5 = 1.29 s (plus the controller's lag); the goal approach starts
    // 4 m (2 m/s × 2 s) before the goal; nothing rests, turns or crawls in between.
    const TimeBreakdown& b = r.metrics.time;
    EXPECT_NEAR(b.total_s(), r.metrics.flight_time_s, 1e-9);
    EXPECT_NEAR(b.take_off_s + b.at_rest_s, 1.29, 0.2);
    EXPECT_GT(b.goal_approach_s, 1.5);
    EXPECT_GT(b.cruise_s, 1.0);
    EXPECT_EQ(b.turning_in_place_s, 0.0);
    EXPECT_EQ(b.narrow_pass_s, 0.0);
  }
  {
    StraightLinePlanner planner(0.0);  // hovers forever
    TrialOptions options;
    options.timeout_base_s = 2.0;
    options.timeout_factor = 1.0;
    const TrialResult r = RunTrial(MakeSetup(&open, {10, 0, 1.5}, options), &planner);
    EXPECT_EQ(r.metrics.outcome, TrialOutcome::kTimeout);
    EXPECT_EQ(r.failure_mode, "no_progress");  // plans, but the goal came no nearer
    EXPECT_NEAR(r.sim_time_s, 2.0 + 10.0 / 2.0, 1e-9);
    EXPECT_NEAR(r.metrics.path_length_m, 0.0, 1e-6);
    EXPECT_EQ(r.metrics.control_effort, 0.0);
    EXPECT_NEAR(r.metrics.time.at_rest_s, r.metrics.flight_time_s, 1e-9);  // hovered throughout
  }
}

TEST(Trial, RejectsBadSetups) {
  Scene scene;
  StraightLinePlanner planner(1.0);
  EXPECT_THROW(RunTrial(MakeSetup(&scene, {1, 0, 1}), &planner), InputError);
  scene.Commit();
  SimulatorSetup setup = MakeSetup(&scene, {std::nan(""), 0, 1});
  EXPECT_THROW(RunTrial(setup, &planner), InputError);
  TrialOptions bad;
  bad.goal_tolerance_m = -1;
  EXPECT_THROW(RunTrial(MakeSetup(&scene, {1, 0, 1}, bad), &planner), InputError);
  setup = MakeSetup(&scene, {1, 0, 1});
  setup.vehicle.radius_m = 0.0;
  EXPECT_THROW(RunTrial(setup, &planner), InputError);
}

// The stuck rule: a flight whose rounds find nothing feasible times out as stuck, not as
// no_progress, and a turn in place counts as finding nothing.
TEST(Trial, TimeoutModesFollowTheNamedRules) {
  Scene open;
  open.SetGroundPlane(true);
  open.Commit();
  TrialOptions options;
  options.timeout_base_s = 12.0;
  options.timeout_factor = 0.0;
  for (PlanStatus status : {PlanStatus::kNoFeasiblePlan, PlanStatus::kRecoveryTurn}) {
    StraightLinePlanner planner(0.0);
    planner.status_ = status;
    const TrialResult r = RunTrial(MakeSetup(&open, {10, 0, 1.5}, options), &planner);
    EXPECT_EQ(r.failure_mode, "stuck_no_feasible") << ToString(status);
    EXPECT_EQ(r.metrics.rounds_no_feasible, r.metrics.rounds);
  }
  // Still closing in on a far goal at the time limit: too slow.
  StraightLinePlanner slow(2.0);
  const TrialResult r = RunTrial(MakeSetup(&open, {200, 0, 1.5}, options), &slow);
  EXPECT_EQ(r.failure_mode, "too_slow");
}

TEST(FailureClassifier, CollisionModes) {
  const FailureClassifier c;
  const FailureRules& k = c.rules();
  EXPECT_EQ(c.Collision(0.1, k.tracking_error_m + 0.01, 2.0), "collision_tracking");
  EXPECT_EQ(c.Collision(0.1, k.tracking_error_m - 0.01, 2.0), "collision_while_committed");
  EXPECT_EQ(c.Collision(-0.1, 0.2, k.rest_speed_mps / 2), "collision_at_rest");
  EXPECT_EQ(c.Collision(-0.1, 0.2, 1.0), "collision_while_committed");
}

// The simulator driven tick by tick from outside (as the ROS bridge does) flies the same
// flight as the trial runner with the same planner: one simulator for both.
TEST(Simulator, DrivenFromOutsideFliesTheTrialRunnersFlight) {
  const Scene scene = WallScene(6.0);
  const SimulatorSetup setup = MakeSetup(&scene, {20, 0, 1.5});
  StraightLinePlanner a(2.0);
  const TrialResult by_runner = RunTrial(setup, &a);

  StraightLinePlanner b(2.0);
  b.Reset(FlatState::Hover(setup.start_W, setup.start_yaw_rad), 0);
  Simulator sim(setup);
  int frames = 0;
  TimeNs last_frame = -1;
  FlatState reference;
  while (!sim.done()) {
    if (sim.FrameDue()) {
      const DepthFrame f = sim.RenderFrame();
      EXPECT_GT(f.stamp_ns, last_frame);
      last_frame = f.stamp_ns;
      ++frames;
    }
    if (sim.ControlDue()) reference = b.Reference(sim.t_ns());
    sim.Step(reference);
  }
  const SimulatorResult by_hand = sim.Result();
  EXPECT_EQ(frames, a.frames_);
  ASSERT_EQ(by_hand.trajectory.size(), by_runner.trajectory.size());
  for (std::size_t i = 0; i < by_hand.trajectory.size(); ++i) {
    ASSERT_EQ(by_hand.trajectory[i].p_WB, by_runner.trajectory[i].p_WB) << i;
  }
  EXPECT_EQ(by_hand.metrics.outcome, TrialOutcome::kCollision);
  EXPECT_EQ(by_hand.failure_mode, by_runner.failure_mode);
  // A non-finite reference at a control tick is refused.
  Simulator again(setup);
  FlatState nan = FlatState::Hover(setup.start_W, 0.0);
  nan.p_W.x() = std::nan("");
  EXPECT_THROW(again.Step(nan), InputError);
}

TEST(Metrics, PercentileIsNearestRank) {
  EXPECT_EQ(Percentile({}, 0.5), 0.0);
  EXPECT_EQ(Percentile({3, 1, 2}, 0.5), 2.0);
  EXPECT_EQ(Percentile({1, 2, 3, 4}, 0.99), 4.0);
  EXPECT_EQ(Percentile({5}, 0.0), 5.0);
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A short forest flight: the layout shrunk so the test stays quick.
FlightRequest ShortForest(std::uint64_t seed) {
  FlightRequest request;
  request.scene = "forest";
  request.density_per_m2 = 0.075;
  request.seed = seed;
  request.pair = 3;
  request.config = ParseYaml(
      "scene: {forest: {goal_distance_m: 20, length_m: 30, width_m: 30, pair_spread_m: 20}}",
      "test");
  return request;
}

TEST(Flight, SameSeedGivesByteIdenticalResults) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(ARCNAV_TEST_TMPDIR);
  fs::create_directories(dir);
  std::string json[2], csv[2];
  for (int k = 0; k < 2; ++k) {
    const FlightRequest request = ShortForest(7);
    const FlightOutput out = Fly(request);
    nlohmann::json j = ResultJson(request, out);
    for (const auto& key : WallClockKeys()) {
      ASSERT_TRUE(j.contains(key)) << key;
      j.erase(key);
    }
    json[k] = j.dump(2);
    const std::string path = (dir / ("traj" + std::to_string(k) + ".csv")).string();
    WriteTrajectoryCsv(path, out.trial);
    csv[k] = Slurp(path);
  }
  EXPECT_EQ(json[0], json[1]);
  EXPECT_EQ(csv[0], csv[1]);
  EXPECT_GT(csv[0].size(), 1000u);
}

TEST(Flight, ConfigurationErrorsNameTheKey) {
  FlightRequest request = ShortForest(1);
  request.config = ParseYaml("trial: {vehicle_radius: 0.3}", "t");
  EXPECT_THROW(
      {
        try {
          ResolveFlight(request);
        } catch (const InputError& e) {
          EXPECT_NE(std::string(e.what()).find("trial.vehicle_radius: unknown key"),
                    std::string::npos)
              << e.what();
          throw;
        }
      },
      InputError);
  request.config = ParseYaml("planner: {}", "t");
  EXPECT_THROW(ResolveFlight(request), InputError);
  request.config = ParseYaml("forward_arc: {collision_radius_m: .nan}", "t");
  EXPECT_THROW(ResolveFlight(request), InputError);
  request.config = YAML::Node();
  request.planner = "nonexistent";
  EXPECT_THROW(ResolveFlight(request), InputError);
  request.planner = "forward_arc";
  request.pair = 99;
  EXPECT_THROW(Fly(request), InputError);
}

std::string ResolveError(const FlightRequest& request) {
  try {
    ResolveFlight(request);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Flight, MessagesNameTheKeyTheUserWrote) {
  using ::testing::HasSubstr;
  FlightRequest request = ShortForest(1);
  request.config = ParseYaml("camera: {rate_hz: 0}", "t");
  EXPECT_THAT(ResolveError(request), HasSubstr("camera.rate_hz"));
  request.config = ParseYaml("vehicle: {controller: {outer_rate_hz: 300}}", "t");
  EXPECT_THAT(ResolveError(request), HasSubstr("vehicle.controller.outer_rate_hz"));
  request.config = ParseYaml("forward_arc: 5", "t");
  EXPECT_THAT(ResolveError(request), HasSubstr("forward_arc: expected a map of key: value"));
  request.config = ParseYaml("forward_arc: {library: 5}", "t");
  EXPECT_THAT(ResolveError(request),
              HasSubstr("forward_arc.library: expected a map of key: value, got '5'"));
  request.config = ParseYaml("vehicle: {radius_m: 0.7}", "t");
  EXPECT_THAT(ResolveError(request), HasSubstr("forward_arc.collision_radius_m (0.6)"));
  EXPECT_THAT(ResolveError(request), HasSubstr("vehicle.radius_m (0.7)"));
}

// One quantity, one source: a flag and a key that say different things are an error naming
// both; the key alone (the flag left at its default) is taken.
TEST(Flight, AFlagAndAKeyForTheSameQuantityMustAgree) {
  using ::testing::HasSubstr;
  FlightRequest request = ShortForest(1);
  request.speed_mps = 3.0;
  request.config = ParseYaml("forward_arc: {library: {speed_mps: 5}}", "t");
  EXPECT_THAT(ResolveError(request),
              HasSubstr("forward_arc.library.speed_mps (5) conflicts with --speed (3)"));
  const FlightRequest adopted = AdoptConfiguredValues(request, false, false);
  EXPECT_DOUBLE_EQ(adopted.speed_mps, 5.0);
  EXPECT_EQ(ResolveError(adopted), "");
  EXPECT_DOUBLE_EQ(ResolveFlight(adopted).planner_options["library"]["speed_mps"].as<double>(),
                   5.0);
  // Given explicitly, the flag is not overridden: the conflict stands.
  EXPECT_NE(ResolveError(AdoptConfiguredValues(request, true, false)), "");

  request.config = ParseYaml(
      "scene: {forest: {density_per_m2: 0.1, goal_distance_m: 20, length_m: 30, width_m: 30, "
      "pair_spread_m: 20}}",
      "t");
  EXPECT_THAT(ResolveError(request),
              HasSubstr("scene.forest.density_per_m2 (0.1) conflicts with --density (0.075)"));
  EXPECT_DOUBLE_EQ(AdoptConfiguredValues(request, true, false).density_per_m2, 0.1);

  request = ShortForest(1);
  request.planner = "rappids";
  request.seed = 3;
  request.config = ParseYaml("rappids: {seed: 4}", "t");
  EXPECT_THAT(ResolveError(request), HasSubstr("rappids.seed (4) conflicts with --seed (3)"));
  request.sources.seed = "the campaign's seeds";
  EXPECT_THAT(ResolveError(request), HasSubstr("conflicts with the campaign's seeds (3)"));
}

}  // namespace
}  // namespace arcnav
