#include "arcnav/baselines/florence_planner.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>

#include <gtest/gtest.h>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {
namespace {

// Camera (optical) on a level body at p_WB with yaw: z_C along the body's x.
Eigen::Isometry3d CameraPose(const Eigen::Vector3d& p_WB, double yaw) {
  Eigen::Matrix3d R_BC;
  R_BC << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  X_WC.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R_BC;
  X_WC.translation() = p_WB;
  return X_WC;
}

CameraIntrinsics SmallCamera() {  // the D455's field of view at a quarter of the resolution
  CameraIntrinsics k;
  k.width_px = 106;
  k.height_px = 60;
  k.fx_px = k.fy_px = 212.5 / 4;
  k.cx_px = 53.0 - 0.5;
  k.cy_px = 30.0 - 0.5;
  return k;
}

// A frame from the reference pose; wall_m > 0: a wall perpendicular to the optical axis at that
// depth (every pixel returns wall_m), else nothing in range.
DepthFrame Frame(const FlatState& ref, TimeNs t_ns, double wall_m = 0.0) {
  DepthFrame f;
  f.intrinsics = SmallCamera();
  f.stamp_ns = t_ns;
  f.X_WC = CameraPose(ref.p_W, ref.yaw);
  f.depth_m.assign(static_cast<std::size_t>(f.intrinsics.width_px) * f.intrinsics.height_px,
                   static_cast<float>(wall_m));
  return f;
}

TEST(FlorenceProbability, InUnitIntervalAndMonotoneInDistance) {
  for (double sigma : {0.01, 0.05, 0.3, 2.0}) {
    double prev = 1.0;
    for (double d = 0.0; d < 20.0; d += 0.01) {
      const double p = FlorenceCollisionProbability(d, 0.45, sigma);
      EXPECT_GE(p, 0.0);
      EXPECT_LE(p, 1.0);
      EXPECT_LE(p, prev + 1e-15);
      prev = p;
    }
    EXPECT_NEAR(FlorenceCollisionProbability(0.45, 0.45, sigma), 0.5, 1e-12);
  }
  EXPECT_GT(FlorenceCollisionProbability(0.0, 0.45, 0.05), 0.999);
  EXPECT_LT(FlorenceCollisionProbability(2.0, 0.45, 0.05), 1e-12);
}

TEST(FlorenceProbability, CombinationRuleAgainstBruteForce) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  EXPECT_DOUBLE_EQ(CombineProbabilities({}), 0.0);
  for (int trial = 0; trial < 500; ++trial) {
    std::vector<double> p(1 + trial % 25);
    for (double& x : p) x = u(rng) < 0.3 ? 0.0 : u(rng) * u(rng);
    // P = probability that at least one independent event happens: 1 − P(none) by enumeration
    // of the complement's product, and it dominates every single p and their maximum.
    double none = 1.0;
    for (double x : p) none *= (1.0 - x);
    const double P = CombineProbabilities(p);
    EXPECT_NEAR(P, 1.0 - none, 1e-12);
    EXPECT_GE(P, *std::max_element(p.begin(), p.end()) - 1e-12);
    EXPECT_LE(P, std::min(1.0,
                          [&] {
                            double s = 0;
                            for (double x : p) s += x;
                            return s;
                          }()) +
                     1e-12);
    p.push_back(1.0);
    EXPECT_DOUBLE_EQ(CombineProbabilities(p), 1.0);
  }
}

