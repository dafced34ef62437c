#include "arcnav/baselines/florence_motion.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "arcnav/common/check.h"

namespace arcnav {
namespace {

double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

FlatState RandomStart(std::mt19937_64& rng, double max_speed, double max_accel) {
  FlatState s;
  s.p_W = Eigen::Vector3d(Uniform(rng, -5, 5), Uniform(rng, -5, 5), 1.5);
  const double th = Uniform(rng, -M_PI, M_PI), v = Uniform(rng, 0.0, max_speed);
  s.v_W = Eigen::Vector3d(v * std::cos(th), v * std::sin(th), 0.0);
  const double tha = Uniform(rng, -M_PI, M_PI), a = Uniform(rng, 0.0, max_accel);
  s.a_W = Eigen::Vector3d(a * std::cos(tha), a * std::sin(tha), 0.0);
  s.yaw = std::atan2(s.v_W.y(), s.v_W.x());
  return s;
}

Eigen::Vector3d RandomCommand(std::mt19937_64& rng, double max_accel) {
  const double th = Uniform(rng, -M_PI, M_PI), a = Uniform(rng, 0.0, max_accel);
  return {a * std::cos(th), a * std::sin(th), 0.0};
}

void ExpectNear(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double tol, const char* what) {
  EXPECT_LT((a - b).norm(), tol) << what << ": " << a.transpose() << " vs " << b.transpose();
}

// p, v, a continuous at every piece boundary; v and a are the derivatives of p and v.
void CheckContinuity(const FlorenceMotion& m) {
  const double e = 1e-7;
  for (double t : m.PieceStarts_s()) {
    if (t <= 0.0) continue;
    const FlatState l = m.Evaluate(t - e), r = m.Evaluate(t + e);
    ExpectNear(l.p_W, r.p_W, 1e-5, "p");
    ExpectNear(l.v_W, r.v_W, 1e-5, "v");
    ExpectNear(l.a_W, r.a_W, 1e-4, "a");
  }
  const double h = 1e-4;
  for (double t = 0.013; t < m.duration_s() + 0.5; t += 0.071) {
    const FlatState l = m.Evaluate(t - h), c = m.Evaluate(t), r = m.Evaluate(t + h);
    ExpectNear((r.p_W - l.p_W) / (2 * h), c.v_W, 1e-5, "dp/dt");
    ExpectNear((r.v_W - l.v_W) / (2 * h), c.a_W, 1e-4, "dv/dt");
  }
}

TEST(FlorenceMotion, ContinuousAndJerkRampOverRandomStarts) {
  std::mt19937_64 rng(7);
  FlorenceMotionParams params;
  params.speed_limit_mps = 4.0;
  for (int trial = 0; trial < 300; ++trial) {
    const FlatState s = RandomStart(rng, 4.0, 6.0);
    const Eigen::Vector3d a_cmd = RandomCommand(rng, 8.0);
    const FlorenceMotion m = FlorenceMotion::Acceleration(s, a_cmd, params);
    const FlatState s0 = m.Evaluate(0.0);
    ExpectNear(s0.p_W, s.p_W, 1e-12, "start p");
    ExpectNear(s0.v_W, s.v_W, 1e-12, "start v");
    ExpectNear(s0.a_W, s.a_W, 1e-12, "start a");
    CheckContinuity(m);
    if (m.saturation_time_s() >= params.ramp_s) {
      // The jerk ramp: constant jerk (a_cmd − a0)/τ on (0, τ), then a = a_cmd until saturation.
      const Eigen::Vector3d j = (a_cmd - s.a_W) / params.ramp_s;
      for (double t : {0.01, 0.1, 0.19}) ExpectNear(m.Evaluate(t).j_W, j, 1e-9, "ramp jerk");
      ExpectNear(m.Evaluate(params.ramp_s).a_W, a_cmd, 1e-9, "a(τ)");
      const double t_hold = std::min(m.saturation_time_s(), 3.0);
      if (t_hold > params.ramp_s + 1e-3) {
        ExpectNear(m.Evaluate(0.5 * (params.ramp_s + t_hold)).a_W, a_cmd, 1e-9, "hold a");
      }
    }
  }
}

TEST(FlorenceMotion, SaturatesAtTheSpeedLimit) {
  std::mt19937_64 rng(11);
  FlorenceMotionParams params;
  for (double v_lim : {2.0, 3.0, 5.0}) {
    params.speed_limit_mps = v_lim;
    int saturated = 0;
    for (int trial = 0; trial < 200; ++trial) {
      const FlatState s = RandomStart(rng, 0.9 * v_lim, 2.0);
      const Eigen::Vector3d a_cmd = RandomCommand(rng, 8.0);
      const FlorenceMotion m = FlorenceMotion::Acceleration(s, a_cmd, params);
      double max_speed = 0.0;
      for (double t = 0.0; t < 6.0; t += 0.01)
        max_speed = std::max(max_speed, m.Evaluate(t).v_W.head<2>().norm());
      EXPECT_LE(max_speed, v_lim + 1e-6);
      if (std::isfinite(m.saturation_time_s())) {
        ++saturated;
        const double t_end = m.saturation_time_s() + params.ramp_s;
        for (double t : {t_end, t_end + 1.0, t_end + 10.0}) {
          const FlatState e = m.Evaluate(t);
          EXPECT_NEAR(e.v_W.head<2>().norm(), v_lim, 1e-6);
          EXPECT_LT(e.a_W.norm(), 1e-9);
          EXPECT_LT(e.j_W.norm(), 1e-9);
        }
      }
    }
    EXPECT_GT(saturated, 100);
  }
}

TEST(FlorenceMotion, ZeroCommandFromCruiseKeepsVelocity) {
  FlatState s;
  s.v_W = Eigen::Vector3d(3, 0, 0);
  const FlorenceMotion m = FlorenceMotion::Acceleration(s, Eigen::Vector3d::Zero(), {});
  for (double t : {0.0, 0.7, 1.5}) {
    ExpectNear(m.Evaluate(t).p_W, Eigen::Vector3d(3 * t, 0, 0), 1e-9, "p");
    EXPECT_NEAR(m.Evaluate(t).yaw, 0.0, 1e-12);
  }
  EXPECT_DOUBLE_EQ(m.duration_s(), 1.5);
}

TEST(FlorenceMotion, StopEndsAtRestWithinTheDeceleration) {
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 300; ++trial) {
    const FlatState s = RandomStart(rng, 6.0, 6.0);
    const double decel = Uniform(rng, 2.0, 17.0);
    const FlorenceMotion m = FlorenceMotion::Stop(s, decel, 0.2, 0.3);
    CheckContinuity(m);
    for (double t : {m.duration_s(), m.duration_s() + 0.5, m.duration_s() + 100.0}) {
      const FlatState e = m.Evaluate(t);
      EXPECT_LT(e.v_W.norm(), 1e-9);
      EXPECT_LT(e.a_W.norm(), 1e-9);
    }
    double peak = 0.0;
    for (double t = 0.0; t <= m.duration_s(); t += 0.005)
      peak = std::max(peak, m.Evaluate(t).a_W.norm());
    EXPECT_LE(peak, std::max(decel, s.a_W.norm()) + 1e-9);
    // Braking time from speed v at deceleration d is about v/d plus the two ramps.
    const double w = (s.v_W + 0.1 * s.a_W).norm();
    EXPECT_NEAR(m.duration_s(), std::max(w / decel, 0.2) + 0.2, 1e-9);
  }
}

TEST(FlorenceMotion, YawTracksTheHeading) {
  FlatState s;
  s.v_W = Eigen::Vector3d(0, 2, 0);
  s.yaw = 0.3;
  const FlorenceMotion m = FlorenceMotion::Acceleration(s, Eigen::Vector3d(2, 0, 0), {});
  const double h = 1e-5;
  for (double t : {0.05, 0.3, 1.0}) {
    const FlatState e = m.Evaluate(t);
    EXPECT_NEAR(e.yaw, std::atan2(e.v_W.y(), e.v_W.x()), 1e-12);
    EXPECT_NEAR(e.yaw_rate, (m.Evaluate(t + h).yaw - m.Evaluate(t - h).yaw) / (2 * h), 1e-5);
  }
  // Below yaw_min_speed_mps the start yaw holds.
  const FlorenceMotion hover =
      FlorenceMotion::Acceleration(FlatState::Hover({0, 0, 1}, 0.7), Eigen::Vector3d::Zero(), {});
  EXPECT_DOUBLE_EQ(hover.Evaluate(1.0).yaw, 0.7);
}

TEST(FlorenceMotion, RejectsBadInput) {
  FlatState s;
  s.v_W.x() = std::nan("");
  EXPECT_THROW(FlorenceMotion::Acceleration(s, Eigen::Vector3d::Zero(), {}), InputError);
  FlorenceMotionParams p;
  p.ramp_s = 0.0;
  EXPECT_THROW(FlorenceMotion::Acceleration(FlatState(), Eigen::Vector3d::Zero(), p), InputError);
  EXPECT_THROW(FlorenceMotion::Stop(FlatState(), -1.0, 0.2, 0.3), InputError);
}

}  // namespace
}  // namespace arcnav
