#pragma once
// Forward-arc motion primitives (the paper §III-A, after Yang et al. 2017/2019; DESIGN §3).
//
// A command u = (v_x, v_z, ω) names a unicycle arc: forward speed v_x along the heading,
// climb rate v_z, turn rate ω. The executed primitive is not the bare arc: in the heading
// frame H (W rotated about z by the start yaw ψ0), each axis of the *velocity* is a 7th-order
// polynomial over [0, T] whose value and first three derivatives match
//   - at t = 0 the start reference (velocity, acceleration, jerk, snap), and
//   - at t = T the arc's: v_x(cos ωT, sin ωT), v_xω(−sin ωT, cos ωT), −v_xω²(cos ωT, sin ωT),
//     v_xω³(sin ωT, −cos ωT); vertically v_z with zero higher derivatives.
// Position is the integral (8th degree). Where one primitive follows another at a seam the
// reference is therefore continuous up to snap. The polynomial's end point can miss the
// closed-form arc end by metres (from hover, say): collision checks must sample the
// polynomial (Evaluate / Position), never the closed-form arc (UnicycleArcEnd).
//
// Yaw follows its own ramp: over yaw_ramp_s (default 0.3 s, as Yang; shortened to T when T is
// shorter) the yaw rate goes from the start yaw rate and yaw acceleration to ω with zero yaw
// acceleration (a cubic in yaw rate, so yaw, yaw rate and yaw acceleration are continuous),
// then stays at ω.
//
// Past T the primitive continues along the unicycle arc it ended on (speed v_x, turn rate ω,
// climb v_z), which is continuous up to snap at T; for the stopping command (0, 0, 0) this is
// "at rest forever". Before 0 it returns the start state.
//
// Every quantity is well defined as ω → 0 (the velocity polynomial has no 1/ω; the arc
// positions use the sin φ/φ, (1 − cos φ)/φ forms with series for |φ| < 1e-4).

#include <array>

#include <Eigen/Core>

#include "arcnav/common/flat_state.h"
#include "arcnav/primitives/trajectory.h"

namespace arcnav {

/// Command of a forward arc: forward speed along the heading [m/s], vertical speed [m/s] (W z,
/// up), yaw/turn rate about W z [rad/s] (positive: counter-clockwise seen from above, left).
struct ArcCommand {
  double v_x_mps = 0.0;
  double v_z_mps = 0.0;
  double omega_radps = 0.0;
};

/// Default duration of the yaw-rate ramp [s] (Yang et al. use 0.3 s).
inline constexpr double kDefaultYawRampS = 0.3;

/// End of the bare unicycle arc (closed form) started at p_W with heading `yaw`.
struct ArcEnd {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();  ///< end position [m]
  double yaw = 0.0;                               ///< end heading yaw + ωT [rad]
};

/// The closed-form unicycle arc end (DESIGN §3) after `duration_s` (any sign of ω; stable as
/// ω → 0). For pictures and tests only: the executed primitive is the polynomial.
ArcEnd UnicycleArcEnd(const Eigen::Vector3d& p_W, double yaw, const ArcCommand& command,
                      double duration_s);

/// The horizontal displacement of a unicycle arc of speed `speed_mps` and turn rate
/// `omega_radps` over `duration_s` from heading `yaw`, in W [m] (z = 0). Stable as ω → 0.
Eigen::Vector2d UnicycleDisplacement(double yaw, double speed_mps, double omega_radps,
                                     double duration_s);

/// A forward-arc primitive, evaluable for the whole flat state. Construction costs one 8×8
/// by 8×3 product (the boundary inverse is a constant computed once); Evaluate does not
/// allocate (precomputed world-frame coefficients, Horner).
class ForwardArcPrimitive final : public Trajectory {
 public:
  /// Pre-conditions (throw InputError): `start` finite, command finite, duration_s > 0 and
  /// finite, yaw_ramp_s > 0 and finite.
  ForwardArcPrimitive(const FlatState& start, const ArcCommand& command, double duration_s,
                      double yaw_ramp_s = kDefaultYawRampS);

  double duration_s() const override { return duration_s_; }
  const ArcCommand& command() const { return command_; }
  const FlatState& start() const { return start_; }

  /// The full flat state at local time t_s (see the file comment for t < 0 and t > T).
  FlatState Evaluate(double t_s) const override;

  /// Position only, cheaper than Evaluate (for collision sampling).
  Eigen::Vector3d Position(double t_s) const;

  /// Evaluate(t_s)'s velocity and yaw, to the bit, for a fifth of its cost (for limit checks).
  void VelocityAndYaw(double t_s, Eigen::Vector3d* v_W, double* yaw) const;

  /// The end of the bare unicycle arc from the start position and yaw (for pictures/tests).
  ArcEnd ClosedFormArcEnd() const;

  /// A rigorous upper bound on the speed |v| over [0, T] [m/s]: grid maxima of |v|, |a|, |j|
  /// on 33 points, each corrected by half the grid step times a bound on the next derivative.
  /// Typically within a few percent of the true maximum. Costs ~0.5 µs.
  double SpeedBound_mps() const;

  /// Peak |a| and |j| over [0, T], sampled at `samples` + 1 evenly spaced times.
  double SampledPeakAcceleration_mps2(int samples) const;
  double SampledPeakJerk_mps3(int samples) const;

 private:
  Eigen::Vector3d Velocity(double tau) const;
  Eigen::Vector3d Acceleration(double tau) const;
  Eigen::Vector3d Jerk(double tau) const;
  void EvaluateYaw(double t_s, FlatState* out) const;

  FlatState start_;
  ArcCommand command_;
  double duration_s_;
  double inv_duration_;
  double yaw_ramp_s_;
  // Polynomials in normalized time τ = t/T, world frame, coefficient k multiplies τ^k, with
  // the time scaling folded in: p(t) = Σ p_[k] τ^k, v = Σ v_[k] τ^k, a = Σ a_[k] τ^k, ...
  std::array<Eigen::Vector3d, 9> p_;
  std::array<Eigen::Vector3d, 8> v_;
  std::array<Eigen::Vector3d, 7> a_;
  std::array<Eigen::Vector3d, 6> j_;
  std::array<Eigen::Vector3d, 5> s_;
  // Yaw-rate ramp r(σ) = r0 + b1 σ + b2 σ² + b3 σ³, σ = t/yaw_ramp_s.
  double yaw_b1_ = 0.0, yaw_b2_ = 0.0, yaw_b3_ = 0.0;
  double yaw_at_ramp_end_ = 0.0;
  // State at T, where the arc continuation starts.
  Eigen::Vector3d p_end_W_;
  double heading_end_ = 0.0;  ///< ψ0 + ωT: heading of the arc velocity at T
  double yaw_end_ = 0.0;
};

}  // namespace arcnav
