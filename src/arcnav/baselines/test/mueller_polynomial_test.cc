#include "arcnav/baselines/mueller_polynomial.h"

#include <algorithm>
#include <random>

#include <gtest/gtest.h>

namespace arcnav {
namespace {

double U(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
}

// Coefficients of s · Π (t − r_i).
std::vector<double> FromRoots(const std::vector<double>& roots, double s) {
  std::vector<double> c{s};
  for (double r : roots) {
    std::vector<double> next(c.size() + 1, 0.0);
    for (std::size_t k = 0; k < c.size(); ++k) {
      next[k + 1] += c[k];
      next[k] -= r * c[k];
    }
    c = next;
  }
  return c;
}

TEST(MuellerPolynomial, FindsKnownSimpleRoots) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 2000; ++trial) {
    const int degree = 1 + static_cast<int>(rng() % 5);
    std::vector<double> roots;
    for (int i = 0; i < degree; ++i) roots.push_back(U(rng, -3.0, 3.0));
    std::sort(roots.begin(), roots.end());
    bool separated = true;
    for (int i = 1; i < degree; ++i) separated &= roots[i] - roots[i - 1] > 1e-3;
    if (!separated) continue;
    const std::vector<double> c = FromRoots(roots, U(rng, 0.5, 2.0) * (rng() % 2 ? 1 : -1));
    const double a = -2.0, b = 2.0;
    std::vector<double> expected;
    for (double r : roots) {
      if (r >= a && r <= b) expected.push_back(r);
    }
    const PolynomialRoots found = RealRootsInInterval(c, a, b);
    ASSERT_EQ(found.size(), expected.size()) << "trial " << trial;
    for (std::size_t i = 0; i < found.size(); ++i) EXPECT_NEAR(found[i], expected[i], 1e-8);
  }
}

TEST(MuellerPolynomial, MinimumMatchesDenseSampling) {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<double> c(6);
    for (double& x : c) x = U(rng, -2.0, 2.0);
    const double a = U(rng, -1.0, 0.5), b = a + U(rng, 0.0, 2.0);
    const PolynomialExtremum mn = MinimumOnInterval(c, a, b);
    const PolynomialExtremum mx = MaximumOnInterval(c, a, b);
    double sampled_min = 1e300, sampled_max = -1e300;
    for (int i = 0; i <= 2000; ++i) {
      const double f = EvaluatePolynomial(c, a + (b - a) * i / 2000.0);
      sampled_min = std::min(sampled_min, f);
      sampled_max = std::max(sampled_max, f);
    }
    EXPECT_LE(mn.value, sampled_min + 1e-12);
    EXPECT_GE(mn.value, sampled_min - 1e-4);
    EXPECT_GE(mx.value, sampled_max - 1e-12);
    EXPECT_LE(mx.value, sampled_max + 1e-4);
    EXPECT_NEAR(EvaluatePolynomial(c, mn.t), mn.value, 1e-12);
  }
}

// Every sign change that dense sampling sees is a reported root, on random polynomials of
// degree 3–8 and random intervals, many of them far from any root, some with a root just
// inside an end.
TEST(MuellerPolynomial, SignChangesAreRootsNearAndFarFromZero) {
  std::mt19937_64 rng(13);
  int with_roots = 0, without = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const int n = 3 + trial % 6;
    std::vector<double> c(n + 1);
    for (double& x : c) x = U(rng, -1.0, 1.0);
    c[0] += U(rng, -3.0, 3.0);  // often of one sign on the interval
    const double a = U(rng, -1.5, 1.0), b = a + U(rng, 1e-3, 1.5);
    if (trial % 7 == 0) c[0] -= EvaluatePolynomial(c, a + 1e-9 * (b - a));  // a root near a
    const PolynomialRoots found = RealRootsInInterval(c, a, b);
    int changes = 0;
    double f_prev = EvaluatePolynomial(c, a);
    for (int i = 1; i <= 4000; ++i) {
      const double f = EvaluatePolynomial(c, a + (b - a) * i / 4000.0);
      changes += (f < 0.0) != (f_prev < 0.0) && f != 0.0 && f_prev != 0.0;
      f_prev = f;
    }
    EXPECT_GE(static_cast<int>(found.size()), changes) << "trial " << trial;
    for (double r : found) {
      EXPECT_GE(r, a);
      EXPECT_LE(r, b);
    }
    (found.empty() ? without : with_roots) += 1;
  }
  EXPECT_GT(with_roots, 500);
  EXPECT_GT(without, 500);
}

TEST(MuellerPolynomial, DegenerateInputs) {
  const std::vector<double> zero{0.0, 0.0, 0.0};
  EXPECT_TRUE(RealRootsInInterval(zero, 0.0, 1.0).empty());
  const std::vector<double> constant{1.0};
  EXPECT_TRUE(RealRootsInInterval(constant, 0.0, 1.0).empty());
  const std::vector<double> leading_zero{-0.25, 0.0, 1.0, 0.0, 0.0};  // t^2 − 1/4
  const PolynomialRoots r = RealRootsInInterval(leading_zero, -1.0, 1.0);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_NEAR(r[0], -0.5, 1e-12);
  EXPECT_NEAR(r[1], 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(MinimumOnInterval(constant, 0.0, 0.0).value, 1.0);
}

}  // namespace
}  // namespace arcnav
