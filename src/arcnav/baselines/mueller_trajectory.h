#pragma once
// Mueller's computationally efficient motion primitive (Mueller, Hehn, D'Andrea, "A
// computationally efficient motion primitive for quadrocopter trajectory generation", IEEE
// T-RO 2015): per axis, the jerk-optimal polynomial from a full start state (p, v, a) to an
// end state whose position, velocity and acceleration are each fixed or free, over a fixed
// duration T. With
//
//   Δp = p_f − p0 − v0 T − a0 T²/2,   Δv = v_f − v0 − a0 T,   Δa = a_f − a0,
//
// the axis is  p(t) = α t⁵/120 + β t⁴/24 + γ t³/6 + a0 t²/2 + v0 t + p0, and (α, β, γ) are
// closed forms in (Δp, Δv, Δa, T) for each of the paper's eight fixed/free combinations (a
// free component's costate vanishes at T: free p ⇒ α = 0; free v ⇒ αT + β = 0; free a ⇒
// jerk(T) = 0). The cost is closed form too: ∫₀ᵀ jerk² dt = γ²T + βγT² + (β²/3 + αγ/3)T³ +
// αβT⁴/4 + α²T⁵/20 per axis (Mueller's J is this divided by T).
//
// RAPPIDS (Bucki et al. 2020) uses the fixed end state (p_f, 0, 0): the trajectory ends at
// rest, so the committed plan always ends in a hover.
//
// Yaw is not part of Mueller's primitive. This class adds the velocity-tracking rule the
// paper used for its comparison: yaw = atan2(v_y, v_x) while the horizontal speed is at
// least `yaw_min_speed_mps`; below it the last tracked heading is held (the start yaw until
// the speed first reaches the threshold), looked up at 65 uniform knots over [0, T].
//
// A trajectory is its coefficients, duration and yaw rule: building one costs a few closed
// forms, so planners may build many and keep one.

#include <optional>

#include <Eigen/Core>

#include "arcnav/common/flat_state.h"
#include "arcnav/primitives/trajectory.h"

namespace arcnav {

/// End state of a Mueller primitive: every component present is fixed, every absent one is
/// free (the optimizer chooses it).
struct MuellerEndState {
  std::optional<Eigen::Vector3d> p_W;  ///< end position [m]
  std::optional<Eigen::Vector3d> v_W;  ///< end velocity [m/s]
  std::optional<Eigen::Vector3d> a_W;  ///< end acceleration [m/s^2]
};

/// Per-axis optimal coefficients (α, β, γ) [m/s^5, m/s^4, m/s^3] for one end-state
/// combination; absent values are free. Pre-condition: T > 0.
struct MuellerAxisCoefficients {
  double alpha = 0.0;
  double beta = 0.0;
  double gamma = 0.0;
};
MuellerAxisCoefficients SolveMuellerAxis(double p0, double v0, double a0, std::optional<double> p_f,
                                         std::optional<double> v_f, std::optional<double> a_f,
                                         double T);

class MuellerTrajectory final : public Trajectory {
 public:
  /// Yaw rule parameters (velocity tracking).
  struct YawRule {
    double yaw_start = 0.0;  ///< heading held until the speed first reaches the threshold [rad]
    double yaw_min_speed_mps = 0.3;  ///< horizontal speed above which yaw tracks velocity [m/s]
  };

  /// A hover at `p_W` (duration 0).
  MuellerTrajectory() = default;

  /// The jerk-optimal trajectory from `start` (p, v, a used) to `end` over duration_s.
  /// Throws InputError unless duration_s > 0 and all inputs are finite.
  MuellerTrajectory(const FlatState& start, const MuellerEndState& end, double duration_s,
                    const YawRule& yaw);

  /// RAPPIDS' primitive: from `start` to rest at p_end_W (zero velocity and acceleration).
  static MuellerTrajectory ToRest(const FlatState& start, const Eigen::Vector3d& p_end_W,
                                  double duration_s, const YawRule& yaw);

  /// A trajectory that stays at rest at p_W with yaw (duration 0).
  static MuellerTrajectory Hold(const Eigen::Vector3d& p_W, double yaw);

  double duration_s() const override { return duration_s_; }

  /// The flat state at local time t_s, clamped to [0, T]; past T the end position, velocity
  /// and acceleration are held and jerk and snap are zero.
  FlatState Evaluate(double t_s) const override;

  /// Derivative `order` (0 = position ... 4 = snap) at t_s (not clamped) [m/s^order].
  Eigen::Vector3d Derivative(int order, double t_s) const;

  /// Position coefficients, ascending powers of t: p(t) = Σ_k coefficients().col(k) t^k.
  const Eigen::Matrix<double, 3, 6>& coefficients() const { return c_; }

  /// (α, β, γ) per axis as columns 0, 1, 2.
  Eigen::Matrix3d alpha_beta_gamma() const;

  /// ∫₀ᵀ ‖jerk‖² dt [m²/s⁵], closed form.
  double JerkCostIntegral() const;
  /// Mueller's cost J = (1/T) ∫₀ᵀ ‖jerk‖² dt [m²/s⁶]; 0 for a zero-duration trajectory.
  double MuellerCost() const;

  const YawRule& yaw_rule() const { return yaw_; }

 private:
  // The heading held at t_s when the speed is below the threshold: that of the last knot
  // t_k = k·T/64 ≤ t_s whose horizontal speed reached it, else the start yaw.
  double HeldYaw(double t_s) const;

  Eigen::Matrix<double, 3, 6> c_ = Eigen::Matrix<double, 3, 6>::Zero();
  double duration_s_ = 0.0;
  YawRule yaw_;
};

}  // namespace arcnav
