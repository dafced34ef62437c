#pragma once
// RAPPIDS (Bucki, Lee, Mueller, RA-L 2020) behind the common Planner interface (DESIGN §6),
// with the adaptations the paper (Lee et al. 2024, §IV) made for its comparison: a goal cost
// ‖p(T) − g‖ (the CMU fork's), velocity-tracking yaw, and sampling ranges scaled with the
// desired speed so the planner reaches that speed in an open field.
//
// Every depth frame (period_ns = camera period) the planner, with no memory of earlier frames:
//   1. takes the reference state S = Σ(t) of the committed trajectory at the round's time t;
//   2. draws `budget_candidates` end points — a pixel uniform over the image, a depth
//      U[depth_min_m, depth_max_m]·k_d along the optical axis — and durations
//      U[duration_min_s, duration_max_s]·k_T; near the goal a fraction of them end exactly at
//      the goal (terminal behaviour: it arrives instead of orbiting);
//   3. computes every candidate's cost first (it depends only on the end point), then examines
//      candidates in increasing cost: Mueller's minimum-jerk polynomial from S to rest at the
//      end point, the recursive thrust/body-rate test, and the pyramid collision check; the
//      first candidate passing both is the cheapest feasible one (the same choice the paper's
//      "check only what beats the best so far" loop makes, with fewer checks);
//   4. commits it from t on; with no feasible candidate the old trajectory stands — it ends at
//      rest, since every candidate does.
// When the committed trajectory already ends within goal_tolerance_m of the goal, rounds
// return kGoalReached and keep it.
//
// Speed scaling: let ρ = speed_mps / reference_speed_mps. Depths scale by
// k_d = ρ^depth_speed_exponent and durations by k_T = k_d / ρ, so depth/duration — and the
// open-field cruise speed, which is proportional to it — scales by ρ. Exponent 0 scales only
// the durations (the paper's wording); the default 0.5 splits the scaling between depths and
// durations, so that at 4–5 m/s the rest-ending candidates are not 3 m long and 1 s short
// (peak accelerations ∝ k_d/k_T², overshoot and the sideways swerves they cause; see
// docs/rappids.md for the measurements).
//
// Odometry is validated and otherwise unused: like the original, RAPPIDS plans from its own
// reference (the controller tracks it).

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <string>

#include "arcnav/baselines/mueller_feasibility.h"
#include "arcnav/baselines/mueller_trajectory.h"
#include "arcnav/baselines/rappids_pyramid.h"
#include "arcnav/planning/planner.h"

namespace arcnav {

/// RAPPIDS parameters. Defaults: DESIGN §6 and the paper; see config/rappids.yaml.
struct RappidsOptions {
  double speed_mps = 3.0;  ///< desired cruise speed [m/s]
  double reference_speed_mps =
      2.1;  ///< open-field cruise speed of the unscaled ranges [m/s] (measured, docs/rappids.md)
  double depth_speed_exponent = 0.5;  ///< k_d = ρ^exponent (0: scale durations only)
  double depth_min_m = 1.5;           ///< candidate depth range along z_C, before scaling [m]
  double depth_max_m = 3.0;
  double duration_min_s = 2.0;  ///< candidate duration range, before scaling [s]
  double duration_max_s = 3.0;
  int budget_candidates = 500;   ///< candidates drawn per frame (deterministic budget)
  std::uint64_t seed = 1;        ///< seed of the candidate stream (std::mt19937_64)
  double camera_rate_hz = 30.0;  ///< depth frame rate = planning rate [Hz]
  /// The physical vehicle radius r_phys [m] (collision.r_plan_m must be >= it): the vehicle's
  /// radius vehicle.radius_m, set by the planner factory (not a key of this section; the
  /// original's default was 0.26 m).
  double vehicle_radius_m = 0.3;
  double yaw_min_speed_mps = 0.3;  ///< horizontal speed above which yaw tracks velocity [m/s]
  double goal_tolerance_m = 0.2;   ///< committed end this close to the goal: goal reached [m]
  double goal_candidate_fraction =
      0.1;  ///< share of candidates ending at the goal when it is within reach
  RappidsCollisionOptions collision;  ///< pyramid generation and collision check
  MuellerInputLimits limits;          ///< thrust / body-rate limits (Mueller's test)

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("speed_mps", &speed_mps);
    a->Visit("reference_speed_mps", &reference_speed_mps);
    a->Visit("depth_speed_exponent", &depth_speed_exponent);
    a->Visit("depth_min_m", &depth_min_m);
    a->Visit("depth_max_m", &depth_max_m);
    a->Visit("duration_min_s", &duration_min_s);
    a->Visit("duration_max_s", &duration_max_s);
    a->Visit("budget_candidates", &budget_candidates);
    a->Visit("seed", &seed);
    a->Visit("camera_rate_hz", &camera_rate_hz);
    a->Visit("yaw_min_speed_mps", &yaw_min_speed_mps);
    a->Visit("goal_tolerance_m", &goal_tolerance_m);
    a->Visit("goal_candidate_fraction", &goal_candidate_fraction);
    a->Visit("collision", &collision);
    a->Visit("limits", &limits);
  }
  /// Throws InputError naming the key (e.g. "rappids.depth_min_m"), including when the scaled
  /// minimum depth falls below collision.min_collision_distance_m.
  void Validate(const std::string& path = "rappids") const;

  /// k_d and k_T as defined above.
  double DepthScale() const;
  double DurationScale() const;
};

/// Extra per-round counters (beyond PlanDiagnostics).
struct RappidsRoundStats {
  int candidates_checked = 0;  ///< candidates that got the input and/or collision check
  int input_infeasible = 0;    ///< rejected by Mueller's test (incl. indeterminate)
  int collision_blocked = 0;   ///< rejected by the pyramid check
  int goal_candidates = 0;     ///< candidates ending at the goal
  long long pyramids_grown = 0;
  long long pyramids_failed = 0;
};

class RappidsPlanner final : public Planner {
 public:
  /// Throws InputError if options fail Validate().
  explicit RappidsPlanner(const RappidsOptions& options = {});

  std::string name() const override { return "rappids"; }
  TimeNs period_ns() const override;

  const RappidsOptions& options() const { return options_; }
  /// The committed trajectory and its start time on the clock.
  const MuellerTrajectory& committed() const { return committed_; }
  TimeNs committed_start_ns() const { return committed_start_ns_; }
  const RappidsRoundStats& last_stats() const { return stats_; }

 private:
  void DoReset(const FlatState& start, TimeNs t_ns) override;
  void DoSetGoal(const Eigen::Vector3d& p_WG) override;
  void DoAddDepthFrame(const DepthFrame& frame) override;
  PlanDiagnostics DoPlan(TimeNs t_ns, RoundView* view) override;
  FlatState DoReference(TimeNs t_ns) const override;
  double Uniform(double lo, double hi);

  RappidsOptions options_;
  std::mt19937_64 rng_;
  std::optional<DepthFrame> frame_;
  MuellerTrajectory committed_;
  TimeNs committed_start_ns_ = 0;
  RappidsRoundStats stats_;
  // Reused from round to round for its table storage only (no pyramid survives a round).
  std::unique_ptr<PyramidPartitioner> partitioner_;
};

}  // namespace arcnav
