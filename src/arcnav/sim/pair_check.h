#pragma once
// Checks of a flight's inputs before it is flown. A start inside a wall used to be flown and
// reported as the planner's collision at 0.001 s; a goal 1e6 m away gave a time limit of
// 1e6 s of simulated time (the trajectory recorded at 100 Hz all along), one at 1e13 m
// overflowed the clock. All of these are input errors (InputError naming the pair and the
// key), never outcomes: a campaign records them as "outcome": "error".

#include <string>

#include "arcnav/scene/scene_registry.h"
#include "arcnav/sim/trial.h"

namespace arcnav {

/// The longest time limit a trial may be given [s of simulated time]: one hour, 29 times the
/// longest default limit of the shipped campaigns (a 70 m forest pair at 2 m/s: 125 s). The
/// trajectory is recorded for the whole flight at trial.record_rate_hz, so the cap also bounds
/// a trial's memory (at 100 Hz: 360 000 samples, about 50 MB).
constexpr double kMaxTrialTimeLimitS = 3600.0;

/// The timing keys of the trial section on their own, before any scene exists:
/// timeout_base_s and timeout_factor finite, timeout_base_s <= kMaxTrialTimeLimitS. Throws
/// InputError naming `path`.timeout_base_s.
void CheckTrialTimeOptions(const TrialOptions& options, const std::string& path = "trial");

/// TrialOptions::TimeLimit_s for a flight of `distance_m` (start to goal) at `speed_mps`, or
/// InputError naming `what`, the keys that make it up and the cap when it exceeds
/// kMaxTrialTimeLimitS (or is not finite).
double CheckedTimeLimit_s(const TrialOptions& options, double distance_m, double speed_mps,
                          const std::string& what);

/// Checks a start–goal pair in its built scene before it is flown; throws InputError naming
/// `what` (e.g. "scene 'cave1' pair 3") and the point:
///  1. the time limit (CheckedTimeLimit_s);
///  2. clearance: start and goal farther than the vehicle's radius (vehicle.radius_m) from the
///     geometry (a
///     start any nearer begins in collision; a goal in a wall cannot be reached);
///  3. reachability: a sphere of that radius r can move from start to goal at all. The search
///     is ClearanceGrid's A* over the scene's region and its geometry's bounds, with the pair,
///     grown by 1 m (the shell outside the geometry's bounds is free and connected, so a way
///     round the outside is kept), on cells of c = min(0.25 m, r/2) that are free when their
///     centre is at least r/2 from geometry. Two facts make the answer trustworthy, since
///     r/2 lies between (√3/2)·c and r − (√3/2)·c:
///     - it never rejects a pair that can be flown: every point the sphere's centre can occupy
///       is at least r from geometry, so its cell's centre is at least r − (√3/2)·c >= r/2
///       away (the distance is 1-Lipschitz) and free, and a continuous motion passes through
///       neighbouring cells;
///     - a path of free cells never crosses a surface: a step between neighbouring centres
///       that crossed one would leave one of them within (√3/2)·c <= r/2 of it. So a start
///       inside a closed mesh solid (distances to meshes are unsigned, which the clearance
///       test cannot see) or a goal in a sealed room is rejected.
///     A pair it passes may still be too narrow for a planner: that is an outcome. When the
///     region would need more than 100 M cells, or the search gives up after 1 M expansions,
///     reachability is left undecided and the pair is flown.
void CheckPair(const SceneInstance& scene, const StartGoalPair& pair, const TrialOptions& options,
               double vehicle_radius_m, double speed_mps, const std::string& what);

}  // namespace arcnav
