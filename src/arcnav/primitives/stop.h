#pragma once
// The stopping primitive (the paper §III-A; DESIGN §3): a forward-arc primitive with command
// (0, 0, 0), so it ends at rest (v, a, j, snap = 0) and its yaw rate ramps to zero, over a
// duration T_s long enough that its deceleration and jerk stay under limits.
//
// From straight flight at speed v0 (zero a, j, snap) the velocity is v0·(1 − s(t/T_s)),
// s(τ) = 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷, with peak deceleration (35/16)·v0/T_s, peak jerk
// kStopJerkFactor·v0/T_s² and stopping distance v0·T_s/2. So the closed-form duration is
//   T_s = max(min_duration_s, (35/16)·v0/a_max, sqrt(kStopJerkFactor·v0/j_max)).
// From any other start state (turning, accelerating) the peaks are checked on a grid and T_s
// is lengthened (×kStopGrowth) until they are within the limits; when no duration up to
// max_duration_s is, the least-violating one is used and the report says within_limits = false
// (the stop still ends at rest). Longer is not always gentler: the terms from the start's jerk
// and snap grow with T_s (∝ T_s and T_s²), only the speed term falls (∝ 1/T_s).
// A start whose own |a| or |j| exceeds a limit cannot be brought under it at t = 0 (nor,
// when its jerk points the same way, just after): the limit checked is
// EffectiveLimit(limit, start value) = max(limit, kStopStartMargin·start value).

#include <string>

#include "arcnav/primitives/forward_arc.h"

namespace arcnav {

/// max over τ ∈ [0, 1] of |s''(τ)| = 420 τ²(1 − τ)²|1 − 2τ| (peak jerk per v0/T_s²).
inline constexpr double kStopJerkFactor = 7.51318840439161;
/// max over τ of s'(τ) = 140 τ³(1 − τ)³ (peak deceleration per v0/T_s).
inline constexpr double kStopDecelFactor = 35.0 / 16.0;

/// Limits that choose the stopping duration. Defaults suit a 2.8 kg quadrotor with
/// thrust-to-weight 2–3 (0.5 g braking, gentle jerk).
struct StopLimits {
  double max_decel_mps2 = 5.0;           ///< bound on |a| (3-D norm) over the stop [m/s^2], > 0
  double max_jerk_mps3 = 20.0;           ///< bound on |j| (3-D norm) over the stop [m/s^3], > 0
  double min_duration_s = 0.5;           ///< shortest stop [s], > 0 (also lets the yaw rate settle)
  double max_duration_s = 10.0;          ///< longest stop the lengthening may reach [s], >= min
  double yaw_ramp_s = kDefaultYawRampS;  ///< yaw-rate ramp to zero [s], > 0

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("max_decel_mps2", &max_decel_mps2);
    a->Visit("max_jerk_mps3", &max_jerk_mps3);
    a->Visit("min_duration_s", &min_duration_s);
    a->Visit("max_duration_s", &max_duration_s);
    a->Visit("yaw_ramp_s", &yaw_ramp_s);
  }
  /// Throws InputError naming `path`.key on a bad value.
  void Validate(const std::string& path = "stop") const;
};

/// What MakeStopPrimitive found.
struct StopReport {
  double closed_form_duration_s = 0.0;  ///< T_s from the straight-flight formulas
  double duration_s = 0.0;              ///< T_s used (>= closed form)
  double peak_decel_mps2 = 0.0;         ///< sampled peak |a|
  double peak_jerk_mps3 = 0.0;          ///< sampled peak |j|
  int lengthenings = 0;                 ///< times T_s was grown
  bool within_limits = false;           ///< peaks within the (effective) limits
};

/// A start within this factor of a limit relaxes it (see the file comment).
inline constexpr double kStopStartMargin = 1.05;
/// max(limit, kStopStartMargin·start_value), the bound MakeStopPrimitive checks.
double EffectiveLimit(double limit, double start_value);

/// Number of grid intervals on which the stop's peaks are checked.
inline constexpr int kStopCheckIntervals = 64;
/// Factor by which T_s grows while a peak exceeds its limit.
inline constexpr double kStopGrowth = 1.15;

/// The closed-form stopping duration for speed v0 [m/s] (see the file comment).
double StopDurationClosedForm(double speed_mps, const StopLimits& limits);

/// The stopping primitive from `start` (finite; throws InputError otherwise). Limits must be
/// valid (Validate() is called).
ForwardArcPrimitive MakeStopPrimitive(const FlatState& start, const StopLimits& limits,
                                      StopReport* report = nullptr);

}  // namespace arcnav
