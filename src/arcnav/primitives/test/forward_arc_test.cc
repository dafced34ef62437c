#include "arcnav/primitives/forward_arc.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "arcnav/common/check.h"
#include "arcnav/primitives/test/random_states.h"

namespace arcnav {
namespace {

using test::RandomCommand;
using test::RandomState;
using test::RelErr;
using test::Uniform;

constexpr int kTrials = 300;

// The arc's velocity derivatives at heading h (DESIGN §3), in W.
struct ArcDerivatives {
  Eigen::Vector3d v, a, j, s;
};
ArcDerivatives ArcAt(double h, const ArcCommand& u) {
  const double vx = u.v_x_mps, w = u.omega_radps, c = std::cos(h), s = std::sin(h);
  return {{vx * c, vx * s, u.v_z_mps},
          {-vx * w * s, vx * w * c, 0},
          {-vx * w * w * c, -vx * w * w * s, 0},
          {vx * w * w * w * s, -vx * w * w * w * c, 0}};
}

TEST(ForwardArc, MatchesBoundaryConditionsAtBothEnds) {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < kTrials; ++trial) {
    const FlatState start = RandomState(&rng);
    const ArcCommand u = RandomCommand(&rng);
    const double T = Uniform(&rng, 0.5, 4.0);
    const ForwardArcPrimitive prim(start, u, T);
    // t = 1e-12 goes through the polynomial (t <= 0 returns the start state verbatim).
    const FlatState s0 = prim.Evaluate(0.0);  // through the polynomial (t < 0 returns start)
    EXPECT_LT(RelErr(s0.p_W, start.p_W), 1e-9);
    EXPECT_LT(RelErr(s0.v_W, start.v_W), 1e-9);
    EXPECT_LT(RelErr(s0.a_W, start.a_W), 1e-9);
    EXPECT_LT(RelErr(s0.j_W, start.j_W), 1e-9);
    EXPECT_LT(RelErr(s0.s_W, start.s_W), 1e-9);
    EXPECT_LT(RelErr(s0.yaw, start.yaw), 1e-9);
    EXPECT_LT(RelErr(s0.yaw_rate, start.yaw_rate), 1e-9);
    EXPECT_LT(RelErr(s0.yaw_acc, start.yaw_acc), 1e-9);

    const FlatState sT = prim.Evaluate(T);
    const ArcDerivatives arc = ArcAt(start.yaw + u.omega_radps * T, u);
    EXPECT_LT(RelErr(sT.v_W, arc.v), 1e-9) << trial;
    EXPECT_LT(RelErr(sT.a_W, arc.a), 1e-9) << trial;
    EXPECT_LT(RelErr(sT.j_W, arc.j), 1e-9) << trial;
    EXPECT_LT(RelErr(sT.s_W, arc.s), 1e-9) << trial;
    EXPECT_DOUBLE_EQ(sT.yaw_rate, u.omega_radps);
    EXPECT_DOUBLE_EQ(sT.yaw_acc, 0.0);

    // The continuation past T joins the polynomial up to snap.
    const FlatState after = prim.Evaluate(T + 1e-12);
    EXPECT_LT(RelErr(after.p_W, sT.p_W), 1e-8);
    EXPECT_LT(RelErr(after.v_W, sT.v_W), 1e-8);
    EXPECT_LT(RelErr(after.a_W, sT.a_W), 1e-8);
    EXPECT_LT(RelErr(after.j_W, sT.j_W), 1e-8);
    EXPECT_LT(RelErr(after.s_W, sT.s_W), 1e-8);
    EXPECT_LT(RelErr(after.yaw, sT.yaw), 1e-8);

    // Before 0: the start state.
    const FlatState before = prim.Evaluate(-1.0);
    EXPECT_EQ(before.p_W, start.p_W);
    EXPECT_EQ(before.v_W, start.v_W);
  }
}

TEST(ForwardArc, YawRampReachesCommandedRateContinuously) {
  std::mt19937_64 rng(12);
  for (int trial = 0; trial < kTrials; ++trial) {
    const FlatState start = RandomState(&rng);
    const ArcCommand u = RandomCommand(&rng);
    const double T = Uniform(&rng, 0.1, 3.0);
    const double ramp = Uniform(&rng, 0.1, 0.6);
    const ForwardArcPrimitive prim(start, u, T, ramp);
    const double Tr = std::min(ramp, T);
    const FlatState left = prim.Evaluate(Tr * (1 - 1e-12));
    const FlatState right = prim.Evaluate(Tr * (1 + 1e-12));
    EXPECT_NEAR(left.yaw_rate, u.omega_radps, 1e-9);
    EXPECT_NEAR(left.yaw_acc, 0.0, 1e-8);
    EXPECT_NEAR(left.yaw, right.yaw, 1e-9);
    EXPECT_NEAR(right.yaw_rate, u.omega_radps, 1e-12);
    // Constant rate afterwards.
    const double t = Tr + Uniform(&rng, 0.0, 2.0);
    EXPECT_NEAR(prim.Evaluate(t).yaw, right.yaw + u.omega_radps * (t - Tr), 1e-9);
  }
}

// Every derivative agrees with a central difference of the one below, on the polynomial and
// on the continuation past T.
TEST(ForwardArc, DerivativesMatchFiniteDifferences) {
  std::mt19937_64 rng(13);
  constexpr double h = 1e-5;
  for (int trial = 0; trial < kTrials; ++trial) {
    const FlatState start = RandomState(&rng);
    const ArcCommand u = RandomCommand(&rng);
    const double T = Uniform(&rng, 0.5, 4.0);
    const ForwardArcPrimitive prim(start, u, T);
    for (double t : {Uniform(&rng, 2 * h, T - 2 * h), Uniform(&rng, T + 2 * h, T + 3.0)}) {
      const FlatState m = prim.Evaluate(t - h), c = prim.Evaluate(t), p = prim.Evaluate(t + h);
      const double tol = 2e-6;
      EXPECT_LT(RelErr((p.p_W - m.p_W) / (2 * h), c.v_W), tol) << trial << " t=" << t;
      EXPECT_LT(RelErr((p.v_W - m.v_W) / (2 * h), c.a_W), tol) << trial << " t=" << t;
      EXPECT_LT(RelErr((p.a_W - m.a_W) / (2 * h), c.j_W), tol) << trial << " t=" << t;
      EXPECT_LT(RelErr((p.j_W - m.j_W) / (2 * h), c.s_W), tol) << trial << " t=" << t;
      EXPECT_LT(RelErr((p.yaw - m.yaw) / (2 * h), c.yaw_rate), tol) << trial;
      if (std::abs(t - std::min(kDefaultYawRampS, T)) > 2 * h) {  // yaw acc has a kink there
        EXPECT_LT(RelErr((p.yaw_rate - m.yaw_rate) / (2 * h), c.yaw_acc), tol) << trial;
      }
    }
    EXPECT_LT(RelErr(prim.Position(T * 0.37), prim.Evaluate(T * 0.37).p_W), 1e-15);
  }
}

TEST(ForwardArc, VelocityAndYawAreEvaluatesToTheBit) {
  std::mt19937_64 rng(29);
  for (int trial = 0; trial < kTrials; ++trial) {
    const FlatState start = RandomState(&rng);
    const double T = Uniform(&rng, 0.5, 4.0);
    const ForwardArcPrimitive prim(start, RandomCommand(&rng), T);
    // Before the start, on the ramp, after it, at T and on the arc past T.
    for (double t : {-0.1, Uniform(&rng, 0.0, kDefaultYawRampS), Uniform(&rng, 0.0, T), T,
                     Uniform(&rng, T, T + 2.0), 0.0}) {
      Eigen::Vector3d v_W;
      double yaw;
      prim.VelocityAndYaw(t, &v_W, &yaw);
      const FlatState s = prim.Evaluate(t);
      EXPECT_EQ(v_W, s.v_W) << trial << " t=" << t;
      EXPECT_EQ(yaw, s.yaw) << trial << " t=" << t;
    }
  }
}

TEST(ForwardArc, StraightFlightStaysStraight) {
  FlatState start;
  start.p_W = {1, 2, 3};
  start.yaw = 0.7;
  start.v_W = 4.0 * Eigen::Vector3d(std::cos(0.7), std::sin(0.7), 0);
  const ForwardArcPrimitive prim(start, {4.0, 0.0, 0.0}, 2.0);
  for (double t = 0; t <= 5.0; t += 0.01) {
    const FlatState s = prim.Evaluate(t);
    EXPECT_LT((s.p_W - (start.p_W + t * start.v_W)).norm(), 1e-12);
    EXPECT_LT((s.v_W - start.v_W).norm(), 1e-12);
    EXPECT_LT(s.a_W.norm() + s.j_W.norm() + s.s_W.norm(), 1e-12);
  }
}

// From a start that already lies on the arc, the polynomial tracks the closed-form arc.
TEST(ForwardArc, TracksTheArcFromAConsistentStart) {
  std::mt19937_64 rng(14);
  for (int trial = 0; trial < kTrials; ++trial) {
    ArcCommand u = RandomCommand(&rng);
    u.omega_radps = Uniform(&rng, -0.8, 0.8);
    const double T = 2.0;
    FlatState start;
    start.p_W = test::UniformVector(&rng, 5.0);
    start.yaw = Uniform(&rng, -3.0, 3.0);
    const ArcDerivatives arc0 = ArcAt(start.yaw, u);
    start.v_W = arc0.v;
    start.a_W = arc0.a;
    start.j_W = arc0.j;
    start.s_W = arc0.s;
    start.yaw_rate = u.omega_radps;
    const ForwardArcPrimitive prim(start, u, T);
    const ArcEnd end = prim.ClosedFormArcEnd();
    // Hermite interpolation error of cos/sin over ωT <= 1.6 rad: far below a millimetre.
    EXPECT_LT((prim.Evaluate(T).p_W - end.p_W).norm(), 1e-4) << trial;
    EXPECT_NEAR(prim.Evaluate(T).yaw, end.yaw, 1e-12);
  }
}

TEST(ForwardArc, ClosedFormArcTurnsLeftForPositiveOmega) {
  // A quarter circle of radius 2 from the origin heading +x, turning left.
  const ArcEnd end = UnicycleArcEnd({0, 0, 0}, 0.0, {2.0, 0.5, 1.0}, std::numbers::pi / 2);
  EXPECT_NEAR(end.p_W.x(), 2.0, 1e-12);
  EXPECT_NEAR(end.p_W.y(), 2.0, 1e-12);
  EXPECT_NEAR(end.p_W.z(), 0.25 * std::numbers::pi, 1e-12);
  EXPECT_NEAR(end.yaw, std::numbers::pi / 2, 1e-15);
  // Heading +y, turning right a half circle of radius 1: ends at (2, 0).
  const ArcEnd right =
      UnicycleArcEnd({0, 0, 0}, std::numbers::pi / 2, {1.0, 0, -1.0}, std::numbers::pi);
  EXPECT_NEAR(right.p_W.x(), 2.0, 1e-12);
  EXPECT_NEAR(right.p_W.y(), 0.0, 1e-12);
}

TEST(ForwardArc, OmegaToZeroLimitIsContinuous) {
  std::mt19937_64 rng(15);
  for (int trial = 0; trial < kTrials; ++trial) {
    const FlatState start = RandomState(&rng);
    ArcCommand u = RandomCommand(&rng);
    const double T = Uniform(&rng, 0.5, 4.0);
    u.omega_radps = 0.0;
    const ForwardArcPrimitive zero(start, u, T);
    u.omega_radps = 1e-9;
    const ForwardArcPrimitive tiny(start, u, T);
    for (double t : {0.3 * T, T, T + 2.0}) {
      const FlatState a = zero.Evaluate(t), b = tiny.Evaluate(t);
      EXPECT_LT(RelErr(a.p_W, b.p_W), 1e-7);
      EXPECT_LT(RelErr(a.v_W, b.v_W), 1e-7);
      EXPECT_LT(RelErr(a.a_W, b.a_W), 1e-7);
      EXPECT_LT(RelErr(a.yaw, b.yaw), 1e-7);
      EXPECT_TRUE(a.AllFinite());
    }
  }
  // The series and the closed form agree across the switch at |ωT| = 1e-4, and the series
  // matches the closed form evaluated in long double well away from cancellation.
  for (double yaw : {0.0, 1.0, -2.5}) {
    for (double phi : {1e-4 * (1 - 1e-9), 1e-4 * (1 + 1e-9), -1e-4 * (1 - 1e-9)}) {
      const Eigen::Vector2d d = UnicycleDisplacement(yaw, 3.0, phi / 2.0, 2.0);
      const long double w = phi / 2.0L, v = 3.0L;
      const long double x = v / w * (std::sin(yaw + w * 2.0L) - std::sin((long double)yaw));
      const long double y = v / w * (std::cos((long double)yaw) - std::cos(yaw + w * 2.0L));
      EXPECT_NEAR(d.x(), static_cast<double>(x), 1e-9) << phi;
      EXPECT_NEAR(d.y(), static_cast<double>(y), 1e-9) << phi;
    }
    const Eigen::Vector2d straight = UnicycleDisplacement(yaw, 3.0, 0.0, 2.0);
    EXPECT_NEAR(straight.x(), 6.0 * std::cos(yaw), 1e-15);
    EXPECT_NEAR(straight.y(), 6.0 * std::sin(yaw), 1e-15);
  }
}

TEST(ForwardArc, BadInputThrows) {
  const FlatState start;
  EXPECT_THROW(ForwardArcPrimitive(start, {1, 0, 0}, -1.0), InputError);
  EXPECT_THROW(ForwardArcPrimitive(start, {1, 0, 0}, 0.0), InputError);
  EXPECT_THROW(ForwardArcPrimitive(start, {1, 0, 0}, NAN), InputError);
  EXPECT_THROW(ForwardArcPrimitive(start, {NAN, 0, 0}, 1.0), InputError);
  EXPECT_THROW(ForwardArcPrimitive(start, {1, 0, 0}, 1.0, -0.3), InputError);
  FlatState bad;
  bad.j_W.x() = INFINITY;
  EXPECT_THROW(ForwardArcPrimitive(bad, {1, 0, 0}, 1.0), InputError);
  try {
    ForwardArcPrimitive(start, {1, 0, 0}, -2.0);
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("duration_s"), std::string::npos);
  }
}

}  // namespace
}  // namespace arcnav
