#pragma once
// Mueller's recursive input feasibility test (Mueller, Hehn, D'Andrea, T-RO 2015, §IV-A)
// for a MuellerTrajectory, and the position test against a half space (§IV-B).
//
// The vehicle's mass-normalized collective thrust is f(t) = ‖a(t) + g e_z‖ [m/s²] and the
// magnitude of its roll/pitch body rates satisfies ‖ω_xy‖ ≤ ‖j(t)‖ / f(t). On a section
// [t1, t2] each axis of a + g e_z is a cubic and each axis of j a quadratic, so their exact
// per-axis ranges give bounds
//
//   f_lo² = Σ_i min_t (a_i + g_i)²,  f_hi² = Σ_i max_t (a_i + g_i)²,  ω_hi = ‖j‖_hi / f_lo.
//
// A section is feasible when f_min ≤ f_lo, f_hi ≤ f_max and ω_hi ≤ ω_max; infeasible when a
// bound proves a violation (f_lo > f_max, f_hi < f_min, or the exact thrust or rate at the
// section start violates a limit); otherwise it is bisected until sections are shorter than
// `min_section_s`, where it is declared indeterminate (treated as infeasible by planners).
// The test is conservative: it never accepts a trajectory with a violation. Yaw rate is not
// checked (as in Mueller's test).

#include "arcnav/baselines/mueller_trajectory.h"

namespace arcnav {

/// Input limits of the vehicle. Defaults: RAPPIDS' (DESIGN §6).
struct MuellerInputLimits {
  double thrust_min_mps2 = 0.0;       ///< minimum mass-normalized thrust [m/s^2]
  double thrust_max_mps2 = 30.0;      ///< maximum mass-normalized thrust [m/s^2]
  double body_rate_max_radps = 20.0;  ///< maximum roll/pitch body rate magnitude [rad/s]
  double min_section_s = 0.02;        ///< bisection stops below this section length [s]
  double gravity_mps2 = 9.81;         ///< gravitational acceleration [m/s^2]

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("thrust_min_mps2", &thrust_min_mps2);
    a->Visit("thrust_max_mps2", &thrust_max_mps2);
    a->Visit("body_rate_max_radps", &body_rate_max_radps);
    a->Visit("min_section_s", &min_section_s);
    a->Visit("gravity_mps2", &gravity_mps2);
  }
  /// Throws InputError naming `path`.field: negative or non-finite values, min > max.
  void Validate(const std::string& path = "limits") const;
};

enum class InputFeasibility {
  kFeasible,          ///< provably within all limits
  kIndeterminate,     ///< neither proven (sections shorter than min_section_s)
  kInfeasibleThrust,  ///< thrust provably outside [f_min, f_max] somewhere
  kInfeasibleRates,   ///< body rates provably above the limit somewhere
};

const char* ToString(InputFeasibility f);

/// Mueller's recursive test over [0, T]. `sections_checked`, if given, accumulates the
/// number of sections examined.
InputFeasibility CheckInputFeasibility(const MuellerTrajectory& trajectory,
                                       const MuellerInputLimits& limits,
                                       int* sections_checked = nullptr);

/// Exact thrust [m/s^2] and roll/pitch rate magnitude [rad/s] at local time t (for tests and
/// diagnostics): ω_xy = ‖j − (j·ẑ)ẑ‖ / f with ẑ the thrust direction.
double ThrustAt(const MuellerTrajectory& trajectory, double t_s, double gravity_mps2 = 9.81);
double BodyRateAt(const MuellerTrajectory& trajectory, double t_s, double gravity_mps2 = 9.81);

/// Mueller's position test: min over [0, T] of n_W·p(t) − offset_m, i.e. the signed distance
/// of the trajectory to the plane n_W·p = offset_m (n_W unit, pointing to the allowed side).
/// The trajectory stays in the half space iff the result is >= 0.
double MinimumPlaneDistance(const MuellerTrajectory& trajectory, const Eigen::Vector3d& n_W,
                            double offset_m);

/// The largest speed max over [0, T] of ‖v(t)‖ [m/s], exact: ‖v‖² is a polynomial of degree 8
/// (each axis of v is a quartic), whose maximum lies at an end or at a root of its derivative.
/// A speed bound on candidates (RAPPIDS' cap at the commanded speed, docs/rappids.md) needs no
/// sampling.
double MaximumSpeed(const MuellerTrajectory& trajectory);

/// Whether the speed stays at or below `v_max_mps` over [0, T]. The same answer as
/// MaximumSpeed(trajectory) <= v_max_mps (up to rounding), cheaper: the speed at nine evenly
/// spaced times is a lower bound; the Bernstein coefficients of ‖v‖² bound it on each piece
/// of [0, T], halved (up to 8 times) where they straddle the limit; only what that leaves
/// undecided gets the exact maximum.
bool SpeedWithin(const MuellerTrajectory& trajectory, double v_max_mps);

}  // namespace arcnav
