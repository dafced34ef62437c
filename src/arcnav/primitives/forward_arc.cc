#include "arcnav/primitives/forward_arc.h"

#include <algorithm>
#include <cmath>

#include <Eigen/LU>

#include "arcnav/common/check.h"

namespace arcnav {
namespace {

// Below this |ωT| the arc uses series for sin φ/φ and (1 − cos φ)/φ.
constexpr double kSeriesThreshold = 1e-4;
// Grid for the speed bound.
constexpr int kSpeedBoundIntervals = 32;

// Inverse of the constant Hermite boundary system of a 7th-order polynomial c(τ) on [0, 1]:
// rows 0..3 are the k-th τ-derivatives at τ = 0, rows 4..7 those at τ = 1.
const Eigen::Matrix<double, 8, 8>& BoundaryInverse() {
  static const Eigen::Matrix<double, 8, 8> inverse = [] {
    Eigen::Matrix<double, 8, 8> m = Eigen::Matrix<double, 8, 8>::Zero();
    for (int k = 0; k < 4; ++k) {
      double factorial = 1.0;
      for (int i = 2; i <= k; ++i) factorial *= i;
      m(k, k) = factorial;
      for (int n = k; n < 8; ++n) {
        double falling = 1.0;  // n! / (n - k)!
        for (int i = 0; i < k; ++i) falling *= (n - i);
        m(4 + k, n) = falling;
      }
    }
    return Eigen::Matrix<double, 8, 8>(m.fullPivLu().inverse());
  }();
  return inverse;
}

template <std::size_t N>
Eigen::Vector3d Horner(const std::array<Eigen::Vector3d, N>& c, double tau) {
  Eigen::Vector3d r = c[N - 1];
  for (std::size_t k = N - 1; k-- > 0;) r = r * tau + c[k];
  return r;
}

template <std::size_t N>
double CoefficientNormSum(const std::array<Eigen::Vector3d, N>& c) {
  double sum = 0.0;
  for (const auto& x : c) sum += x.norm();
  return sum;
}

}  // namespace

Eigen::Vector2d UnicycleDisplacement(double yaw, double speed_mps, double omega_radps,
                                     double duration_s) {
  const double phi = omega_radps * duration_s;
  double sinc = 0.0;    // sin φ / φ
  double cosinc = 0.0;  // (1 − cos φ) / φ
  if (std::abs(phi) < kSeriesThreshold) {
    const double phi2 = phi * phi;
    sinc = 1.0 - phi2 / 6.0 + phi2 * phi2 / 120.0;
    cosinc = phi * (0.5 - phi2 / 24.0);
  } else {
    const double half = std::sin(0.5 * phi);
    sinc = std::sin(phi) / phi;
    cosinc = 2.0 * half * half / phi;  // no cancellation, unlike 1 − cos φ
  }
  const double c = std::cos(yaw), s = std::sin(yaw);
  const double d = speed_mps * duration_s;
  return {d * (c * sinc - s * cosinc), d * (s * sinc + c * cosinc)};
}

ArcEnd UnicycleArcEnd(const Eigen::Vector3d& p_W, double yaw, const ArcCommand& command,
                      double duration_s) {
  const Eigen::Vector2d d =
      UnicycleDisplacement(yaw, command.v_x_mps, command.omega_radps, duration_s);
  ArcEnd end;
  end.p_W = p_W + Eigen::Vector3d(d.x(), d.y(), command.v_z_mps * duration_s);
  end.yaw = yaw + command.omega_radps * duration_s;
  return end;
}

ForwardArcPrimitive::ForwardArcPrimitive(const FlatState& start, const ArcCommand& command,
                                         double duration_s, double yaw_ramp_s)
    : start_(start), command_(command), duration_s_(duration_s) {
  ARCNAV_THROW_UNLESS(start.AllFinite(), "ForwardArcPrimitive: start state must be finite");
  ARCNAV_THROW_UNLESS(std::isfinite(command.v_x_mps) && std::isfinite(command.v_z_mps) &&
                          std::isfinite(command.omega_radps),
                      "ForwardArcPrimitive: command (v_x, v_z, omega) must be finite");
  ARCNAV_THROW_UNLESS(std::isfinite(duration_s) && duration_s > 0.0,
                      "ForwardArcPrimitive: duration_s must be > 0, got " << duration_s);
  ARCNAV_THROW_UNLESS(std::isfinite(yaw_ramp_s) && yaw_ramp_s > 0.0,
                      "ForwardArcPrimitive: yaw_ramp_s must be > 0, got " << yaw_ramp_s);
  const double T = duration_s;
  inv_duration_ = 1.0 / T;
  yaw_ramp_s_ = std::min(yaw_ramp_s, T);

  // End conditions: the arc's velocity and derivatives at T, in W (heading ψ0 + ωT).
  const double vx = command.v_x_mps, w = command.omega_radps;
  heading_end_ = start.yaw + w * T;
  const double ch = std::cos(heading_end_), sh = std::sin(heading_end_);
  const Eigen::Vector3d v_end(vx * ch, vx * sh, command.v_z_mps);
  const Eigen::Vector3d a_end(-vx * w * sh, vx * w * ch, 0.0);
  const Eigen::Vector3d j_end(-vx * w * w * ch, -vx * w * w * sh, 0.0);
  const Eigen::Vector3d s_end(vx * w * w * w * sh, -vx * w * w * w * ch, 0.0);

  // Boundary values as τ-derivatives (d^k/dτ^k = T^k d^k/dt^k).
  const double T2 = T * T, T3 = T2 * T;
  Eigen::Matrix<double, 8, 3> rhs;
  rhs.row(0) = start.v_W.transpose();
  rhs.row(1) = T * start.a_W.transpose();
  rhs.row(2) = T2 * start.j_W.transpose();
  rhs.row(3) = T3 * start.s_W.transpose();
  rhs.row(4) = v_end.transpose();
  rhs.row(5) = T * a_end.transpose();
  rhs.row(6) = T2 * j_end.transpose();
  rhs.row(7) = T3 * s_end.transpose();
  const Eigen::Matrix<double, 8, 3> c = BoundaryInverse() * rhs;

  for (int k = 0; k < 8; ++k) v_[k] = c.row(k).transpose();
  p_[0] = start.p_W;
  for (int k = 1; k <= 8; ++k) p_[k] = (T / k) * v_[k - 1];
  for (int k = 0; k < 7; ++k) a_[k] = ((k + 1) * inv_duration_) * v_[k + 1];
  for (int k = 0; k < 6; ++k) j_[k] = ((k + 1) * inv_duration_) * a_[k + 1];
  for (int k = 0; k < 5; ++k) s_[k] = ((k + 1) * inv_duration_) * j_[k + 1];

  Eigen::Vector3d p_end = Eigen::Vector3d::Zero();
  for (const auto& x : p_) p_end += x;
  p_end_W_ = p_end;

  // Yaw-rate ramp: r(0) = r0, r'(0) = α0, r(Tr) = ω, r'(Tr) = 0.
  const double Tr = yaw_ramp_s_;
  const double r0 = start.yaw_rate;
  yaw_b1_ = start.yaw_acc * Tr;
  const double D = w - r0 - yaw_b1_;
  yaw_b3_ = -yaw_b1_ - 2.0 * D;
  yaw_b2_ = 3.0 * D + yaw_b1_;
  yaw_at_ramp_end_ = start.yaw + Tr * (r0 + yaw_b1_ / 2.0 + yaw_b2_ / 3.0 + yaw_b3_ / 4.0);
  yaw_end_ = yaw_at_ramp_end_ + w * (T - Tr);
}

Eigen::Vector3d ForwardArcPrimitive::Velocity(double tau) const { return Horner(v_, tau); }
Eigen::Vector3d ForwardArcPrimitive::Acceleration(double tau) const { return Horner(a_, tau); }
Eigen::Vector3d ForwardArcPrimitive::Jerk(double tau) const { return Horner(j_, tau); }

void ForwardArcPrimitive::EvaluateYaw(double t_s, FlatState* out) const {
  if (t_s >= yaw_ramp_s_) {
    out->yaw = yaw_at_ramp_end_ + command_.omega_radps * (t_s - yaw_ramp_s_);
    out->yaw_rate = command_.omega_radps;
    out->yaw_acc = 0.0;
    return;
  }
  const double Tr = yaw_ramp_s_;
  const double s = t_s / Tr;
  const double r0 = start_.yaw_rate;
  out->yaw =
      start_.yaw + Tr * s * (r0 + s * (yaw_b1_ / 2.0 + s * (yaw_b2_ / 3.0 + s * yaw_b3_ / 4.0)));
  out->yaw_rate = r0 + s * (yaw_b1_ + s * (yaw_b2_ + s * yaw_b3_));
  out->yaw_acc = (yaw_b1_ + s * (2.0 * yaw_b2_ + s * 3.0 * yaw_b3_)) / Tr;
}

FlatState ForwardArcPrimitive::Evaluate(double t_s) const {
  if (!(t_s >= 0.0)) return start_;  // also NaN
  FlatState out;
  if (t_s > duration_s_) {
    // Continue along the arc the polynomial ended on (continuous up to snap at T).
    const double dt = t_s - duration_s_;
    const double vx = command_.v_x_mps, w = command_.omega_radps;
    const double h = heading_end_ + w * dt;
    const double ch = std::cos(h), sh = std::sin(h);
    const Eigen::Vector2d d = UnicycleDisplacement(heading_end_, vx, w, dt);
    out.p_W = p_end_W_ + Eigen::Vector3d(d.x(), d.y(), command_.v_z_mps * dt);
    out.v_W = Eigen::Vector3d(vx * ch, vx * sh, command_.v_z_mps);
    out.a_W = Eigen::Vector3d(-vx * w * sh, vx * w * ch, 0.0);
    out.j_W = Eigen::Vector3d(-vx * w * w * ch, -vx * w * w * sh, 0.0);
    out.s_W = Eigen::Vector3d(vx * w * w * w * sh, -vx * w * w * w * ch, 0.0);
  } else {
    const double tau = t_s * inv_duration_;
    out.p_W = Horner(p_, tau);
    out.v_W = Horner(v_, tau);
    out.a_W = Horner(a_, tau);
    out.j_W = Horner(j_, tau);
    out.s_W = Horner(s_, tau);
  }
  EvaluateYaw(t_s, &out);
  return out;
}

Eigen::Vector3d ForwardArcPrimitive::Position(double t_s) const {
  if (!(t_s >= 0.0)) return start_.p_W;
  if (t_s > duration_s_) return Evaluate(t_s).p_W;
  return Horner(p_, t_s * inv_duration_);
}

void ForwardArcPrimitive::VelocityAndYaw(double t_s, Eigen::Vector3d* v_W, double* yaw) const {
  if (!(t_s >= 0.0) || t_s > duration_s_) {
    const FlatState s = Evaluate(t_s);
    *v_W = s.v_W;
    *yaw = s.yaw;
    return;
  }
  *v_W = Horner(v_, t_s * inv_duration_);
  FlatState s;
  EvaluateYaw(t_s, &s);
  *yaw = s.yaw;
}

ArcEnd ForwardArcPrimitive::ClosedFormArcEnd() const {
  return UnicycleArcEnd(start_.p_W, start_.yaw, command_, duration_s_);
}

double ForwardArcPrimitive::SpeedBound_mps() const {
  // |f(t)| <= max_grid |f| + (h/2) max |f'| for a grid of step h, applied to v, a and j in turn;
  // the last level bounds |snap| by Σ|s_k| (0 <= τ <= 1). Each level multiplies the loose
  // coefficient bound by h/2, so the result is rigorous and within a few percent of max |v|.
  double max_v = 0.0, max_a = 0.0, max_j = 0.0;
  for (int i = 0; i <= kSpeedBoundIntervals; ++i) {
    const double tau = static_cast<double>(i) / kSpeedBoundIntervals;
    max_v = std::max(max_v, Velocity(tau).squaredNorm());
    max_a = std::max(max_a, Acceleration(tau).squaredNorm());
    max_j = std::max(max_j, Jerk(tau).squaredNorm());
  }
  const double half_step_s = 0.5 * duration_s_ / kSpeedBoundIntervals;
  const double bound_j = std::sqrt(max_j) + half_step_s * CoefficientNormSum(s_);
  const double bound_a = std::sqrt(max_a) + half_step_s * bound_j;
  return std::sqrt(max_v) + half_step_s * bound_a;
}

double ForwardArcPrimitive::SampledPeakAcceleration_mps2(int samples) const {
  samples = std::max(samples, 1);
  double peak = 0.0;
  for (int i = 0; i <= samples; ++i) {
    peak = std::max(peak, Acceleration(static_cast<double>(i) / samples).squaredNorm());
  }
  return std::sqrt(peak);
}

double ForwardArcPrimitive::SampledPeakJerk_mps3(int samples) const {
  samples = std::max(samples, 1);
  double peak = 0.0;
  for (int i = 0; i <= samples; ++i) {
    peak = std::max(peak, Jerk(static_cast<double>(i) / samples).squaredNorm());
  }
  return std::sqrt(peak);
}

}  // namespace arcnav
