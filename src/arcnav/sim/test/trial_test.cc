#include "arcnav/sim/trial.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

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
  void Reset(const FlatState& start, TimeNs t_ns) override {
    start_ = start;
    t0_ = ToSeconds(t_ns);
  }
  void SetGoal(const Eigen::Vector3d&) override {}
  void AddDepthFrame(const DepthFrame& frame) override {
    ASSERT_GE(frame.stamp_ns, last_frame_ns_);
    last_frame_ns_ = frame.stamp_ns;
    ++frames_;
  }
  void AddOdometry(const Odometry&) override {}
  TimeNs period_ns() const override { return FromSeconds(1.0 / 12.0); }
  PlanDiagnostics Plan(TimeNs) override {
    ++rounds_;
    PlanDiagnostics d;
    d.status = PlanStatus::kCommitted;
    return d;
  }
  FlatState Reference(TimeNs t_ns) const override {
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
  int frames_ = 0;
  int rounds_ = 0;

 private:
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

TrialSetup MakeSetup(const Scene* scene, const Eigen::Vector3d& goal) {
  TrialSetup setup;
  setup.scene = scene;
  setup.start_W = Eigen::Vector3d(0, 0, 1.5);
  setup.goal_W = goal;
  setup.speed_mps = 2.0;
  return setup;
}

TEST(Trial, CollisionIsDetectedWhenTheSphereTouches) {
  const Scene scene = WallScene(6.0);
  StraightLinePlanner planner(2.0);
  TrialOptions options;
  const TrialResult r = RunTrial(MakeSetup(&scene, {20, 0, 1.5}), &planner, options);
  EXPECT_EQ(r.metrics.outcome, TrialOutcome::kCollision);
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

TEST(Trial, SuccessWithinToleranceAndTimeoutAtTheLimit) {
  Scene open;
  open.SetGroundPlane(true);
  open.Commit();
  {
    StraightLinePlanner planner(2.0);
    const TrialResult r = RunTrial(MakeSetup(&open, {10, 0.5, 1.5}), &planner, TrialOptions());
    EXPECT_EQ(r.metrics.outcome, TrialOutcome::kSuccess);
    EXPECT_LT(r.metrics.final_goal_distance_m, 1.0);
    EXPECT_GT(r.metrics.final_goal_distance_m, 0.99);
    EXPECT_NEAR(r.metrics.path_length_m, 10.0 - std::sqrt(1.0 - 0.25), 0.05);
    EXPECT_GT(r.metrics.control_effort, 0.0);
  }
  {
    StraightLinePlanner planner(0.0);  // hovers forever
    TrialOptions options;
    options.timeout_base_s = 2.0;
    options.timeout_factor = 1.0;
    const TrialResult r = RunTrial(MakeSetup(&open, {10, 0, 1.5}), &planner, options);
    EXPECT_EQ(r.metrics.outcome, TrialOutcome::kTimeout);
    EXPECT_NEAR(r.sim_time_s, 2.0 + 10.0 / 2.0, 1e-9);
    EXPECT_NEAR(r.metrics.path_length_m, 0.0, 1e-6);
    EXPECT_EQ(r.metrics.control_effort, 0.0);
  }
}

TEST(Trial, RejectsBadSetups) {
  Scene scene;
  StraightLinePlanner planner(1.0);
  EXPECT_THROW(RunTrial(MakeSetup(&scene, {1, 0, 1}), &planner, TrialOptions()), InputError);
  scene.Commit();
  TrialSetup setup = MakeSetup(&scene, {std::nan(""), 0, 1});
  EXPECT_THROW(RunTrial(setup, &planner, TrialOptions()), InputError);
  TrialOptions bad;
  bad.goal_tolerance_m = -1;
  EXPECT_THROW(RunTrial(MakeSetup(&scene, {1, 0, 1}), &planner, bad), InputError);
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

}  // namespace
}  // namespace arcnav
