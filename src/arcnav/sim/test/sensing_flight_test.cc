// The sensor stage in flight (sim/simulator.h): the planner and the controller see the
// estimate, collisions are judged on the truth, frames are sensed and registered with the
// estimated pose, and all of it is seeded.

#include <cmath>
#include <cstring>
#include <vector>

#include <gtest/gtest.h>

#include "arcnav/common/check.h"
#include "arcnav/scene/depth_camera.h"
#include "arcnav/sim/flight.h"
#include "arcnav/sim/sensing.h"
#include "arcnav/sim/simulator.h"
#include "arcnav/sim/trial.h"

namespace arcnav {
namespace {

// Flies from its start along +x to x_end, rest to rest (a quintic over duration_s), then
// hovers; records what it is given.
class GoToPlanner final : public Planner {
 public:
  GoToPlanner(double x_end, double duration_s) : x_end_(x_end), duration_s_(duration_s) {}
  std::string name() const override { return "go_to"; }
  TimeNs period_ns() const override { return FromSeconds(1.0 / 12.0); }
  std::vector<DepthFrame> frames;
  std::vector<Odometry> odometry;

 private:
  void DoReset(const FlatState& start, TimeNs) override { start_ = start; }
  void DoSetGoal(const Eigen::Vector3d&) override {}
  void DoAddDepthFrame(const DepthFrame& frame) override { frames.push_back(frame); }
  void DoAddOdometry(const Odometry& o) override { odometry.push_back(o); }
  PlanDiagnostics DoPlan(TimeNs, RoundView*) override { return {}; }
  FlatState DoReference(TimeNs t_ns) const override {
    FlatState s = start_;
    const double tau = std::clamp(ToSeconds(t_ns) / duration_s_, 0.0, 1.0);
    const double L = x_end_ - start_.p_W.x(), T = duration_s_;
    const double tau2 = tau * tau, tau3 = tau2 * tau;
    s.p_W.x() = start_.p_W.x() + L * tau3 * (10 - 15 * tau + 6 * tau2);
    s.v_W.x() = L / T * 30 * tau2 * (1 - 2 * tau + tau2);
    s.a_W.x() = L / (T * T) * 60 * tau * (1 - 3 * tau + 2 * tau2);
    s.j_W.x() = L / (T * T * T) * 60 * (1 - 6 * tau + 6 * tau2);
    if (tau >= 1.0) s.j_W.x() = 0.0;
    return s;
  }
  double x_end_, duration_s_;
  FlatState start_;
};

// Ground, and a wall whose face is at x = wall_x.
Scene WallScene(double wall_x) {
  Scene scene;
  Box wall;
  wall.X_WO.translation() = Eigen::Vector3d(wall_x + 0.5, 0.0, 2.5);
  wall.half_extents_m = Eigen::Vector3d(0.5, 10.0, 2.5);
  scene.AddBox(wall);
  scene.Commit();
  return scene;
}

SimulatorSetup MakeSetup(const Scene* scene, const SensingOptions& sensing, std::uint64_t seed) {
  SimulatorSetup setup;
  setup.scene = scene;
  setup.start_W = Eigen::Vector3d(0, 0, 1.5);
  setup.goal_W = Eigen::Vector3d(30, 0, 1.5);  // beyond the wall: never reached
  setup.speed_mps = 2.0;
  setup.trial.timeout_base_s = 12.0;
  setup.trial.timeout_factor = 0.0;
  setup.sensing = sensing;
  setup.sensing_seed = seed;
  return setup;
}

// Odometry error from the scale error alone, large, so that its sign decides the flight.
SensingOptions ScaleOnly() {
  SensingOptions s;
  s.mode = SensingMode::kRealistic;
  s.depth.enabled = false;
  s.thin_structure.enabled = false;
  OdometryErrorOptions& o = s.odometry;
  o = OdometryErrorOptions{};
  o.scale_error_rms = 0.15;
  o.position_random_walk_m_per_sqrt_m = o.position_random_walk_m_per_sqrt_s = 0.0;
  o.yaw_random_walk_rad_per_sqrt_m = o.yaw_random_walk_rad_per_sqrt_s = 0.0;
  o.altitude_step_rate_hz = 0.0;
  o.jitter_position_m = o.jitter_yaw_rad = o.jitter_velocity_mps = 0.0;
  return s;
}

double ScaleErrorOf(const SensingOptions& s, std::uint64_t seed) {
  return OdometryErrorModel(s.odometry, seed, QuadrotorState{}).scale_error();
}

TEST(SensingFlight, TheEstimateFliesAndTheTruthCollides) {
  // The reference stops 0.6 m short of the wall's face (clearance 0.3 m beyond the radius). An
  // estimate that reads distances short (scale error < −0.06) puts the true vehicle into the
  // wall although the reference, and the estimate on it, never come near: judged on the truth,
  // a collision, from the odometry. One that reads them long stops the truth farther away.
  const Scene scene = WallScene(8.6);
  const SensingOptions sensing = ScaleOnly();
  std::uint64_t short_seed = 0, long_seed = 0;
  for (std::uint64_t seed = 1; seed < 200 && (!short_seed || !long_seed); ++seed) {
    const double s = ScaleErrorOf(sensing, seed);
    if (s < -0.12 && !short_seed) short_seed = seed;
    if (s > 0.12 && !long_seed) long_seed = seed;
  }
  ASSERT_TRUE(short_seed && long_seed);

  {
    GoToPlanner planner(8.0, 6.0);
    const TrialResult ideal = RunTrial(MakeSetup(&scene, SensingOptions{}, short_seed), &planner);
    EXPECT_EQ(ideal.metrics.outcome, TrialOutcome::kTimeout);
    EXPECT_EQ(ideal.odometry_error.max_m, 0.0);
    EXPECT_GT(ideal.metrics.min_clearance_m, 0.25);
  }
  {
    GoToPlanner planner(8.0, 6.0);
    const TrialResult r = RunTrial(MakeSetup(&scene, sensing, short_seed), &planner);
    EXPECT_EQ(r.metrics.outcome, TrialOutcome::kCollision);
    EXPECT_EQ(r.failure_mode, "collision_odometry_drift");
    EXPECT_GT(r.collision_odometry_error_m, 0.3);
    EXPECT_GT(r.odometry_error.max_m, 0.3);
    // The estimate was on the reference when the truth hit the wall.
    const TrialSample& last = r.trajectory.back();
    EXPECT_LT((last.p_est_W - last.p_ref_W).norm(), 0.05);
    EXPECT_GT(last.p_WB.x(), last.p_est_W.x() + 0.3);
  }
  {
    GoToPlanner planner(8.0, 6.0);
    const TrialResult r = RunTrial(MakeSetup(&scene, sensing, long_seed), &planner);
    EXPECT_EQ(r.metrics.outcome, TrialOutcome::kTimeout);
    EXPECT_GT(r.metrics.min_clearance_m, 0.6);
    EXPECT_GT(r.odometry_error.final_m, 0.5);
    EXPECT_NEAR(r.odometry_error.final_m,
                std::abs(ScaleErrorOf(sensing, long_seed)) * r.trajectory.back().p_WB.x(), 0.05);
  }
}

// The goal is reached where the vehicle's estimate says, as on hardware (the goal is given in
// the odometry's frame): an estimate that reads distances long stops the truth short of a goal
// 12 m away by more than the 1 m tolerance, and the trial is still a success, with the true
// distance in final_goal_distance_m.
TEST(SensingFlight, TheGoalIsReachedByTheEstimate) {
  const Scene scene = WallScene(100.0);
  const SensingOptions sensing = ScaleOnly();
  std::uint64_t long_seed = 0;
  for (std::uint64_t seed = 1; seed < 200 && !long_seed; ++seed) {
    if (ScaleErrorOf(sensing, seed) > 0.12) long_seed = seed;
  }
  ASSERT_TRUE(long_seed);
  for (const bool realistic : {false, true}) {
    SimulatorSetup setup = MakeSetup(&scene, realistic ? sensing : SensingOptions{}, long_seed);
    setup.goal_W = Eigen::Vector3d(12, 0, 1.5);
    GoToPlanner planner(12.0, 9.0);
    const TrialResult r = RunTrial(setup, &planner);
    EXPECT_EQ(r.metrics.outcome, TrialOutcome::kSuccess) << realistic;
    if (realistic) {
      EXPECT_GT(r.metrics.final_goal_distance_m, 1.0);  // the truth is short of it
      // The last recorded sample, up to a record period before the tick that ended the trial.
      EXPECT_LT((r.trajectory.back().p_est_W - setup.goal_W).norm(), 1.05);
    } else {
      EXPECT_LT(r.metrics.final_goal_distance_m, 1.0);
    }
  }
}

TEST(SensingFlight, PlannerGetsSensedFramesPosedWithTheDelayedEstimate) {
  // The simulator stepped by hand, as the trial runner and the ROS bridge do.
  const Scene scene = WallScene(12.0);
  SensingOptions sensing;
  sensing.mode = SensingMode::kRealistic;  // every part at its defaults
  const SimulatorSetup setup = MakeSetup(&scene, sensing, 42);
  Simulator sim(setup);
  GoToPlanner planner(6.0, 5.0);
  planner.Reset(FlatState::Hover(setup.start_W, 0.0), 0);
  const DepthCamera camera(setup.camera);
  const TimeNs latency = FromSeconds(sensing.odometry.latency_s);
  int frames = 0, differing = 0, posed_off_truth = 0, odometry = 0;
  std::vector<Odometry> seen;
  while (!sim.done() && sim.t_ns() < FromSeconds(6.0)) {
    const TimeNs t = sim.t_ns();
    if (sim.FrameDue()) {
      const QuadrotorState truth = sim.state();
      const Eigen::Isometry3d X_WB = Eigen::Translation3d(truth.p_WB) * truth.q_WB;
      const DepthFrame ideal = camera.Render(scene, X_WB, t);
      const QuadrotorState estimate = sim.EstimatedState();
      const DepthFrame f = sim.RenderFrame();
      ASSERT_NO_THROW(f.Validate());
      // Posed with the estimate, rendered from the truth, then sensed.
      const Eigen::Isometry3d X_WB_est = Eigen::Translation3d(estimate.p_WB) * estimate.q_WB;
      EXPECT_TRUE(f.X_WC.isApprox(X_WB_est * camera.X_BC(), 1e-12));
      posed_off_truth += (f.X_WC.translation() - ideal.X_WC.translation()).norm() > 1e-3;
      int different = 0;
      for (std::size_t i = 0; i < f.depth_m.size(); ++i) {
        different += std::abs(f.depth_m[i] - ideal.depth_m[i]) > 0.005f;
      }
      differing += different > static_cast<int>(f.depth_m.size() / 10);
      ++frames;
    }
    if (sim.ControlDue()) {
      const Odometry o = sim.CurrentOdometry();
      // latency_s old, on the control ticks' grid (the first one until then).
      EXPECT_EQ(o.stamp_ns, std::max<TimeNs>(0, t - latency)) << "t = " << ToSeconds(t);
      seen.push_back(o);
      ++odometry;
    }
    sim.Step(planner.Reference(t));
  }
  EXPECT_GT(frames, 150);
  EXPECT_GT(odometry, 550);
  EXPECT_GT(differing, frames / 2);  // the wall 6–12 m ahead: noisy, partly invalid
  EXPECT_GT(posed_off_truth, frames / 2);
  // The odometry is the estimate the trajectory recorded at its stamp.
  const SimulatorResult r = sim.Result();
  EXPECT_GT(r.odometry_error.mean_m, 0.0);
  EXPECT_GE(r.odometry_error.max_m, r.odometry_error.final_m);
  int matched = 0;
  for (const Odometry& o : seen) {
    for (const TrialSample& s : r.trajectory) {
      if (std::abs(s.t_s - ToSeconds(o.stamp_ns)) < 1e-9 && o.stamp_ns > 0) {
        EXPECT_LT((o.p_WB - s.p_est_W).norm(), 1e-12) << "t = " << s.t_s;
        EXPECT_GT((o.p_WB - s.p_WB).norm(), 0.0);
        ++matched;
      }
    }
  }
  EXPECT_GT(matched, 500);
}

TEST(SensingFlight, IdealSensingLeavesFramesAndOdometryExact) {
  // The simulator stepped by hand with sensing.mode ideal (the default), and with realistic
  // sensing whose parts are all switched off: every frame is byte for byte the camera's render
  // of the true pose, the odometry is the true state stamped now, the estimate is the truth.
  const Scene scene = WallScene(9.0);
  SensingOptions off;
  off.mode = SensingMode::kRealistic;
  off.depth.enabled = off.thin_structure.enabled = off.odometry.enabled = false;
  for (const SensingOptions& sensing : {SensingOptions{}, off}) {
    const SimulatorSetup setup = MakeSetup(&scene, sensing, 42);
    Simulator sim(setup);
    GoToPlanner planner(6.0, 5.0);
    planner.Reset(FlatState::Hover(setup.start_W, 0.0), 0);
    const DepthCamera camera(setup.camera);
    int frames = 0;
    while (!sim.done() && sim.t_ns() < FromSeconds(4.0)) {
      const TimeNs t = sim.t_ns();
      if (sim.FrameDue()) {
        const QuadrotorState truth = sim.state();
        const Eigen::Isometry3d X_WB = Eigen::Translation3d(truth.p_WB) * truth.q_WB;
        const DepthFrame rendered = camera.Render(scene, X_WB, t);
        const DepthFrame f = sim.RenderFrame();
        ASSERT_EQ(f.depth_m.size(), rendered.depth_m.size());
        ASSERT_EQ(0, std::memcmp(f.depth_m.data(), rendered.depth_m.data(),
                                 f.depth_m.size() * sizeof(float)))
            << "t = " << ToSeconds(t);
        ASSERT_TRUE(f.X_WC.isApprox(rendered.X_WC, 0.0));
        ++frames;
      }
      if (sim.ControlDue()) {
        const Odometry o = sim.CurrentOdometry(), truth = sim.TrueOdometry();
        ASSERT_EQ(o.stamp_ns, truth.stamp_ns);
        ASSERT_EQ(o.p_WB, truth.p_WB);
        ASSERT_EQ(o.v_WB, truth.v_WB);
        ASSERT_EQ(o.q_WB.coeffs(), truth.q_WB.coeffs());
      }
      sim.Step(planner.Reference(t));
    }
    EXPECT_GT(frames, 100);
    EXPECT_EQ(sim.Result().odometry_error.max_m, 0.0);
  }
}

TEST(SensingFlight, SeededByTheFlightsSeedPairAndRun) {
  // Through the flight request, as `arcnav fly --sensing realistic` flies: the same request
  // twice gives the same flight; another run or pair, another sensing stream.
  FlightRequest request;
  request.scene = "forest";
  request.density_per_m2 = 0.05;
  request.sensing = "realistic";
  request.config = YAML::Load(
      "scene: {forest: {goal_distance_m: 12.0, length_m: 20.0, width_m: 14.0, pair_spread_m: "
      "6.0, pair_count: 2}}");
  const auto fly = [&](int pair, int run) {
    FlightRequest r = request;
    r.pair = pair;
    r.run = run;
    return Fly(r).trial;
  };
  const TrialResult a = fly(0, 0), b = fly(0, 0);
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size());
  for (std::size_t i = 0; i < a.trajectory.size(); ++i) {
    ASSERT_EQ(a.trajectory[i].p_WB, b.trajectory[i].p_WB) << i;
    ASSERT_EQ(a.trajectory[i].p_est_W, b.trajectory[i].p_est_W) << i;
  }
  EXPECT_GT(a.odometry_error.max_m, 0.0);
  EXPECT_NE(SensingSeed(1, 0, 0), SensingSeed(1, 0, 1));
  EXPECT_NE(SensingSeed(1, 0, 0), SensingSeed(1, 1, 0));
  EXPECT_NE(SensingSeed(1, 0, 0), SensingSeed(2, 0, 0));
  const TrialResult other = fly(0, 1);
  EXPECT_NE(other.odometry_error.final_m, a.odometry_error.final_m);
  // Ideal: no error, the estimate is the truth.
  FlightRequest ideal = request;
  ideal.sensing = "ideal";
  const TrialResult i = Fly(ideal).trial;
  EXPECT_EQ(i.odometry_error.max_m, 0.0);
  for (const TrialSample& s : i.trajectory) ASSERT_EQ(s.p_est_W, s.p_WB);
}

TEST(SensingFlight, TheFlagAndTheConfigurationAreOneKey) {
  FlightRequest request;
  request.sensing = "realistic";
  request.config = YAML::Load("sensing: {mode: ideal}");
  try {
    ResolveFlight(request);
    ADD_FAILURE() << "a conflicting sensing.mode was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sensing.mode (ideal) conflicts with --sensing "
                                         "(realistic)"),
              std::string::npos)
        << e.what();
  }
  // Alone, the configuration's value is adopted (the flag not given).
  FlightRequest adopted;
  adopted.config = YAML::Load("sensing: {mode: realistic}");
  adopted = AdoptConfiguredValues(adopted, true, true, /*sensing_given=*/false);
  EXPECT_EQ(ResolveFlight(adopted).sensing.mode, SensingMode::kRealistic);
  // Bad values name the key; an ideal flight's document has no sensing section, a realistic
  // one's does (and another config_hash).
  request.config = YAML::Load("sensing: {depth: {subpixel_rms_px: -1}}");
  EXPECT_THROW(ResolveFlight(request), InputError);
  request.sensing = "noisy";
  request.config = YAML::Node();
  EXPECT_THROW(ResolveFlight(request), InputError);
  FlightRequest plain;
  const ResolvedFlight ideal = ResolveFlight(plain);
  EXPECT_FALSE(ideal.document["sensing"]);
  plain.sensing = "realistic";
  const ResolvedFlight real = ResolveFlight(plain);
  EXPECT_TRUE(real.document["sensing"]);
  EXPECT_NE(ideal.config_hash, real.config_hash);
  // Branches: only in forests; the flag writes scene.forest.branches.per_trunk.
  FlightRequest branches;
  branches.branches_per_trunk = 2.0;
  EXPECT_EQ(ResolveFlight(branches).scene.forest.branches.per_trunk, 2.0);
  EXPECT_TRUE(ResolveFlight(branches).document["scene"]["forest"]["branches"]);
  EXPECT_FALSE(ResolveFlight(FlightRequest{}).document["scene"]["forest"]["branches"]);
  branches.scene = "cave1";
  EXPECT_THROW(ResolveFlight(branches), InputError);
}

}  // namespace
}  // namespace arcnav