TEST(FlorenceProbability, SampleProbabilityMonotoneTowardsAWall) {
  FlorenceOptions o;
  FlorencePlanner planner(o);
  const FlatState hover = FlatState::Hover({0, 0, 1.5}, 0.0);
  planner.Reset(hover, 0);
  planner.AddDepthFrame(Frame(hover, 0, 6.0));
  double prev = 0.0;
  for (double x = 0.5; x < 5.8; x += 0.05) {
    const double p = planner.SampleProbability({x, 0.2, 1.5});
    EXPECT_GE(p, prev - 1e-15) << x;
    EXPECT_LE(p, 1.0);
    prev = p;
  }
  EXPECT_LT(planner.SampleProbability({1.0, 0, 1.5}), 1e-9);
  EXPECT_GT(planner.SampleProbability({5.9, 0, 1.5}), 0.9);
  EXPECT_DOUBLE_EQ(planner.SampleProbability({7.0, 0, 1.5}), o.p_occluded);
  EXPECT_DOUBLE_EQ(planner.SampleProbability({-2.0, 0, 1.5}), o.p_fov);   // behind
  EXPECT_DOUBLE_EQ(planner.SampleProbability({1.0, 5.0, 1.5}), o.p_fov);  // outside the view
}

TEST(FlorenceProbability, PropagatedUncertaintyGrowsWithTheFrameAge) {
  // A wall seen only by an old frame: the same point gets a larger probability (wider
  // Gaussian) when answered by an older frame that is farther from the newest one.
  FlorenceOptions o;
  o.uncertainty.drift_per_m = 0.1;
  double p_new = 0.0, p_old = 0.0;
  for (int age : {0, 10}) {
    FlorencePlanner planner(o);
    planner.Reset(FlatState::Hover({0, 0, 1.5}, 0.0), 0);
    planner.AddDepthFrame(Frame(FlatState::Hover({0, 0, 1.5}, 0.0), 0, 3.0));
    for (int k = 1; k <= age; ++k) {  // newer frames looking sideways, 0.2 m apart
      planner.AddDepthFrame(Frame(FlatState::Hover({0, -0.2 * k, 1.5}, M_PI / 2), k * 33'000'000));
    }
    (age == 0 ? p_new : p_old) = planner.SampleProbability({2.3, 0.0, 1.5});
  }
  EXPECT_GT(p_old, p_new);
}

struct OpenFlight {
  double max_speed = 0.0, mean_cruise = 0.0;
  int emergency = 0, rounds = 0;
  double max_min_probability = 0.0;
  Eigen::Vector3d v_end = Eigen::Vector3d::Zero();
};

OpenFlight FlyOpenField(const FlorenceOptions& o, const Eigen::Vector3d& goal, double duration_s) {
  FlorencePlanner planner(o);
  planner.Reset(FlatState::Hover({0, 0, 1.5}, 0.0), 0);
  planner.SetGoal(goal);
  OpenFlight fl;
  double sum = 0.0;
  int n = 0;
  for (TimeNs t = 0; ToSeconds(t) < duration_s; t += planner.period_ns()) {
    const FlatState ref = planner.Reference(t);
    planner.AddDepthFrame(Frame(ref, t));
    const PlanDiagnostics d = planner.Plan(t);
    ++fl.rounds;
    fl.emergency += d.status == PlanStatus::kEmergencyStop;
    fl.max_min_probability =
        std::max(fl.max_min_probability, planner.florence_round().min_probability);
    const double v = ref.v_W.norm();
    fl.max_speed = std::max(fl.max_speed, v);
    if (ToSeconds(t) > 0.5 * duration_s) {
      sum += v;
      ++n;
    }
    fl.v_end = ref.v_W;
  }
  fl.mean_cruise = sum / std::max(n, 1);
  return fl;
}

TEST(FlorencePlanner, OpenFieldReachesTheDesiredSpeedWithoutEmergencyStops) {
  for (double v : {2.0, 3.0, 4.0, 5.0}) {
    FlorenceOptions o;
    o.speed_mps = v;
    const OpenFlight fl = FlyOpenField(o, {300, 0, 1.5}, 6.0);
    std::printf("v_des %.1f: cruise mean %.3f max %.3f m/s\n", v, fl.mean_cruise, fl.max_speed);
    EXPECT_NEAR(fl.mean_cruise, v, 0.1 * v);
    EXPECT_LE(fl.max_speed, 1.1 * v);
    EXPECT_EQ(fl.emergency, 0);
    EXPECT_LT(fl.max_min_probability, o.emergency_threshold);
  }
}

