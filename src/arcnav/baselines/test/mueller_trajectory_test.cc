#include "arcnav/baselines/mueller_trajectory.h"

#include <cmath>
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
FlatState RandomStart(std::mt19937_64& rng) {
  FlatState s;
  s.p_W = RandomVec(rng, 5.0);
  s.v_W = RandomVec(rng, 3.0);
  s.a_W = RandomVec(rng, 4.0);
  return s;
}

// Simpson's rule on ∫ ‖jerk‖² dt.
double NumericJerkCost(const MuellerTrajectory& tr, int n = 2000) {
  const double T = tr.duration_s(), h = T / n;
  double sum = 0.0;
  for (int i = 0; i <= n; ++i) {
    const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
    sum += w * tr.Derivative(3, i * h).squaredNorm();
  }
  return sum * h / 3.0;
}

TEST(MuellerTrajectory, ToRestMeetsBoundaryConditions) {
  std::mt19937_64 rng(1);
  for (int trial = 0; trial < 500; ++trial) {
    const FlatState start = RandomStart(rng);
    const Eigen::Vector3d p_end = RandomVec(rng, 5.0);
    const double T = U(rng, 0.3, 4.0);
    const MuellerTrajectory tr = MuellerTrajectory::ToRest(start, p_end, T, {});
    const FlatState s0 = tr.Evaluate(0.0), sT = tr.Evaluate(T);
    EXPECT_LT((s0.p_W - start.p_W).norm(), 1e-9);
    EXPECT_LT((s0.v_W - start.v_W).norm(), 1e-9);
    EXPECT_LT((s0.a_W - start.a_W).norm(), 1e-9);
    EXPECT_LT((sT.p_W - p_end).norm(), 1e-7);
    EXPECT_LT(sT.v_W.norm(), 1e-7);
    EXPECT_LT(sT.a_W.norm(), 1e-7);
    // Past the end: held at rest.
    const FlatState after = tr.Evaluate(T + 1.0);
    EXPECT_LT((after.p_W - p_end).norm(), 1e-7);
    EXPECT_EQ(after.j_W.norm(), 0.0);
    EXPECT_TRUE(after.AllFinite());
  }
}

TEST(MuellerTrajectory, CostMatchesNumericIntegration) {
  std::mt19937_64 rng(2);
  for (int trial = 0; trial < 200; ++trial) {
    const FlatState start = RandomStart(rng);
    const MuellerTrajectory tr =
        MuellerTrajectory::ToRest(start, RandomVec(rng, 5.0), U(rng, 0.3, 4.0), {});
    const double closed = tr.JerkCostIntegral();
    EXPECT_NEAR(closed, NumericJerkCost(tr), 1e-8 * std::max(1.0, closed));
    EXPECT_NEAR(tr.MuellerCost(), closed / tr.duration_s(), 1e-12 * std::max(1.0, closed));
  }
}

TEST(MuellerTrajectory, DerivativesMatchFiniteDifferences) {
  std::mt19937_64 rng(3);
  const double h = 1e-5;
  for (int trial = 0; trial < 200; ++trial) {
    const MuellerTrajectory tr =
        MuellerTrajectory::ToRest(RandomStart(rng), RandomVec(rng, 5.0), U(rng, 0.5, 3.0), {});
    const double t = U(rng, 0.1, tr.duration_s() - 0.1);
    for (int order = 1; order <= 4; ++order) {
      const Eigen::Vector3d fd =
          (tr.Derivative(order - 1, t + h) - tr.Derivative(order - 1, t - h)) / (2 * h);
      EXPECT_LT((fd - tr.Derivative(order, t)).norm(), 1e-4 * (1.0 + fd.norm()));
    }
  }
}

