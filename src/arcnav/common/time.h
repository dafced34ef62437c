#pragma once
// Simulation and sensor time. The clock is a monotonic count of integer nanoseconds
// (`TimeNs`, signed, so differences never wrap as NanoMap's uint32 nanoseconds did).
// Trajectories are evaluated in double seconds; convert at the boundary with these.

#include <cmath>
#include <cstdint>

#include "arcnav/common/check.h"

namespace arcnav {

/// Nanoseconds on the monotonic simulation (or sensor) clock.
using TimeNs = std::int64_t;

constexpr TimeNs kNsPerSecond = 1'000'000'000;

/// Seconds as a double. Exact for |t| below 2^53 ns (104 days).
constexpr double ToSeconds(TimeNs t_ns) { return static_cast<double>(t_ns) * 1e-9; }

/// The largest |t| in seconds FromSeconds accepts: 2^63 ns is 9.22e9 s (292 years); below
/// this bound the nearest nanosecond always fits in TimeNs.
constexpr double kMaxClockSeconds = 9.2e9;

/// Nearest integer nanosecond of a time in seconds. Throws InputError for a NaN, an infinity
/// or |t_s| > kMaxClockSeconds: llround of such a value has no representable result (it used
/// to come back as a garbage count, e.g. a 1e13 s time limit read as 0 s).
inline TimeNs FromSeconds(double t_s) {
  ARCNAV_THROW_UNLESS(std::isfinite(t_s) && std::abs(t_s) <= kMaxClockSeconds,
                      "time " << t_s
                              << " s is outside the nanosecond clock's range (finite, |t| <= "
                              << kMaxClockSeconds << " s)");
  return static_cast<TimeNs>(std::llround(t_s * 1e9));
}

}  // namespace arcnav
