#include "arcnav/baselines/mueller_feasibility.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "arcnav/baselines/mueller_polynomial.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {
namespace {

struct Range {
  double lo;
  double hi;
};

// Exact range of the cubic a_i(t) + g_i on [t1, t2] (extrema at the ends or jerk roots).
Range AccelerationRange(const std::array<double, 4>& acc, double t1, double t2) {
  const PolynomialExtremum mn = MinimumOnInterval(acc, t1, t2);
  const PolynomialExtremum mx = MaximumOnInterval(acc, t1, t2);
  return {mn.value, mx.value};
}

class Checker {
 public:
  Checker(const MuellerTrajectory& tr, const MuellerInputLimits& limits, int* sections)
      : tr_(tr), limits_(limits), sections_(sections) {
    const auto& c = tr.coefficients();
    for (int i = 0; i < 3; ++i) {
      acc_[i] = {2.0 * c(i, 2), 6.0 * c(i, 3), 12.0 * c(i, 4), 20.0 * c(i, 5)};
      jerk_[i] = {6.0 * c(i, 3), 24.0 * c(i, 4), 60.0 * c(i, 5)};
    }
    acc_[2][0] += limits.gravity_mps2;
  }

  InputFeasibility Check(double t1, double t2) {
    if (sections_ != nullptr) ++*sections_;
    // Exact values at the section start prove infeasibility directly.
    const double f1 = ThrustAt(tr_, t1, limits_.gravity_mps2);
    if (f1 > limits_.thrust_max_mps2 || f1 < limits_.thrust_min_mps2) {
      return InputFeasibility::kInfeasibleThrust;
    }
    if (BodyRateAt(tr_, t1, limits_.gravity_mps2) > limits_.body_rate_max_radps) {
      return InputFeasibility::kInfeasibleRates;
    }
    double f_lo2 = 0.0, f_hi2 = 0.0, j_hi2 = 0.0;
    for (int i = 0; i < 3; ++i) {
      const Range r = AccelerationRange(acc_[i], t1, t2);
      const double lo2 = r.lo * r.hi <= 0.0 ? 0.0 : std::min(r.lo * r.lo, r.hi * r.hi);
      f_lo2 += lo2;
      f_hi2 += std::max(r.lo * r.lo, r.hi * r.hi);
      const double jmin = MinimumOnInterval(jerk_[i], t1, t2).value;
      const double jmax = MaximumOnInterval(jerk_[i], t1, t2).value;
      j_hi2 += std::max(jmin * jmin, jmax * jmax);
    }
    const double f_lo = std::sqrt(f_lo2), f_hi = std::sqrt(f_hi2);
    if (f_lo > limits_.thrust_max_mps2 || f_hi < limits_.thrust_min_mps2) {
      return InputFeasibility::kInfeasibleThrust;
    }
    const bool thrust_ok = f_lo >= limits_.thrust_min_mps2 && f_hi <= limits_.thrust_max_mps2;
    const double w = limits_.body_rate_max_radps;
    const bool rates_ok = f_lo > 0.0 && j_hi2 <= w * w * f_lo2;
    if (thrust_ok && rates_ok) return InputFeasibility::kFeasible;
    if (t2 - t1 < limits_.min_section_s) return InputFeasibility::kIndeterminate;
    const double mid = 0.5 * (t1 + t2);
    const InputFeasibility first = Check(t1, mid);
    if (first == InputFeasibility::kInfeasibleThrust ||
        first == InputFeasibility::kInfeasibleRates) {
      return first;
    }
    const InputFeasibility second = Check(mid, t2);
    if (second != InputFeasibility::kFeasible) return second;
    return first;
  }

 private:
  const MuellerTrajectory& tr_;
  const MuellerInputLimits& limits_;
  int* sections_;
  std::array<std::array<double, 4>, 3> acc_;
  std::array<std::array<double, 3>, 3> jerk_;
};

}  // namespace

void MuellerInputLimits::Validate(const std::string& path) const {
  CheckNonNegative(path + ".thrust_min_mps2", thrust_min_mps2);
  CheckPositive(path + ".thrust_max_mps2", thrust_max_mps2);
  if (!(thrust_max_mps2 > thrust_min_mps2)) {
    throw InputError(path + ".thrust_max_mps2: must be > thrust_min_mps2");
  }
  CheckPositive(path + ".body_rate_max_radps", body_rate_max_radps);
  CheckInRange(path + ".min_section_s", min_section_s, 1e-4, 1.0);
  CheckPositive(path + ".gravity_mps2", gravity_mps2);
}

const char* ToString(InputFeasibility f) {
  switch (f) {
    case InputFeasibility::kFeasible:
      return "feasible";
    case InputFeasibility::kIndeterminate:
      return "indeterminate";
    case InputFeasibility::kInfeasibleThrust:
      return "infeasible_thrust";
    case InputFeasibility::kInfeasibleRates:
      return "infeasible_rates";
  }
  return "unknown";
}

double ThrustAt(const MuellerTrajectory& trajectory, double t_s, double gravity_mps2) {
  return (trajectory.Derivative(2, t_s) + Eigen::Vector3d(0, 0, gravity_mps2)).norm();
}

double BodyRateAt(const MuellerTrajectory& trajectory, double t_s, double gravity_mps2) {
  const Eigen::Vector3d f = trajectory.Derivative(2, t_s) + Eigen::Vector3d(0, 0, gravity_mps2);
  const double fn = f.norm();
  if (fn <= 0.0) return std::numeric_limits<double>::infinity();
  const Eigen::Vector3d z = f / fn;
  const Eigen::Vector3d j = trajectory.Derivative(3, t_s);
  return (j - j.dot(z) * z).norm() / fn;
}

