#include "arcnav/baselines/mueller_feasibility.h"

#include <algorithm>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "arcnav/common/check.h"

namespace arcnav {
namespace {

double U(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
}
Eigen::Vector3d RandomVec(std::mt19937_64& rng, double s) {
  return Eigen::Vector3d(U(rng, -s, s), U(rng, -s, s), U(rng, -s, s));
}

struct Sampled {
  double thrust_min = 1e300, thrust_max = 0.0, rate_max = 0.0;
};
Sampled DenseSample(const MuellerTrajectory& tr, int n = 4000) {
  Sampled s;
  for (int i = 0; i <= n; ++i) {
    const double t = tr.duration_s() * i / n;
    const double f = ThrustAt(tr, t);
    s.thrust_min = std::min(s.thrust_min, f);
    s.thrust_max = std::max(s.thrust_max, f);
    s.rate_max = std::max(s.rate_max, BodyRateAt(tr, t));
  }
  return s;
}

// The test is sound: it never accepts a trajectory whose sampled thrust or body rate violates
// a limit, and every "infeasible" verdict is backed by a sampled violation.
TEST(MuellerFeasibility, NeverAcceptsAViolation) {
  std::mt19937_64 rng(21);
  MuellerInputLimits limits;
  limits.thrust_min_mps2 = 5.0;  // a non-zero floor exercises both thrust bounds
  limits.thrust_max_mps2 = 30.0;
  limits.body_rate_max_radps = 6.0;
  int counts[4] = {0, 0, 0, 0};
  for (int trial = 0; trial < 3000; ++trial) {
    FlatState start;
    start.v_W = RandomVec(rng, 4.0);
    start.a_W = RandomVec(rng, 3.0);
    const MuellerTrajectory tr =
        MuellerTrajectory::ToRest(start, RandomVec(rng, 6.0), U(rng, 0.5, 3.0), {});
    const InputFeasibility f = CheckInputFeasibility(tr, limits);
    ++counts[static_cast<int>(f)];
    const Sampled s = DenseSample(tr);
    if (f == InputFeasibility::kFeasible) {
      EXPECT_GE(s.thrust_min, limits.thrust_min_mps2) << trial;
      EXPECT_LE(s.thrust_max, limits.thrust_max_mps2) << trial;
      EXPECT_LE(s.rate_max, limits.body_rate_max_radps) << trial;
    } else if (f == InputFeasibility::kInfeasibleThrust) {
      EXPECT_TRUE(s.thrust_min < limits.thrust_min_mps2 + 1e-6 ||
                  s.thrust_max > limits.thrust_max_mps2 - 1e-6)
          << trial;
    } else if (f == InputFeasibility::kInfeasibleRates) {
      EXPECT_GT(s.rate_max, limits.body_rate_max_radps - 1e-6) << trial;
    }
  }
  std::printf("feasible %d, indeterminate %d, infeasible thrust %d, infeasible rates %d\n",
              counts[0], counts[1], counts[2], counts[3]);
  // Not vacuous: all outcomes occur.
  EXPECT_GT(counts[0], 300);
  EXPECT_GT(counts[2], 100);
  EXPECT_GT(counts[3], 100);
}

TEST(MuellerFeasibility, DefaultLimitsAcceptGentleMotion) {
  FlatState start;
  const MuellerTrajectory tr = MuellerTrajectory::ToRest(start, Eigen::Vector3d(3, 0, 0), 2.5, {});
  EXPECT_EQ(CheckInputFeasibility(tr, MuellerInputLimits{}), InputFeasibility::kFeasible);
  const MuellerTrajectory hover = MuellerTrajectory::Hold(Eigen::Vector3d::Zero(), 0.0);
  EXPECT_EQ(CheckInputFeasibility(hover, MuellerInputLimits{}), InputFeasibility::kFeasible);
  // Ten metres in 0.5 s needs far more than 30 m/s^2.
  const MuellerTrajectory harsh =
      MuellerTrajectory::ToRest(start, Eigen::Vector3d(10, 0, 0), 0.5, {});
  EXPECT_NE(CheckInputFeasibility(harsh, MuellerInputLimits{}), InputFeasibility::kFeasible);
}

TEST(MuellerFeasibility, PlaneDistanceMatchesSampling) {
  std::mt19937_64 rng(22);
  for (int trial = 0; trial < 500; ++trial) {
    FlatState start;
    start.p_W = RandomVec(rng, 2.0);
    start.v_W = RandomVec(rng, 3.0);
    const MuellerTrajectory tr =
        MuellerTrajectory::ToRest(start, RandomVec(rng, 5.0), U(rng, 0.5, 3.0), {});
    const Eigen::Vector3d n = RandomVec(rng, 1.0).normalized();
    const double offset = U(rng, -2.0, 2.0);
    double sampled = 1e300;
    for (int i = 0; i <= 3000; ++i) {
      sampled = std::min(sampled, n.dot(tr.Derivative(0, tr.duration_s() * i / 3000.0)) - offset);
    }
    const double exact = MinimumPlaneDistance(tr, n, offset);
    EXPECT_LE(exact, sampled + 1e-9);
    EXPECT_GE(exact, sampled - 1e-4);
  }
}

// The exact peak speed matches dense sampling, and the cheap bound gives the exact answer,
// also for limits just above and below the peak (where its bounds straddle the limit).
TEST(MuellerFeasibility, MaximumSpeedMatchesSampling) {
  std::mt19937_64 rng(23);
  int within = 0, beyond = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    FlatState start;
    start.v_W = RandomVec(rng, 5.0);
    start.a_W = RandomVec(rng, 4.0);
    const MuellerTrajectory tr =
        MuellerTrajectory::ToRest(start, RandomVec(rng, 6.0), U(rng, 0.5, 3.0), {});
    double sampled = 0.0;
    for (int i = 0; i <= 4000; ++i) {
      sampled = std::max(sampled, tr.Derivative(1, tr.duration_s() * i / 4000.0).norm());
    }
    const double exact = MaximumSpeed(tr);
    EXPECT_GE(exact, sampled - 1e-9) << trial;
    EXPECT_LE(exact, sampled + 1e-4) << trial;
    for (double f : {0.5, 0.99, 0.9999, 1.0001, 1.01, 2.0}) {
      const double limit = f * exact;
      const bool ok = SpeedWithin(tr, limit);
      EXPECT_EQ(ok, exact <= limit) << trial << " factor " << f;
      (ok ? within : beyond) += 1;
    }
  }
  EXPECT_GT(within, 5000);
  EXPECT_GT(beyond, 5000);
  EXPECT_DOUBLE_EQ(MaximumSpeed(MuellerTrajectory::Hold(Eigen::Vector3d::Zero(), 0.0)), 0.0);
  EXPECT_TRUE(SpeedWithin(MuellerTrajectory::Hold(Eigen::Vector3d::Zero(), 0.0), 0.0));
  // Rest to rest over D in T: the peak is 15/8·D/T at T/2.
  const MuellerTrajectory rest =
      MuellerTrajectory::ToRest(FlatState{}, Eigen::Vector3d(4, 0, 0), 2.0, {});
  EXPECT_NEAR(MaximumSpeed(rest), 15.0 / 8.0 * 2.0, 1e-9);
}

TEST(MuellerFeasibility, LimitsValidate) {
  MuellerInputLimits l;
  EXPECT_NO_THROW(l.Validate());
  l.thrust_max_mps2 = -1.0;
  try {
    l.Validate("rappids.limits");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("rappids.limits.thrust_max_mps2"), std::string::npos);
  }
}

}  // namespace
}  // namespace arcnav
