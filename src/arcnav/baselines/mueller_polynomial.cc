#include "arcnav/baselines/mueller_polynomial.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>

namespace arcnav {
namespace {

// Absolute tolerance on the root location: far below anything a 30 Hz planner resolves.
constexpr double kRootTolerance = 1e-11;

int EffectiveDegree(std::span<const double> c) {
  int n = static_cast<int>(c.size()) - 1;
  while (n > 0 && c[n] == 0.0) --n;
  return n;
}

void QuadraticRoots(double c0, double c1, double c2, double a, double b, PolynomialRoots* out) {
  const double disc = c1 * c1 - 4.0 * c2 * c0;
  if (disc < 0.0) return;
  const double s = std::sqrt(disc);
  // Citardauq form avoids cancellation.
  const double q = -0.5 * (c1 + (c1 >= 0.0 ? s : -s));
  std::array<double, 2> r{q / c2, q != 0.0 ? c0 / q : q / c2};
  if (r[0] > r[1]) std::swap(r[0], r[1]);
  for (double x : r) {
    if (x >= a && x <= b && (out->empty() || x != out->back())) out->push_back(x);
  }
}

double Bisect(std::span<const double> c, double lo, double hi, double f_lo) {
  for (int i = 0; i < 200 && hi - lo > kRootTolerance; ++i) {
    const double mid = 0.5 * (lo + hi);
    const double f_mid = EvaluatePolynomial(c, mid);
    if (f_mid == 0.0) return mid;
    if ((f_mid < 0.0) == (f_lo < 0.0)) {
      lo = mid;
      f_lo = f_mid;
    } else {
      hi = mid;
    }
  }
  return 0.5 * (lo + hi);
}

}  // namespace

double EvaluatePolynomial(std::span<const double> c, double t) {
  double r = 0.0;
  for (std::size_t k = c.size(); k-- > 0;) r = r * t + c[k];
  return r;
}

PolynomialRoots RealRootsInInterval(std::span<const double> c, double a, double b) {
  assert(a <= b);
  assert(c.size() <= kMaxPolynomialDegree + 1);
  PolynomialRoots roots;
  const int n = EffectiveDegree(c);
  if (n == 0) return roots;
  if (n == 1) {
    const double x = -c[0] / c[1];
    if (x >= a && x <= b) roots.push_back(x);
    return roots;
  }
  if (n == 2) {
    QuadraticRoots(c[0], c[1], c[2], a, b, &roots);
    return roots;
  }
  std::array<double, kMaxPolynomialDegree> d{};
  for (int k = 1; k <= n; ++k) d[k - 1] = k * c[k];
  const PolynomialRoots critical = RealRootsInInterval(std::span<const double>(d.data(), n), a, b);
  // The interval's ends and the critical points between them.
  std::array<double, kMaxPolynomialDegree + 1> knots;
  std::size_t n_knots = 0;
  knots[n_knots++] = a;
  for (double x : critical) {
    if (x > knots[n_knots - 1]) knots[n_knots++] = x;
  }
  if (b > knots[n_knots - 1]) knots[n_knots++] = b;
  const std::span<const double> p(c.data(), n + 1);
  double f_prev = EvaluatePolynomial(p, knots[0]);
  if (f_prev == 0.0) roots.push_back(knots[0]);
  for (std::size_t i = 1; i < n_knots; ++i) {
    const double f = EvaluatePolynomial(p, knots[i]);
    if (f == 0.0) {
      roots.push_back(knots[i]);
    } else if (f_prev != 0.0 && (f < 0.0) != (f_prev < 0.0)) {
      roots.push_back(Bisect(p, knots[i - 1], knots[i], f_prev));
    }
    f_prev = f;
  }
  return roots;
}

PolynomialExtremum MinimumOnInterval(std::span<const double> c, double a, double b) {
  PolynomialExtremum best{EvaluatePolynomial(c, a), a};
  const double fb = EvaluatePolynomial(c, b);
  if (fb < best.value) best = {fb, b};
  const int n = EffectiveDegree(c);
  if (n >= 2) {
    std::array<double, kMaxPolynomialDegree> d{};
    for (int k = 1; k <= n; ++k) d[k - 1] = k * c[k];
    for (double x : RealRootsInInterval(std::span<const double>(d.data(), n), a, b)) {
      const double f = EvaluatePolynomial(c, x);
      if (f < best.value) best = {f, x};
    }
  }
  return best;
}

PolynomialExtremum MaximumOnInterval(std::span<const double> c, double a, double b) {
  std::array<double, kMaxPolynomialDegree + 1> neg{};
  for (std::size_t k = 0; k < c.size(); ++k) neg[k] = -c[k];
  PolynomialExtremum r = MinimumOnInterval(std::span<const double>(neg.data(), c.size()), a, b);
  r.value = -r.value;
  return r;
}

}  // namespace arcnav
