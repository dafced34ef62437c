#include "arcnav/baselines/mueller_trajectory.h"

#include <algorithm>
#include <cmath>

#include "arcnav/common/check.h"

namespace arcnav {
namespace {

constexpr int kYawKnots = 65;

// Factorial-weighted derivative of t^k: d^order/dt^order t^k = k!/(k−order)! t^(k−order).
double FallingFactorial(int k, int order) {
  double r = 1.0;
  for (int i = 0; i < order; ++i) r *= (k - i);
  return r;
}

}  // namespace

MuellerAxisCoefficients SolveMuellerAxis(double p0, double v0, double a0, std::optional<double> p_f,
                                         std::optional<double> v_f, std::optional<double> a_f,
                                         double T) {
  ARCNAV_THROW_UNLESS(T > 0.0 && std::isfinite(T),
                      "Mueller primitive: duration must be > 0, got " << T);
  const double T2 = T * T, T3 = T2 * T, T4 = T3 * T, T5 = T4 * T;
  const double dp = p_f ? *p_f - p0 - v0 * T - 0.5 * a0 * T2 : 0.0;
  const double dv = v_f ? *v_f - v0 - a0 * T : 0.0;
  const double da = a_f ? *a_f - a0 : 0.0;
  MuellerAxisCoefficients k;
  if (p_f && v_f && a_f) {
    k.alpha = (720.0 * dp - 360.0 * T * dv + 60.0 * T2 * da) / T5;
    k.beta = (-360.0 * T * dp + 168.0 * T2 * dv - 24.0 * T3 * da) / T5;
    k.gamma = (60.0 * T2 * dp - 24.0 * T3 * dv + 3.0 * T4 * da) / T5;
  } else if (p_f && v_f) {  // free a
    k.alpha = (320.0 * dp - 120.0 * T * dv) / T5;
    k.beta = (-200.0 * dp + 72.0 * T * dv) / T4;
    k.gamma = (40.0 * dp - 12.0 * T * dv) / T3;
  } else if (p_f && a_f) {  // free v
    k.alpha = (90.0 * dp - 15.0 * T2 * da) / (2.0 * T5);
    k.beta = (-90.0 * dp + 15.0 * T2 * da) / (2.0 * T4);
    k.gamma = (30.0 * dp - 3.0 * T2 * da) / (2.0 * T3);
  } else if (p_f) {  // free v, a
    k.alpha = 20.0 * dp / T5;
    k.beta = -20.0 * dp / T4;
    k.gamma = 10.0 * dp / T3;
  } else if (v_f && a_f) {  // free p
    k.beta = (-12.0 * dv + 6.0 * T * da) / T3;
    k.gamma = (6.0 * T * dv - 2.0 * T2 * da) / T3;
  } else if (v_f) {  // free p, a
    k.beta = -3.0 * dv / T3;
    k.gamma = 3.0 * dv / T2;
  } else if (a_f) {  // free p, v
    k.gamma = da / T;
  }
  return k;
}

MuellerTrajectory::MuellerTrajectory(const FlatState& start, const MuellerEndState& end,
                                     double duration_s, const YawRule& yaw)
    : duration_s_(duration_s), yaw_(yaw) {
  ARCNAV_THROW_UNLESS(duration_s > 0.0 && std::isfinite(duration_s),
                      "MuellerTrajectory: duration_s must be > 0, got " << duration_s);
  ARCNAV_THROW_UNLESS(start.p_W.allFinite() && start.v_W.allFinite() && start.a_W.allFinite(),
                      "MuellerTrajectory: start state must be finite");
  ARCNAV_THROW_UNLESS((!end.p_W || end.p_W->allFinite()) && (!end.v_W || end.v_W->allFinite()) &&
                          (!end.a_W || end.a_W->allFinite()),
                      "MuellerTrajectory: end state must be finite");
  ARCNAV_THROW_UNLESS(std::isfinite(yaw.yaw_start) && yaw.yaw_min_speed_mps >= 0.0,
                      "MuellerTrajectory: bad yaw rule");
  for (int i = 0; i < 3; ++i) {
    auto comp = [i](const std::optional<Eigen::Vector3d>& v) -> std::optional<double> {
      if (!v) return std::nullopt;
      return (*v)[i];
    };
    const MuellerAxisCoefficients k =
        SolveMuellerAxis(start.p_W[i], start.v_W[i], start.a_W[i], comp(end.p_W), comp(end.v_W),
                         comp(end.a_W), duration_s);
    c_(i, 0) = start.p_W[i];
    c_(i, 1) = start.v_W[i];
    c_(i, 2) = 0.5 * start.a_W[i];
    c_(i, 3) = k.gamma / 6.0;
    c_(i, 4) = k.beta / 24.0;
    c_(i, 5) = k.alpha / 120.0;
  }
}

MuellerTrajectory MuellerTrajectory::ToRest(const FlatState& start, const Eigen::Vector3d& p_end_W,
                                            double duration_s, const YawRule& yaw) {
  MuellerEndState end;
  end.p_W = p_end_W;
  end.v_W = Eigen::Vector3d::Zero();
  end.a_W = Eigen::Vector3d::Zero();
  return MuellerTrajectory(start, end, duration_s, yaw);
}

MuellerTrajectory MuellerTrajectory::Hold(const Eigen::Vector3d& p_W, double yaw) {
  ARCNAV_THROW_UNLESS(p_W.allFinite() && std::isfinite(yaw),
                      "MuellerTrajectory::Hold: non-finite input");
  MuellerTrajectory t;
  t.c_.col(0) = p_W;
  t.yaw_.yaw_start = yaw;
  return t;
}

Eigen::Vector3d MuellerTrajectory::Derivative(int order, double t) const {
  Eigen::Vector3d r = Eigen::Vector3d::Zero();
  for (int k = 5; k >= order; --k) {
    r = r * t + c_.col(k) * FallingFactorial(k, order);
  }
  return r;
}

Eigen::Matrix3d MuellerTrajectory::alpha_beta_gamma() const {
  Eigen::Matrix3d m;
  m.col(0) = 120.0 * c_.col(5);
  m.col(1) = 24.0 * c_.col(4);
  m.col(2) = 6.0 * c_.col(3);
  return m;
}

double MuellerTrajectory::JerkCostIntegral() const {
  const double T = duration_s_;
  const Eigen::Matrix3d abg = alpha_beta_gamma();
  double J = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double a = abg(i, 0), b = abg(i, 1), g = abg(i, 2);
    J += g * g * T + b * g * T * T + (b * b + a * g) * T * T * T / 3.0 +
         a * b * std::pow(T, 4) / 4.0 + a * a * std::pow(T, 5) / 20.0;
  }
  return J;
}