TEST(FlorencePlanner, HeadsTowardTheGoalOnEmptyFrames) {
  std::mt19937_64 rng(9);
  for (int trial = 0; trial < 4; ++trial) {
    const double th = std::uniform_real_distribution<double>(-0.6, 0.6)(rng);
    const Eigen::Vector3d goal(100 * std::cos(th), 100 * std::sin(th), 1.5);
    FlorenceOptions o;
    FlorencePlanner planner(o);
    planner.Reset(FlatState::Hover({0, 0, 1.5}, 0.0), 0);
    planner.SetGoal(goal);
    planner.AddDepthFrame(Frame(planner.Reference(0), 0));
    const PlanDiagnostics d = planner.Plan(0);
    ASSERT_EQ(d.status, PlanStatus::kCommitted);
    const Eigen::Vector3d g_hat = (goal - Eigen::Vector3d(0, 0, 1.5)).normalized();
    EXPECT_GT(planner.florence_round().motions[d.chosen_index].a_cmd_W.normalized().dot(g_hat),
              0.9);
    const OpenFlight fl = FlyOpenField(o, goal, 4.0);
    EXPECT_GT(fl.v_end.normalized().dot(g_hat), std::cos(5.0 * M_PI / 180.0));
  }
}

// Flies to speed in the open field, then shows a wall at wall_m ahead on every frame.
struct WallRound {
  PlanStatus status;
  double min_probability;
};
WallRound FlyIntoWall(double speed, double wall_m, std::unique_ptr<FlorencePlanner>* out,
                      TimeNs* t_out) {
  FlorenceOptions o;
  o.speed_mps = speed;
  *out = std::make_unique<FlorencePlanner>(o);
  FlorencePlanner* planner = out->get();
  planner->Reset(FlatState::Hover({0, 0, 1.5}, 0.0), 0);
  planner->SetGoal({300, 0, 1.5});
  TimeNs t = 0;
  for (; ToSeconds(t) < 3.0; t += planner->period_ns()) {
    planner->AddDepthFrame(Frame(planner->Reference(t), t));
    planner->Plan(t);
  }
  planner->AddDepthFrame(Frame(planner->Reference(t), t, wall_m));
  const PlanDiagnostics d = planner->Plan(t);
  *t_out = t;
  return {d.status, planner->florence_round().min_probability};
}

TEST(FlorencePlanner, EmergencyStopExactlyWhenEveryMotionIsLikelyToCollide) {
  int stops = 0, commits = 0;
  for (double wall = 0.6; wall < 9.0; wall += 0.4) {
    std::unique_ptr<FlorencePlanner> owner;
    TimeNs t = 0;
    const WallRound r = FlyIntoWall(3.0, wall, &owner, &t);
    const FlorencePlanner& planner = *owner;
    if (r.min_probability >= planner.options().emergency_threshold) {
      EXPECT_EQ(r.status, PlanStatus::kEmergencyStop) << wall;
      EXPECT_TRUE(planner.florence_round().emergency_triggered);
      ++stops;
    } else {
      EXPECT_EQ(r.status, PlanStatus::kCommitted) << wall;
      ++commits;
    }
  }
  EXPECT_GT(stops, 0);
  EXPECT_GT(commits, 0);
}

