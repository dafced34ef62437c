#pragma once
// Real roots and extrema of low-degree univariate polynomials on a closed interval, used by
// Mueller's feasibility tests and by the RAPPIDS pyramid containment check (a plane distance
// along a quintic trajectory is a quintic in t; its minimum lies at an end or at a root of
// its derivative).
//
// Coefficients are ascending: P(t) = c[0] + c[1] t + ... + c[n] t^n. Roots are isolated
// recursively: between consecutive roots of P' the polynomial is monotonic, so each sign
// change there holds exactly one root, found by bisection. Quadratics use the stable closed
// form. Degree up to kMaxPolynomialDegree.

#include <array>
#include <cstddef>
#include <span>

namespace arcnav {

inline constexpr int kMaxPolynomialDegree = 8;

/// The real roots of a polynomial of degree <= kMaxPolynomialDegree, ascending, held inline:
/// the collision and feasibility tests find roots thousands of times per planning round, and a
/// heap allocation per call cost more than the root finding of low degrees. RealRootsInInterval
/// reports at most one root per monotonic piece and one at the interval's start: at most
/// degree + 1 entries.
class PolynomialRoots {
 public:
  const double* begin() const { return r_.data(); }
  const double* end() const { return r_.data() + n_; }
  std::size_t size() const { return static_cast<std::size_t>(n_); }
  bool empty() const { return n_ == 0; }
  double front() const { return r_[0]; }
  double back() const { return r_[n_ - 1]; }
  double operator[](std::size_t i) const { return r_[i]; }
  /// Pre-condition: size() <= kMaxPolynomialDegree.
  void push_back(double x) { r_[n_++] = x; }

 private:
  std::array<double, kMaxPolynomialDegree + 1> r_{};
  int n_ = 0;
};

/// P(t) by Horner's rule.
double EvaluatePolynomial(std::span<const double> c, double t);

/// The real roots of P in [a, b], ascending, each listed once (a double root may be reported
/// once or, if P just touches zero, not at all: callers only rely on sign changes and on
/// extrema). Pre-condition: a <= b, c.size() <= kMaxPolynomialDegree + 1, finite coefficients.
/// Identically-zero polynomials have no reported roots.
PolynomialRoots RealRootsInInterval(std::span<const double> c, double a, double b);

/// min over t in [a, b] of P(t), and where it is attained.
struct PolynomialExtremum {
  double value = 0.0;
  double t = 0.0;
};
PolynomialExtremum MinimumOnInterval(std::span<const double> c, double a, double b);
PolynomialExtremum MaximumOnInterval(std::span<const double> c, double a, double b);

}  // namespace arcnav