double MuellerTrajectory::MuellerCost() const {
  return duration_s_ > 0.0 ? JerkCostIntegral() / duration_s_ : 0.0;
}

// The held heading at t: the velocity's heading at the last knot t_k = k·T/(N−1) ≤ t where the
// horizontal speed reached the threshold, else the start yaw. Computed on demand, walking the
// knots back from t, rather than tabulated when the trajectory is built: planners build many
// trajectories they never evaluate (RAPPIDS checks tens per round and commits one), and the
// held heading is only needed where the speed is below the threshold.
double MuellerTrajectory::HeldYaw(double t) const {
  if (duration_s_ <= 0.0) return yaw_.yaw_start;
  const double s = std::clamp(t / duration_s_, 0.0, 1.0) * (kYawKnots - 1);
  for (int k = static_cast<int>(std::floor(s)); k >= 0; --k) {
    const Eigen::Vector3d v = Derivative(1, duration_s_ * k / (kYawKnots - 1));
    if (std::hypot(v.x(), v.y()) >= yaw_.yaw_min_speed_mps && v.head<2>().norm() > 0.0) {
      return std::atan2(v.y(), v.x());
    }
  }
  return yaw_.yaw_start;
}

FlatState MuellerTrajectory::Evaluate(double t_s) const {
  const bool past_end = t_s > duration_s_;
  const double t = std::clamp(t_s, 0.0, duration_s_);
  FlatState s;
  s.p_W = Derivative(0, t);
  s.v_W = Derivative(1, t);
  s.a_W = Derivative(2, t);
  if (!past_end) {
    s.j_W = Derivative(3, t);
    s.s_W = Derivative(4, t);
  }
  const double vx = s.v_W.x(), vy = s.v_W.y();
  const double speed2 = vx * vx + vy * vy;
  if (duration_s_ > 0.0 && std::sqrt(speed2) >= yaw_.yaw_min_speed_mps && speed2 > 0.0) {
    s.yaw = std::atan2(vy, vx);
    if (!past_end) {
      const double ax = s.a_W.x(), ay = s.a_W.y();
      const double jx = s.j_W.x(), jy = s.j_W.y();
      const double num = vx * ay - vy * ax;
      const double num_dot = vx * jy - vy * jx;
      const double den_dot = 2.0 * (vx * ax + vy * ay);
      s.yaw_rate = num / speed2;
      s.yaw_acc = (num_dot * speed2 - num * den_dot) / (speed2 * speed2);
    }
  } else {
    s.yaw = HeldYaw(t);
  }
  return s;
}

}  // namespace arcnav