// Every fixed/free combination: fixed components are met; a free component satisfies its
// optimality condition; and the free solution costs no more than any fixed one with the
// same fixed components (it is the minimum over the free ones).
TEST(MuellerTrajectory, FreeEndStatesAreOptimal) {
  std::mt19937_64 rng(4);
  for (int mask = 0; mask < 8; ++mask) {
    for (int trial = 0; trial < 100; ++trial) {
      const FlatState start = RandomStart(rng);
      const double T = U(rng, 0.5, 3.0);
      const Eigen::Vector3d pf = RandomVec(rng, 5.0), vf = RandomVec(rng, 2.0),
                            af = RandomVec(rng, 2.0);
      MuellerEndState end;
      if (mask & 1) end.p_W = pf;
      if (mask & 2) end.v_W = vf;
      if (mask & 4) end.a_W = af;
      const MuellerTrajectory tr(start, end, T, {});
      if (end.p_W) {
        EXPECT_LT((tr.Derivative(0, T) - pf).norm(), 1e-7);
      }
      if (end.v_W) {
        EXPECT_LT((tr.Derivative(1, T) - vf).norm(), 1e-7);
      }
      if (end.a_W) {
        EXPECT_LT((tr.Derivative(2, T) - af).norm(), 1e-7);
      }
      const Eigen::Matrix3d abg = tr.alpha_beta_gamma();
      if (!end.p_W) {
        EXPECT_LT(abg.col(0).norm(), 1e-9);
      }  // α = 0
      if (!end.v_W) {
        EXPECT_LT((abg.col(0) * T + abg.col(1)).norm(), 1e-6);
      }  // αT + β = 0
      if (!end.a_W) {
        EXPECT_LT(tr.Derivative(3, T).norm(), 1e-6);
      }  // jerk(T) = 0
      // Fix the free components at random values: the cost can only rise.
      MuellerEndState fixed = end;
      if (!fixed.p_W) fixed.p_W = tr.Derivative(0, T) + RandomVec(rng, 1.0);
      if (!fixed.v_W) fixed.v_W = tr.Derivative(1, T) + RandomVec(rng, 1.0);
      if (!fixed.a_W) fixed.a_W = tr.Derivative(2, T) + RandomVec(rng, 1.0);
      const MuellerTrajectory other(start, fixed, T, {});
      EXPECT_LE(tr.JerkCostIntegral(), other.JerkCostIntegral() * (1 + 1e-9) + 1e-9)
          << "mask " << mask;
    }
  }
}

TEST(MuellerTrajectory, VelocityTrackingYaw) {
  FlatState start;
  start.yaw = 0.3;
  const MuellerTrajectory tr =
      MuellerTrajectory::ToRest(start, Eigen::Vector3d(0, 4, 0), 2.0, {0.3, 0.3});
  EXPECT_DOUBLE_EQ(tr.Evaluate(0.0).yaw, 0.3);  // at rest: start yaw held
  EXPECT_NEAR(tr.Evaluate(1.0).yaw, M_PI / 2, 1e-9);
  EXPECT_NEAR(tr.Evaluate(2.0).yaw, M_PI / 2, 1e-9);  // decelerated: last heading held
  // Yaw rate and acceleration against finite differences on a curved path.
  start.v_W = Eigen::Vector3d(2, 0, 0);
  const MuellerTrajectory curve =
      MuellerTrajectory::ToRest(start, Eigen::Vector3d(3, 3, 0), 3.0, {});
  const double t = 1.0, h = 1e-5;
  const FlatState s = curve.Evaluate(t);
  EXPECT_NEAR(s.yaw_rate, (curve.Evaluate(t + h).yaw - curve.Evaluate(t - h).yaw) / (2 * h), 1e-5);
  EXPECT_NEAR(s.yaw_acc,
              (curve.Evaluate(t + h).yaw_rate - curve.Evaluate(t - h).yaw_rate) / (2 * h), 1e-4);
}

TEST(MuellerTrajectory, RejectsBadInput) {
  EXPECT_THROW(MuellerTrajectory::ToRest(FlatState{}, Eigen::Vector3d::Zero(), 0.0, {}),
               InputError);
  EXPECT_THROW(MuellerTrajectory::ToRest(FlatState{}, Eigen::Vector3d(NAN, 0, 0), 1.0, {}),
               InputError);
  const MuellerTrajectory hold = MuellerTrajectory::Hold(Eigen::Vector3d(1, 2, 3), 0.5);
  EXPECT_EQ(hold.duration_s(), 0.0);
  EXPECT_EQ(hold.Evaluate(5.0).p_W, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(hold.Evaluate(5.0).yaw, 0.5);
  EXPECT_EQ(hold.MuellerCost(), 0.0);
}

}  // namespace
}  // namespace arcnav
