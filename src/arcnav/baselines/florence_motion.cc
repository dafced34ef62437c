#include "arcnav/baselines/florence_motion.h"

#include <algorithm>
#include <cmath>

#include "arcnav/common/check.h"

namespace arcnav {
namespace {

double HorizontalNorm(const Eigen::Vector3d& x) { return std::hypot(x.x(), x.y()); }

}  // namespace

FlorenceMotion FlorenceMotion::Hold(const Eigen::Vector3d& p_W, double yaw) {
  ARCNAV_THROW_UNLESS(p_W.allFinite() && std::isfinite(yaw),
                      "FlorenceMotion::Hold: non-finite input");
  FlorenceMotion m;
  m.pieces_.push_back(
      {0.0, p_W, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()});
  m.yaw0_ = yaw;
  m.t_sat_s_ = 0.0;
  return m;
}

void FlorenceMotion::AddPiece(double t0_s, const Eigen::Vector3d& jerk) {
  Piece p = StateAt(t0_s);
  p.t0_s = t0_s;
  p.j = jerk;
  pieces_.push_back(p);
}

FlorenceMotion::Piece FlorenceMotion::StateAt(double t_s) const {
  std::size_t i = pieces_.size() - 1;
  while (i > 0 && pieces_[i].t0_s > t_s) --i;
  const Piece& s = pieces_[i];
  const double dt = std::max(0.0, t_s - s.t0_s);
  Piece out;
  out.t0_s = t_s;
  out.p = s.p + dt * (s.v + dt * (0.5 * s.a + dt * s.j / 6.0));
  out.v = s.v + dt * (s.a + 0.5 * dt * s.j);
  out.a = s.a + dt * s.j;
  out.j = s.j;
  return out;
}

FlorenceMotion FlorenceMotion::Acceleration(const FlatState& start, const Eigen::Vector3d& a_cmd_W,
                                            const FlorenceMotionParams& params) {
  ARCNAV_THROW_UNLESS(start.AllFinite() && a_cmd_W.allFinite(),
                      "FlorenceMotion::Acceleration: non-finite input");
  ARCNAV_THROW_UNLESS(
      params.ramp_s > 0.0 && params.horizon_s > 0.0 && params.speed_limit_mps > 0.0 &&
          std::isfinite(params.yaw_min_speed_mps) && params.yaw_min_speed_mps >= 0.0,
      "FlorenceMotion::Acceleration: ramp_s, horizon_s, speed_limit_mps must be > 0");
  const double tau = params.ramp_s;
  const double v_lim = params.speed_limit_mps;
  FlorenceMotion m;
  m.a_cmd_W_ = a_cmd_W;
  m.yaw0_ = start.yaw;
  m.yaw_min_speed_mps_ = params.yaw_min_speed_mps;
  m.duration_s_ = params.horizon_s;
  const Eigen::Vector3d j1 = (a_cmd_W - start.a_W) / tau;
  m.pieces_.push_back({0.0, start.p_W, start.v_W, start.a_W, j1});
  m.AddPiece(tau, Eigen::Vector3d::Zero());

  // Horizontal speed left after ramping the acceleration out over τ from time t, minus the limit.
  auto excess = [&](double t) {
    const Piece s = m.StateAt(t);
    return HorizontalNorm(s.v + 0.5 * tau * s.a) - v_lim;
  };
  double t_sat = std::numeric_limits<double>::infinity();
  // During the ramp the excess is a quartic's root: scan, then bisect the first upward crossing.
  constexpr int kSteps = 40;
  double prev_t = 0.0, prev_g = excess(0.0);
  if (prev_g >= 0.0 && excess(1e-6 * tau) > prev_g) t_sat = 0.0;
  for (int k = 1; k <= kSteps && !std::isfinite(t_sat); ++k) {
    const double t = tau * k / kSteps;
    const double g = excess(t);
    if (g >= 0.0 && g > prev_g) {
      if (prev_g >= 0.0) {
        t_sat = prev_t;
      } else {
        double lo = prev_t, hi = t;
        for (int it = 0; it < 60; ++it) {
          const double mid = 0.5 * (lo + hi);
          (excess(mid) >= 0.0 ? hi : lo) = mid;
        }
        t_sat = hi;
      }
    }
    prev_t = t;
    prev_g = g;
  }
  if (!std::isfinite(t_sat)) {
    // Constant acceleration: q(s) = q0 + a·s (horizontal) with s = t − τ; |q| is convex in s.
    const Piece s0 = m.StateAt(tau);
    const Eigen::Vector2d q0 = (s0.v + 0.5 * tau * a_cmd_W).head<2>();
    const Eigen::Vector2d a = a_cmd_W.head<2>();
    const double A = a.squaredNorm();
    if (A > 1e-18) {
      const double B = q0.dot(a), C = q0.squaredNorm() - v_lim * v_lim;
      const double disc = B * B - A * C;
      const double s = disc >= 0.0 ? (-B + std::sqrt(disc)) / A : -B / A;
      t_sat = tau + std::max(0.0, s);
    }
  }
  if (std::isfinite(t_sat)) {
    m.t_sat_s_ = t_sat;
    m.pieces_.resize(t_sat < tau ? 1 : 2);
    const Piece s = m.StateAt(t_sat);
    // Normally the ramp-down takes τ and ends exactly at the limit. When the start is already
    // at or over it (replanning mid-ramp-down), a full τ would overshoot and every round would
    // add to it: ramp down faster, in the time that ends at the limit (at least 0.1·τ).
    double tau_down = tau;
    if (excess(t_sat) > 1e-12) {
      const Eigen::Vector2d v = s.v.head<2>(), a = s.a.head<2>();
      const double A = a.squaredNorm(), B = v.dot(a), C = v.squaredNorm() - v_lim * v_lim;
      const double disc = B * B - A * C;
      double x = 0.0;  // half the ramp-down time
      if (A > 1e-18 && disc >= 0.0) x = (-B + std::sqrt(disc)) / A;
      tau_down = std::clamp(2.0 * x, 0.1 * tau, tau);
    }
    m.AddPiece(t_sat, -s.a / tau_down);
    m.AddPiece(t_sat + tau_down, Eigen::Vector3d::Zero());
  }
  return m;
}

FlorenceMotion FlorenceMotion::Stop(const FlatState& start, double decel_mps2, double ramp_s,
                                    double yaw_min_speed_mps) {
  ARCNAV_THROW_UNLESS(start.AllFinite(), "FlorenceMotion::Stop: non-finite start");
  ARCNAV_THROW_UNLESS(
      decel_mps2 > 0.0 && ramp_s > 0.0 && std::isfinite(decel_mps2) && std::isfinite(ramp_s),
      "FlorenceMotion::Stop: decel_mps2 and ramp_s must be finite and > 0");
  const double tau = ramp_s;
  FlorenceMotion m;
  m.yaw0_ = start.yaw;
  m.yaw_min_speed_mps_ = yaw_min_speed_mps;
  const Eigen::Vector3d w = start.v_W + 0.5 * tau * start.a_W;
  double t_hold = w.norm() / decel_mps2;  // from 0 to the start of the ramp-down
  Eigen::Vector3d a_brake =
      w.norm() > 0.0 ? Eigen::Vector3d(-decel_mps2 * w.normalized()) : Eigen::Vector3d::Zero();
  if (t_hold < tau) {
    t_hold = tau;
    a_brake = -w / tau;
  }
  // End velocity: w + a_brake·t_hold = 0 (the ramps contribute (a0 + a_brake)τ/2 and a_brake·τ/2).
  m.a_cmd_W_ = a_brake;
  m.pieces_.push_back({0.0, start.p_W, start.v_W, start.a_W, (a_brake - start.a_W) / tau});
  m.AddPiece(tau, Eigen::Vector3d::Zero());
  if (t_hold > tau)
    m.AddPiece(t_hold, -a_brake / tau);
  else
    m.pieces_.back().j = -a_brake / tau;
  m.AddPiece(t_hold + tau, Eigen::Vector3d::Zero());
  // Remove the rounding residue so that the end is exactly at rest.
  m.pieces_.back().v.setZero();
  m.pieces_.back().a.setZero();
  m.t_sat_s_ = t_hold;
  m.duration_s_ = t_hold + tau;
  return m;
}

std::vector<double> FlorenceMotion::PieceStarts_s() const {
  std::vector<double> t;
  for (const Piece& p : pieces_) t.push_back(p.t0_s);
  return t;
}

FlatState FlorenceMotion::Evaluate(double t_s) const {
  const Piece s = StateAt(std::max(0.0, t_s));
  FlatState out;
  out.p_W = s.p;
  out.v_W = s.v;
  out.a_W = s.a;
  out.j_W = t_s < 0.0 ? Eigen::Vector3d::Zero() : s.j;
  const double speed2 = s.v.head<2>().squaredNorm();
  if (speed2 >= yaw_min_speed_mps_ * yaw_min_speed_mps_ && speed2 > 0.0) {
    out.yaw = std::atan2(s.v.y(), s.v.x());
    // d/dt atan2(v_y, v_x) = (v × a)_z / |v|², and its derivative.
    const double c = s.v.x() * s.a.y() - s.v.y() * s.a.x();
    const double dc = s.v.x() * out.j_W.y() - s.v.y() * out.j_W.x();
    const double ds = 2.0 * s.v.head<2>().dot(s.a.head<2>());
    out.yaw_rate = c / speed2;
    out.yaw_acc = (dc * speed2 - c * ds) / (speed2 * speed2);
  } else {
    out.yaw = yaw0_;
  }
  return out;
}

}  // namespace arcnav
