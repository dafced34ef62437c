#pragma once
// RAPPIDS (Bucki, Lee, Mueller, RA-L 2020) behind the common Planner interface (DESIGN §6),
// with the adaptations the paper (Lee et al. 2024, §IV) made for its comparison: a goal cost
// ‖p(T) − g‖ (the CMU fork's), velocity-tracking yaw, and sampling ranges scaled with the
// desired speed so the planner reaches that speed in an open field.
//
// Every depth frame (period_ns = camera period) the planner, with no memory of earlier frames:
//   1. takes the reference state S = Σ(t) of the committed trajectory at the round's time t —
//      position, velocity and acceleration, so a round plans from hover and in flight alike;
//   2. draws `budget_candidates` end points — a pixel uniform over the image, a depth
//      U[depth_min_m, depth_max_m]·k_d along the optical axis — and durations
//      U[duration_min_s, duration_max_s]·k_T; near the goal a fraction of them end exactly at
//      the goal (terminal behaviour: it arrives instead of orbiting);
//   3. computes every candidate's cost first (it depends only on the end point), then examines
//      candidates in increasing cost (ties in draw order): Mueller's minimum-jerk polynomial
//      from S to rest at the end point, then tests from the cheapest: its peak speed against
//      the cap (max_speed_ratio·speed_mps; first its mean speed ‖Δp‖/T, a lower bound that
//      needs no polynomial, then the exact peak), can any pyramid hold its end point
//      (PyramidPartitioner::PointHoldable, one footprint test; the goal candidates share one
//      answer), the recursive thrust/body-rate test, and the pyramid walk.
//      The first candidate passing all is the cheapest feasible one (the same choice the
//      paper's "check only what beats the best so far" loop makes, with fewer checks);
//   4. commits it from t on (its start is S: position, velocity and acceleration continue
//      across the seam); with no feasible candidate the old trajectory stands — it ends at
//      rest, since every candidate does.
// When the committed trajectory already ends within goal_tolerance_m of the goal, rounds
// return kGoalReached and keep it.
//
// Speed: a candidate whose speed anywhere on [0, T] exceeds max_speed_ratio·speed_mps (or its
// start speed, when that is higher) is rejected, so the reference never flies faster than the
// commanded speed. The sampling ranges are scaled with the speed (the paper's adaptation) so
// that the uncapped candidates would cruise faster than the cap, and the cap, not the
// ranges, sets the cruise: let ρ = speed_mps / reference_speed_mps. Depths scale by
// k_d = ρ^depth_speed_exponent and durations by k_T = k_d / ρ, so depth/duration — and the
// open-field cruise speed of uncapped candidates, which is proportional to it — scales by ρ.
// The unscaled ranges cruise at 2.1 m/s uncapped (measured); reference_speed_mps = 1.8 aims
// them 2.1/1.8 ≈ 1.17× above the commanded speed (docs/rappids.md has the measurements).
//
// Start: Reset() accepts a moving state. At rest it holds it; moving, it commits a stop from
// that state (Mueller's primitive with free end position, zero end velocity and
// acceleration), not collision-checked (no frame yet), which the first round replaces.
//
// Odometry is validated and otherwise unused: like the original, RAPPIDS plans from its own
// reference (the controller tracks it).

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "arcnav/baselines/mueller_feasibility.h"
#include "arcnav/baselines/mueller_trajectory.h"
#include "arcnav/baselines/rappids_pyramid.h"
#include "arcnav/planning/planner.h"

