#include "arcnav/primitives/stop.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {

void StopLimits::Validate(const std::string& path) const {
  CheckPositive(path + ".max_decel_mps2", max_decel_mps2);
  CheckPositive(path + ".max_jerk_mps3", max_jerk_mps3);
  CheckPositive(path + ".min_duration_s", min_duration_s);
  CheckPositive(path + ".max_duration_s", max_duration_s);
  CheckPositive(path + ".yaw_ramp_s", yaw_ramp_s);
  if (max_duration_s < min_duration_s) {
    throw InputError(path + ".max_duration_s: must be >= min_duration_s (" +
                     std::to_string(min_duration_s) + "), got " + std::to_string(max_duration_s));
  }
}

double EffectiveLimit(double limit, double start_value) {
  return std::max(limit, kStopStartMargin * start_value) * (1.0 + 1e-9);
}

double StopDurationClosedForm(double speed_mps, const StopLimits& limits) {
  const double v0 = std::abs(speed_mps);
  return std::max({limits.min_duration_s, kStopDecelFactor * v0 / limits.max_decel_mps2,
                   std::sqrt(kStopJerkFactor * v0 / limits.max_jerk_mps3)});
}

ForwardArcPrimitive MakeStopPrimitive(const FlatState& start, const StopLimits& limits,
                                      StopReport* report) {
  ARCNAV_THROW_UNLESS(start.AllFinite(), "MakeStopPrimitive: start state must be finite");
  const bool limits_ok =
      limits.max_decel_mps2 > 0 && limits.max_jerk_mps3 > 0 && limits.min_duration_s > 0 &&
      limits.max_duration_s >= limits.min_duration_s && std::isfinite(limits.max_duration_s) &&
      limits.yaw_ramp_s > 0 &&
      std::isfinite(limits.max_decel_mps2 + limits.max_jerk_mps3 + limits.yaw_ramp_s);
  if (!limits_ok) limits.Validate();  // throws, naming the key (cheap check first: hot path)
  const ArcCommand rest{0.0, 0.0, 0.0};
  const double decel_limit = EffectiveLimit(limits.max_decel_mps2, start.a_W.norm());
  const double jerk_limit = EffectiveLimit(limits.max_jerk_mps3, start.j_W.norm());

  const double closed_form =
      std::min(StopDurationClosedForm(start.v_W.norm(), limits), limits.max_duration_s);
  // Peaks fall with T for the speed term (1/T) but grow for start jerk (T) and snap (T²)
  // terms, so scan T upwards and keep the first within limits, else the least violating.
  double T = closed_form;
  int lengthenings = 0;
  double best_T = T, best_ratio = std::numeric_limits<double>::infinity();
  double best_a = 0.0, best_j = 0.0;
  int best_lengthenings = 0;
  while (true) {
    ForwardArcPrimitive stop(start, rest, T, limits.yaw_ramp_s);
    const double peak_a = stop.SampledPeakAcceleration_mps2(kStopCheckIntervals);
    const double peak_j = stop.SampledPeakJerk_mps3(kStopCheckIntervals);
    const double ratio = std::max(peak_a / decel_limit, peak_j / jerk_limit);
    if (ratio <= 1.0) {
      if (report != nullptr) {
        *report = {closed_form, T, peak_a, peak_j, lengthenings, true};
      }
      return stop;
    }
    if (ratio < best_ratio) {
      best_ratio = ratio;
      best_T = T;
      best_a = peak_a;
      best_j = peak_j;
      best_lengthenings = lengthenings;
    }
    if (T >= limits.max_duration_s) break;
    T = std::min(T * kStopGrowth, limits.max_duration_s);
    ++lengthenings;
  }
  if (report != nullptr) {
    *report = {closed_form, best_T, best_a, best_j, best_lengthenings, false};
  }
  return ForwardArcPrimitive(start, rest, best_T, limits.yaw_ramp_s);
}

}  // namespace arcnav
