#pragma once
// The motion primitive library Γ = V_z × Ω at the user's forward speed v_x (the paper §III-A;
// DESIGN §3), and sampling of primitives for collision checks.
//
// Ω holds omega_count yaw rates evenly spaced over [−ω_max, ω_max], ω_max =
// min(max_yaw_rate_radps, max_lateral_accel_mps2 / v_x) so that v_x·ω stays under the
// lateral-acceleration limit; an odd count keeps ω = 0 (straight ahead) in the set. V_z is a
// list of climb rates ({0} in simulation, as the paper; a few values on hardware).

#include <string>
#include <vector>

#include <Eigen/Core>

#include "arcnav/primitives/forward_arc.h"
#include "arcnav/primitives/stop.h"

namespace arcnav {

/// Parameters of the library. YAML: config/primitives.yaml.
struct LibraryOptions {
  /// Forward speed v_x of every primitive [m/s], > 0.
  double speed_mps = 3.0;
  /// Number of yaw rates in Ω, positive and odd (keeps ω = 0).
  int omega_count = 15;
  /// |ω| <= max_lateral_accel_mps2 / v_x [m/s^2], > 0.
  double max_lateral_accel_mps2 = 3.0;
  /// Absolute bound on |ω| [rad/s], > 0 (binds at low speed).
  double max_yaw_rate_radps = 1.5;
  /// Vertical speeds V_z [m/s], non-empty, finite.
  std::vector<double> vz_values_mps{0.0};
  /// Duration T of each primitive [s], > 0 (Yang used 2–3 s).
  double duration_s = 2.0;
  /// Yaw-rate ramp of each primitive [s], > 0.
  double yaw_ramp_s = kDefaultYawRampS;
  /// Largest distance between consecutive collision samples [m], > 0; at most r_coll / 2.
  double sample_spacing_m = 0.15;
  /// Limits choosing the stopping primitives' durations.
  StopLimits stop;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("speed_mps", &speed_mps);
    a->Visit("omega_count", &omega_count);
    a->Visit("max_lateral_accel_mps2", &max_lateral_accel_mps2);
    a->Visit("max_yaw_rate_radps", &max_yaw_rate_radps);
    a->Visit("vz_values_mps", &vz_values_mps);
    a->Visit("duration_s", &duration_s);
    a->Visit("yaw_ramp_s", &yaw_ramp_s);
    a->Visit("sample_spacing_m", &sample_spacing_m);
    a->Visit("stop", &stop);
  }
  /// Throws InputError naming `path`.key (e.g. "library.omega_count").
  void Validate(const std::string& path = "library") const;

  /// ω_max = min(max_yaw_rate_radps, max_lateral_accel_mps2 / speed_mps) [rad/s].
  double MaxYawRate_radps() const;
};

/// The commands of Γ in library order: V_z outer, Ω inner (ascending ω, so index
/// omega_count/2 of each V_z block is straight ahead).
std::vector<ArcCommand> LibraryCommands(const LibraryOptions& options);

/// One member of a built library.
struct LibraryPrimitive {
  ArcCommand command;
  int vz_index = 0;
  int omega_index = 0;
  ForwardArcPrimitive trajectory;
};

/// Builds every primitive of Γ from `start` (finite). Validates options.
std::vector<LibraryPrimitive> BuildLibrary(const FlatState& start, const LibraryOptions& options);

/// Same, reusing `out`'s storage (cleared first), for the per-round hot path.
void BuildLibrary(const FlatState& start, const LibraryOptions& options,
                  std::vector<LibraryPrimitive>* out);

/// The evenly spaced times over [t0_s, t1_s] (both included) that AppendSamplePositions samples:
/// `intervals` steps of dt, consecutive samples at most `spacing_m` apart along the path given
/// that the speed never exceeds `speed_bound_mps`; the last is t1_s exactly. For a caller that
/// stops at the first sample that fails (a collision check). Pre-conditions as
/// AppendSamplePositions' (InputError).
struct SampleTimes {
  SampleTimes(double t0_s, double t1_s, double speed_bound_mps, double spacing_m);
  int count() const { return intervals + 1; }
  double operator[](int i) const { return i == intervals ? t1_s : t0_s + i * dt_s; }

  double t0_s, t1_s, dt_s;
  int intervals;
};

/// Positions of `trajectory` at evenly spaced times over [t0_s, t1_s] (both included), spaced
/// so consecutive samples are at most `spacing_m` apart along the path given that the speed
/// never exceeds `speed_bound_mps` (consecutive samples are at most speed_bound·Δt apart).
/// Appends to `p_W`. Pre-conditions: t0 <= t1, spacing > 0, speed bound >= 0 (InputError).
void AppendSamplePositions(const Trajectory& trajectory, double t0_s, double t1_s,
                           double speed_bound_mps, double spacing_m,
                           std::vector<Eigen::Vector3d>* p_W);

/// Positions along the whole primitive [0, T], at most `spacing_m` apart (uses the
/// primitive's rigorous speed bound). Clears `p_W` first.
void SamplePositions(const ForwardArcPrimitive& primitive, double spacing_m,
                     std::vector<Eigen::Vector3d>* p_W);
std::vector<Eigen::Vector3d> SamplePositions(const ForwardArcPrimitive& primitive,
                                             double spacing_m);

}  // namespace arcnav
