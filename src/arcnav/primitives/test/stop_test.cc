#include "arcnav/primitives/stop.h"

#include <cmath>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/primitives/test/random_states.h"

namespace arcnav {
namespace {

using test::Uniform;

// Dense peaks of |a| and |j| (far finer than the primitive's own 64-interval check).
void DensePeaks(const ForwardArcPrimitive& p, double* peak_a, double* peak_j) {
  *peak_a = *peak_j = 0.0;
  constexpr int kN = 4000;
  for (int i = 0; i <= kN; ++i) {
    const FlatState s = p.Evaluate(p.duration_s() * i / kN);
    *peak_a = std::max(*peak_a, s.a_W.norm());
    *peak_j = std::max(*peak_j, s.j_W.norm());
  }
}

void ExpectAtRest(const FlatState& s, double tol) {
  EXPECT_LT(s.v_W.norm(), tol);
  EXPECT_LT(s.a_W.norm(), tol);
  EXPECT_LT(s.j_W.norm(), tol);
  EXPECT_LT(s.s_W.norm(), tol);
  EXPECT_LT(std::abs(s.yaw_rate), tol);
  EXPECT_LT(std::abs(s.yaw_acc), tol);
}

TEST(Stop, StraightFlightMatchesTheClosedForm) {
  const StopLimits limits;
  for (double v0 : {0.5, 1.0, 2.0, 3.0, 5.0, 8.0}) {
    FlatState start;
    start.yaw = 0.4;
    start.v_W = v0 * Eigen::Vector3d(std::cos(0.4), std::sin(0.4), 0);
    StopReport report;
    const ForwardArcPrimitive stop = MakeStopPrimitive(start, limits, &report);
    const double T = stop.duration_s();
    EXPECT_DOUBLE_EQ(T, StopDurationClosedForm(v0, limits));
    EXPECT_EQ(report.lengthenings, 0);
    EXPECT_TRUE(report.within_limits);
    double peak_a = 0, peak_j = 0;
    DensePeaks(stop, &peak_a, &peak_j);
    EXPECT_NEAR(peak_a, kStopDecelFactor * v0 / T, 1e-9 * v0);
    EXPECT_NEAR(peak_j, kStopJerkFactor * v0 / (T * T), 1e-4 * v0 / (T * T));
    EXPECT_LE(peak_a, limits.max_decel_mps2 * (1 + 1e-9));
    EXPECT_LE(peak_j, limits.max_jerk_mps3 * (1 + 1e-6));
    // v0 (1 - s(τ)) and stopping distance v0 T / 2.
    for (double tau : {0.1, 0.25, 0.5, 0.8}) {
      const double s = 35 * std::pow(tau, 4) - 84 * std::pow(tau, 5) + 70 * std::pow(tau, 6) -
                       20 * std::pow(tau, 7);
      EXPECT_NEAR(stop.Evaluate(tau * T).v_W.norm(), v0 * (1 - s), 1e-12);
    }
    EXPECT_NEAR((stop.Evaluate(T).p_W - start.p_W).norm(), v0 * T / 2, 1e-12);
    ExpectAtRest(stop.Evaluate(T), 1e-9);
  }
  // Hover: the minimum duration.
  EXPECT_DOUBLE_EQ(MakeStopPrimitive(FlatState{}, limits).duration_s(), limits.min_duration_s);
}

// The planner's case: a stop branching from a library primitive at t_p, from random flying
// states; plus arbitrary bounded states. Ends at rest, stays within the limits.
TEST(Stop, EndsAtRestWithinLimitsFromRandomStates) {
  std::mt19937_64 rng(21);
  const StopLimits limits;
  int lengthened = 0;
  int relaxed = 0;
  for (int trial = 0; trial < 400; ++trial) {
    FlatState branch;
    if (trial % 2 == 0) {
      FlatState start;
      start.yaw = Uniform(&rng, -3, 3);
      const double v = Uniform(&rng, 0.0, 5.0);
      start.v_W = v * Eigen::Vector3d(std::cos(start.yaw), std::sin(start.yaw), 0) +
                  test::UniformVector(&rng, 0.5);
      start.a_W = test::UniformVector(&rng, 1.0);
      // A library command: v_x·|ω| within the default lateral-acceleration limit (3 m/s²).
      const double vx = Uniform(&rng, 1.0, 5.0);
      const double w_max = std::min(1.5, 3.0 / vx);
      const ArcCommand u{vx, Uniform(&rng, -0.5, 0.5), Uniform(&rng, -w_max, w_max)};
      const ForwardArcPrimitive prim(start, u, 2.0);
      branch = prim.Evaluate(Uniform(&rng, 0.05, 2.0));
    } else {
      branch.p_W = test::UniformVector(&rng, 10);
      branch.v_W = test::UniformVector(&rng, 3.0);
      branch.a_W = test::UniformVector(&rng, 1.5);
      branch.j_W = test::UniformVector(&rng, 5.0);
      branch.s_W = test::UniformVector(&rng, 10.0);
      branch.yaw_rate = Uniform(&rng, -1.5, 1.5);
      branch.yaw_acc = Uniform(&rng, -3, 3);
    }
    StopReport report;
    const ForwardArcPrimitive stop = MakeStopPrimitive(branch, limits, &report);
    EXPECT_TRUE(report.within_limits)
        << trial << " T=" << report.duration_s << " closed=" << report.closed_form_duration_s
        << " a=" << report.peak_decel_mps2 << " j=" << report.peak_jerk_mps3
        << " a0=" << branch.a_W.norm() << " j0=" << branch.j_W.norm() << " s0=" << branch.s_W.norm()
        << " v0=" << branch.v_W.transpose();
    lengthened += report.lengthenings > 0;
    EXPECT_GE(report.duration_s, report.closed_form_duration_s);
    EXPECT_DOUBLE_EQ(report.duration_s, stop.duration_s());
    double peak_a = 0, peak_j = 0;
    DensePeaks(stop, &peak_a, &peak_j);
    // The limit is checked on a 64-interval grid: the dense peak is within 1 % of it.
    EXPECT_LE(peak_a, EffectiveLimit(limits.max_decel_mps2, branch.a_W.norm()) * 1.01) << trial;
    EXPECT_LE(peak_j, EffectiveLimit(limits.max_jerk_mps3, branch.j_W.norm()) * 1.01) << trial;
    relaxed += branch.a_W.norm() * kStopStartMargin > limits.max_decel_mps2 ||
               branch.j_W.norm() * kStopStartMargin > limits.max_jerk_mps3;
    const double T = stop.duration_s();
    ExpectAtRest(stop.Evaluate(T), 1e-9);
    // At rest forever after.
    ExpectAtRest(stop.Evaluate(T + 7.0), 1e-9);
    EXPECT_LT((stop.Evaluate(T + 7.0).p_W - stop.Evaluate(T).p_W).norm(), 1e-12);
  }
  // The numeric lengthening is exercised, not dead code.
  EXPECT_GT(lengthened, 10);
  EXPECT_LT(relaxed, 40);  // most starts are held to the limits themselves
  std::printf("lengthened %d, relaxed limits %d of 400\n", lengthened, relaxed);
}

TEST(Stop, StartBeyondTheLimitsIsReported) {
  FlatState start;
  start.v_W = {3, 0, 0};
  start.a_W = {-12, 0, 0};  // already braking harder than 5 m/s²
  StopReport report;
  const ForwardArcPrimitive stop = MakeStopPrimitive(start, StopLimits{}, &report);
  EXPECT_TRUE(stop.Evaluate(stop.duration_s()).v_W.norm() < 1e-9);
  EXPECT_GE(report.peak_decel_mps2, 12.0 - 1e-9);
}

TEST(Stop, BadLimitsNameTheKey) {
  using ::testing::HasSubstr;
  StopLimits limits;
  limits.max_decel_mps2 = -1;
  try {
    MakeStopPrimitive(FlatState{}, limits);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("stop.max_decel_mps2"));
  }
  limits = StopLimits{};
  limits.max_duration_s = 0.1;
  EXPECT_THROW(limits.Validate(), InputError);
  FlatState nan_state;
  nan_state.v_W.y() = NAN;
  EXPECT_THROW(MakeStopPrimitive(nan_state, StopLimits{}), InputError);
  try {
    LoadOptions<StopLimits>(ParseYaml("max_jerk_mps3: .nan", "t"), "stop");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("stop.max_jerk_mps3"));
  }
}

}  // namespace
}  // namespace arcnav
