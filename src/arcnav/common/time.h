#pragma once
// Simulation and sensor time. The clock is a monotonic count of integer nanoseconds
// (`TimeNs`, signed, so differences never wrap as NanoMap's uint32 nanoseconds did).
// Trajectories are evaluated in double seconds; convert at the boundary with these.

#include <cmath>
#include <cstdint>

namespace arcnav {

/// Nanoseconds on the monotonic simulation (or sensor) clock.
using TimeNs = std::int64_t;

constexpr TimeNs kNsPerSecond = 1'000'000'000;

/// Seconds as a double. Exact for |t| below 2^53 ns (104 days).
constexpr double ToSeconds(TimeNs t_ns) { return static_cast<double>(t_ns) * 1e-9; }

/// Nearest integer nanosecond of a time in seconds.
inline TimeNs FromSeconds(double t_s) { return static_cast<TimeNs>(std::llround(t_s * 1e9)); }

}  // namespace arcnav
