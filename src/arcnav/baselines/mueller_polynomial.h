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

#include <span>
#include <vector>

namespace arcnav {

inline constexpr int kMaxPolynomialDegree = 8;

/// P(t) by Horner's rule.
double EvaluatePolynomial(std::span<const double> c, double t);

/// The real roots of P in [a, b], ascending, each listed once (a double root may be reported
/// once or, if P just touches zero, not at all: callers only rely on sign changes and on
/// extrema). Pre-condition: a <= b, c.size() <= kMaxPolynomialDegree + 1, finite coefficients.
/// Identically-zero polynomials have no reported roots.
std::vector<double> RealRootsInInterval(std::span<const double> c, double a, double b);

/// min over t in [a, b] of P(t), and where it is attained.
struct PolynomialExtremum {
  double value = 0.0;
  double t = 0.0;
};
PolynomialExtremum MinimumOnInterval(std::span<const double> c, double a, double b);
PolynomialExtremum MaximumOnInterval(std::span<const double> c, double a, double b);

}  // namespace arcnav