TEST(FlorencePlanner, EmergencyStopIsCommittedForItsDuration) {
  std::unique_ptr<FlorencePlanner> owner;
  TimeNs t = 0;
  const WallRound r = FlyIntoWall(3.0, 1.0, &owner, &t);
  FlorencePlanner& planner = *owner;
  ASSERT_EQ(r.status, PlanStatus::kEmergencyStop);
  EXPECT_EQ(planner.emergency_stop_count(), 1);
  const FlorenceOptions& o = planner.options();
  const double decel = o.gravity_mps2 * std::tan(o.emergency_tilt_rad);
  const FlorenceMotion& stop = planner.committed();
  // Braking from 3 m/s: at full deceleration, or faster than the ramps allow (w/τ, w ≈ 3 m/s).
  EXPECT_LE(stop.command_W().norm(), decel + 1e-9);
  EXPECT_GT(stop.command_W().norm(), 2.5 / o.jerk_ramp_s);
  const TimeNs end = t + FromSeconds(stop.duration_s());
  for (t += planner.period_ns(); t < end; t += planner.period_ns()) {
    planner.AddDepthFrame(Frame(planner.Reference(t), t));  // even an empty view: still held
    EXPECT_EQ(planner.Plan(t).status, PlanStatus::kEmergencyStop);
  }
  EXPECT_LT(planner.Reference(end).v_W.norm(), 1e-9);
  planner.AddDepthFrame(Frame(planner.Reference(t), t));
  EXPECT_EQ(planner.Plan(t).status, PlanStatus::kCommitted);
  EXPECT_EQ(planner.emergency_stop_count(), 1);
}

TEST(FlorencePlanner, LibraryHas66HorizontalMotions) {
  FlorenceOptions o;
  EXPECT_EQ(o.MotionCount(), 66);
  FlatState s = FlatState::Hover({0, 0, 1.5}, 0.0);
  s.v_W = Eigen::Vector3d(2, 1, 0);
  const auto c = FlorenceCommands(s, {50, 0, 1.5}, o);
  ASSERT_EQ(c.size(), 66u);
  const double a_max = o.MaxAccel(std::sqrt(5.0));
  EXPECT_NEAR(a_max, 3.0 + std::sqrt(5.0), 1e-12);
  for (const auto& a : c) {
    EXPECT_EQ(a.z(), 0.0);
    EXPECT_LE(a.norm(), a_max + 1e-12);
  }
  EXPECT_NEAR(c[2].norm(), a_max, 1e-12);
  EXPECT_NEAR(c[2 + 16 * 3].norm(), 0.15 * a_max, 1e-12);
  EXPECT_EQ(c[1].norm(), 0.0);
  EXPECT_DOUBLE_EQ(o.MaxAccel(100.0), o.accel_max_mps2);
}

TEST(FlorenceOptions, BadOptionsNameTheKey) {
  auto expect_key = [](const std::string& yaml, const std::string& key) {
    try {
      LoadOptions<FlorenceOptions>(ParseYaml(yaml, "test"), "florence");
      ADD_FAILURE() << "no error for " << yaml;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  expect_key("samples: 0", "florence.samples");
  expect_key("speed_mps: -1", "florence.speed_mps");
  expect_key("circle_radii: [1, -0.5]", "florence.circle_radii[1]");
  expect_key("emergency_threshold: 1.5", "florence.emergency_threshold");
  expect_key("uncertainty: {drift_per_m: -1}", "florence.uncertainty.drift_per_m");
  expect_key("history: {history_s: 0}", "florence.history.history_s");
  expect_key("bogus: 1", "bogus");
  expect_key("period_s: 2.0", "florence.period_s");
  const FlorenceOptions o = LoadOptions<FlorenceOptions>(YAML::Node(), "florence");
  EXPECT_EQ(o.MotionCount(), 66);
}

TEST(FlorenceOptions, ConfigFileHoldsTheDefaults) {
  const YAML::Node file = LoadYamlFile(ARCNAV_SOURCE_DIR "/config/florence.yaml");
  const FlorenceOptions o = LoadOptions<FlorenceOptions>(file["florence"], "florence");
  EXPECT_EQ(CanonicalYaml(SaveOptions(o)), CanonicalYaml(SaveOptions(FlorenceOptions())));
}

}  // namespace
}  // namespace arcnav