InputFeasibility CheckInputFeasibility(const MuellerTrajectory& trajectory,
                                       const MuellerInputLimits& limits, int* sections_checked) {
  if (trajectory.duration_s() <= 0.0) {
    const double f = ThrustAt(trajectory, 0.0, limits.gravity_mps2);
    return f >= limits.thrust_min_mps2 && f <= limits.thrust_max_mps2
               ? InputFeasibility::kFeasible
               : InputFeasibility::kInfeasibleThrust;
  }
  Checker checker(trajectory, limits, sections_checked);
  return checker.Check(0.0, trajectory.duration_s());
}

double MinimumPlaneDistance(const MuellerTrajectory& trajectory, const Eigen::Vector3d& n_W,
                            double offset_m) {
  std::array<double, 6> c{};
  for (int k = 0; k < 6; ++k) c[k] = n_W.dot(trajectory.coefficients().col(k));
  c[0] -= offset_m;
  return MinimumOnInterval(c, 0.0, trajectory.duration_s()).value;
}

namespace {

// Velocity of one axis as ascending coefficients of a quartic.
std::array<double, 5> AxisVelocity(const MuellerTrajectory& trajectory, int axis) {
  const auto& c = trajectory.coefficients();
  return {c(axis, 1), 2.0 * c(axis, 2), 3.0 * c(axis, 3), 4.0 * c(axis, 4), 5.0 * c(axis, 5)};
}

}  // namespace

double MaximumSpeed(const MuellerTrajectory& trajectory) {
  const double T = trajectory.duration_s();
  if (T <= 0.0) return trajectory.Derivative(1, 0.0).norm();
  std::array<double, 9> speed2{};
  for (int i = 0; i < 3; ++i) {
    const std::array<double, 5> v = AxisVelocity(trajectory, i);
    for (int a = 0; a < 5; ++a) {
      for (int b = 0; b < 5; ++b) speed2[a + b] += v[a] * v[b];
    }
  }
  return std::sqrt(std::max(MaximumOnInterval(speed2, 0.0, T).value, 0.0));
}

namespace {

// ‖v‖² in normalized time s = t/T ∈ [0, 1], ascending coefficients (degree 8).
std::array<double, 9> SpeedSquaredNormalized(const MuellerTrajectory& trajectory) {
  const double T = trajectory.duration_s();
  std::array<double, 9> p{};
  for (int i = 0; i < 3; ++i) {
    std::array<double, 5> v = AxisVelocity(trajectory, i);
    double T_k = 1.0;
    for (int k = 1; k < 5; ++k) v[k] *= (T_k *= T);
    for (int a = 0; a < 5; ++a) {
      for (int b = 0; b < 5; ++b) p[a + b] += v[a] * v[b];
    }
  }
  return p;
}

enum class Bound { kWithin, kBeyond, kUndecided };

// Bernstein coefficients β of ‖v‖² on a sub-interval: its values lie in [min β, max β] and
// β_0, β_8 are its values at the ends. Halves (de Casteljau) until every piece is decided or
// `depth` halvings were not enough.
Bound SpeedSquaredWithin(const std::array<double, 9>& beta, double limit2, int depth) {
  double top = beta[0];
  for (double b : beta) top = std::max(top, b);
  if (top <= limit2) return Bound::kWithin;
  if (beta[0] > limit2 || beta[8] > limit2) return Bound::kBeyond;
  if (depth == 0) return Bound::kUndecided;
  std::array<double, 9> left{}, right{}, w = beta;
  for (int r = 0; r <= 8; ++r) {
    left[r] = w[0];
    right[8 - r] = w[8 - r];
    for (int j = 0; j < 8 - r; ++j) w[j] = 0.5 * (w[j] + w[j + 1]);
  }
  const Bound l = SpeedSquaredWithin(left, limit2, depth - 1);
  if (l == Bound::kBeyond) return l;
  const Bound r = SpeedSquaredWithin(right, limit2, depth - 1);
  if (r == Bound::kBeyond) return r;
  return l == Bound::kWithin && r == Bound::kWithin ? Bound::kWithin : Bound::kUndecided;
}

}  // namespace

bool SpeedWithin(const MuellerTrajectory& trajectory, double v_max_mps) {
  const double limit2 = v_max_mps * v_max_mps;
  if (trajectory.duration_s() <= 0.0) return trajectory.Derivative(1, 0.0).squaredNorm() <= limit2;
  const std::array<double, 9> p = SpeedSquaredNormalized(trajectory);
  // A lower bound first: ‖v‖² at nine evenly spaced times.
  constexpr int kSamples = 8;
  for (int i = 0; i <= kSamples; ++i) {
    if (EvaluatePolynomial(p, static_cast<double>(i) / kSamples) > limit2) return false;
  }
  // Bernstein bounds, halving where they straddle the limit: β_j = Σ_{k<=j} C(j,k)/C(8,k) p_k.
  std::array<double, 9> beta{};
  for (int j = 0; j <= 8; ++j) {
    double binomial_j = 1.0, binomial_8 = 1.0;  // C(j, k), C(8, k)
    for (int k = 0; k <= j; ++k) {
      beta[j] += binomial_j / binomial_8 * p[k];
      binomial_j = binomial_j * (j - k) / (k + 1);
      binomial_8 = binomial_8 * (8 - k) / (k + 1);
    }
  }
  constexpr int kMaxHalvings = 8;
  const Bound bound = SpeedSquaredWithin(beta, limit2, kMaxHalvings);
  if (bound != Bound::kUndecided) return bound == Bound::kWithin;
  return MaximumSpeed(trajectory) <= v_max_mps;
}

}  // namespace arcnav