namespace arcnav {

/// RAPPIDS parameters. Defaults: DESIGN §6 and the paper; see config/rappids.yaml.
struct RappidsOptions {
  /// The commanded speed [m/s]: the flight's --speed, written here by the planner factory.
  /// The cap on every candidate's speed (times max_speed_ratio) and the speed the sampling
  /// ranges are scaled for.
  double speed_mps = 3.0;
  /// The speed the unscaled ranges are scaled from [m/s]: ranges scale by ρ = speed_mps /
  /// reference_speed_mps. Uncapped, the unscaled ranges cruise at 2.1 m/s in the open field
  /// (measured); 1.8 aims the candidates about 17 % faster than the commanded speed so that the
  /// peak-speed cap binds and the cruise is the commanded speed (docs/rappids.md).
  double reference_speed_mps = 1.8;
  /// k_d = ρ^exponent, k_T = k_d/ρ (0: scale durations only, the paper's wording; 1: depths
  /// only).
  double depth_speed_exponent = 0.5;
  /// Candidate depth range along z_C, before scaling [m] (RAPPIDS': [1.5, 3]).
  double depth_min_m = 1.5;
  double depth_max_m = 3.0;
  /// Candidate duration range, before scaling [s] (RAPPIDS': [2, 3]).
  double duration_min_s = 2.0;
  double duration_max_s = 3.0;
  /// Candidates drawn per frame (a deterministic budget, RAPPIDS' fixed compute time).
  int budget_candidates = 500;
  /// Seed of the candidate stream (std::mt19937_64): the flight's --seed, written by the
  /// planner factory.
  std::uint64_t seed = 1;
  /// Depth frame rate = planning rate [Hz].
  double camera_rate_hz = 30.0;
  /// The physical vehicle radius r_phys [m] (collision.r_plan_m must be >= it): the vehicle's
  /// radius vehicle.radius_m, set by the planner factory (not a key of this section; the
  /// original's default was 0.26 m).
  double vehicle_radius_m = 0.3;
  /// Horizontal speed above which yaw tracks velocity [m/s] (the paper's velocity-tracking
  /// yaw); below it the last heading is held.
  double yaw_min_speed_mps = 0.3;
  /// A committed trajectory ending this close to the goal: goal reached [m].
  double goal_tolerance_m = 0.2;
  /// Share of the candidates ending exactly at the goal when it is within reach (in the
  /// sampled depth band, at least min_collision_distance_m ahead).
  double goal_candidate_fraction = 0.1;
  /// The speed cap as a multiple of speed_mps: a candidate faster than max_speed_ratio ·
  /// speed_mps anywhere on [0, T] (exact maximum of ‖v‖, MaximumSpeed) is rejected, unless it
  /// starts faster (then its start speed is the cap). 1: the reference never exceeds the
  /// commanded speed.
  double max_speed_ratio = 1.0;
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
    a->Visit("max_speed_ratio", &max_speed_ratio);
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

/// Extra per-round counters (beyond PlanDiagnostics). Every examined candidate is counted
/// once, by the first test it failed (or as the feasible one).
struct RappidsRoundStats {
  int candidates_checked = 0;  ///< examined, in cost order, up to the first feasible one
  int speed_rejected = 0;      ///< rejected by the peak-speed cap
  int end_point_blocked = 0;   ///< rejected because no pyramid can hold the end point
  /// Of the examined, those that passed the two cheap tests (speed, end point) and got
  /// Mueller's recursive input test and the pyramid walk.
  int full_checks = 0;
  int input_infeasible = 0;   ///< rejected by Mueller's test (incl. indeterminate)
  int collision_blocked = 0;  ///< rejected by the pyramid check: an obstacle too near, or
                              ///< too many pyramids (incl. end points blocked so)
  int outside_view = 0;       ///< rejected by the pyramid check: leaves the view or the range
                              ///< (incl. end points outside)
  int goal_candidates = 0;    ///< candidates ending at the goal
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
  /// The last round's examined candidates in the order examined (increasing cost), each with
  /// its verdict, when round details are kept (empty otherwise). The generic round view holds
  /// only the committed one.
  const std::vector<CandidateView>& examined() const { return examined_; }

 private:
  void DoReset(const FlatState& start, TimeNs t_ns) override;
  void DoSetGoal(const Eigen::Vector3d& p_WG) override;
  void DoAddDepthFrame(const DepthFrame& frame) override;
  PlanDiagnostics DoPlan(TimeNs t_ns, RoundView* view) override;
  FlatState DoReference(TimeNs t_ns) const override;
  double Uniform(double lo, double hi);

  struct Candidate {
    Eigen::Vector3d p_W;  ///< end point
    double duration_s;
    double cost;  ///< ‖p_W − g‖
    bool at_goal;
  };
  // Draws the round's candidates into candidates_ (storage reused); returns how many end at
  // the goal.
  int DrawCandidates(const FlatState& start, const DepthFrame& frame, const Eigen::Vector3d& g);
  // The tests of step 3 for one candidate, from the cheapest; *trajectory is the candidate's,
  // built unless its mean speed already exceeds the cap (a goal candidate's end-point answer
  // is cached in *goal_end_point).
  CandidateVerdict Examine(const FlatState& start, const Candidate& c,
                           std::optional<PyramidVerdict>* goal_end_point,
                           std::optional<MuellerTrajectory>* trajectory);
  // The trajectory a moving Reset() commits: a stop from `start`.
  MuellerTrajectory StopFrom(const FlatState& start) const;

  RappidsOptions options_;
  std::mt19937_64 rng_;
  std::optional<DepthFrame> frame_;
  MuellerTrajectory committed_;
  TimeNs committed_start_ns_ = 0;
  bool verified_ = false;  ///< the committed trajectory was collision-checked (not a reset)
  RappidsRoundStats stats_;
  std::vector<Candidate> candidates_;
  std::vector<std::pair<double, int>> order_;  ///< (cost, index), a min-heap
  std::vector<CandidateView> examined_;        ///< when round details are kept
  // Reused from round to round for its table storage only (no pyramid survives a round).
  std::unique_ptr<PyramidPartitioner> partitioner_;
};

}  // namespace arcnav
