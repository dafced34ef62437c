#pragma once
// The Forward-Arc planner (the paper §III; DESIGN §3–§5): at every round, a library of
// forward-arc primitives from the schedule's state one period ahead is checked against a 1 s
// history of depth frames; every primitive must be free over its whole duration AND so must
// the stopping primitive branching off it one period in. The feasible primitive whose end is
// nearest the goal is committed together with its stop, so the committed schedule always ends
// at rest in space that was verified free when it was committed. When nothing is feasible the
// schedule is left as it is: the vehicle runs out its segment and stops.
//
// Terminal behaviour: when the goal is within one primitive's reach, the cost of a primitive
// is its closest approach to the goal (not its end point), so the vehicle flies through the
// goal instead of orbiting it; once the takeover state is within goal_tolerance_m of the goal,
// a stop is committed there and the planner reports kGoalReached. Near the goal the library's
// speed comes down so that its arcs can still turn onto the goal (goal_approach_min_speed_mps).
//
// Guidance (arcnav's extension): with guidance.enabled the end-point cost is the cost-to-go
// along the shortest path to the goal on a map of all returns seen so far (planning/guidance.h)
// instead of the straight-line distance; it equals the straight-line distance while nothing
// seen lies in between, and the terminal behaviour applies once the goal is in sight.
//
// Narrow passages (arcnav's extension): a round whose library has no feasible primitive that
// makes progress checks it once more at narrow.speed_mps with narrow.collision_radius_m
// (slower, and without the nominal radius's reserve) before it gives up.
//
// One round, top to bottom, is ForwardArcPlanner::DoPlan (docs/forward_arc.md, "The life of a
// planning round"): takeover -> terminal stop -> approach -> cost model -> passes (nominal,
// narrow; the first with a feasible primitive that makes progress commits it and its stop) ->
// recovery turn -> nothing.

#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "arcnav/perception/depth_history.h"
#include "arcnav/planning/guidance.h"
#include "arcnav/planning/planner.h"
#include "arcnav/primitives/library.h"
#include "arcnav/primitives/schedule.h"

namespace arcnav {

/// Narrow passages (arcnav's extension, not in the paper): when no primitive of the library is
/// feasible and makes progress at collision_radius_m, the round checks the library once more at
/// a lower speed with a smaller radius. The nominal r_coll = 0.6 m is the 0.3 m sphere plus
/// tracking error, sampling and depth discretization (≤ 0.15 m together) plus ~0.15 m of
/// reserve (docs/forward_arc.md); the slow pass keeps 0.45 m from every seen point, which
/// spends the reserve and still covers the rest.
struct NarrowPassageOptions {
  bool enabled = true;
  double speed_mps = 1.0;            ///< the slow pass's forward speed (at most the library's)
  double collision_radius_m = 0.45;  ///< its collision radius (at most the nominal one)
  /// With adaptive speed: the pass is a ladder too, the levels' speed_fractions of
  /// min(cap, adaptive_max_speed_mps) that are above speed_mps, fastest first, then speed_mps;
  /// the first with a feasible primitive that makes progress wins. The radius' tracking share
  /// (3.9 cm) was measured up to 3 m/s (docs/forward_arc.md). 0: speed_mps only.
  double adaptive_max_speed_mps = 3.0;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("enabled", &enabled);
    a->Visit("speed_mps", &speed_mps);
    a->Visit("collision_radius_m", &collision_radius_m);
    a->Visit("adaptive_max_speed_mps", &adaptive_max_speed_mps);
  }
  void Validate(const std::string& path) const;
};

/// Thin obstacles (arcnav's extension, docs/forward_arc.md, "Thin obstacles"): a stereo
/// matcher loses a structure narrower than its window, so an obstacle of diameter w is seen
/// only within z_w = f · w / window_px of the camera (f the frames' focal length, the smaller
/// of fx and fy). A branch first seen there must still be stopped for: the round that sees it
/// runs the stop the round before committed, which starts one period later. With diameter_m > 0
/// every round's speed (the nominal pass, every adaptive level, the narrow pass) is capped at
/// the largest v with
///   v · (2 t_p + latency_s) + d_stop(v) + r_coll <= z_w,
/// d_stop(v) the length of the stopping primitive from v (library.stop's limits). An obstacle
/// that shows only inside r_coll gets the floor, kMinSightSpeedMps: nothing stops for it.
struct ThinObstacleOptions {
  /// The thinnest obstacle to stop for [m]; 0 = off (the paper's planner).
  double diameter_m = 0.0;
  /// The matcher's window [px]: narrower is lost (sensing.thin_structure.min_width_px, 4 px,
  /// the simulator's stereo model).
  double window_px = 4.0;
  /// From a frame's exposure to the planner holding it [s] (a frame interval and the
  /// driver's latency).
  double latency_s = 0.05;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("diameter_m", &diameter_m);
    a->Visit("window_px", &window_px);
    a->Visit("latency_s", &latency_s);
  }
  void Validate(const std::string& path) const;
};

/// The floor of the thin-obstacle cap [m/s].
inline constexpr double kMinSightSpeedMps = 0.25;

/// Clutter-adaptive speed (arcnav's extension; the paper's future work, docs/forward_arc.md,
/// "Adaptive speed"): each round checks the library at several forward speeds, from the cap
/// (library.speed_mps, the flight's --speed: the commanded maximum) down, at the nominal
/// collision radius, and commits the fastest feasible primitive that makes progress, unless a
/// slower one's cost is lower by more than slower_margin_m. The vehicle slows down where the
/// depth history shows the fast arcs blocked or unseen (clutter, unknown space, a bend) and
/// speeds up when they open. Every level's stop is verified like any other, within the stop's
/// deceleration and jerk limits. enabled: false is the paper's fixed-speed library.
struct AdaptiveSpeedOptions {
  bool enabled = false;
  /// The levels' speeds as fractions of the cap, fastest first; levels slower than
  /// min_speed_mps are dropped (and the cap is always tried).
  std::vector<double> speed_fractions = {1.0, 0.75, 0.5, 0.3};
  double min_speed_mps = 1.0;
  /// A slower level's primitive wins over the fastest feasible one only when it lowers the
  /// cost by more than this [m] ("much better"): a faster arc is taken even when it ends a
  /// little farther from the goal.
  double slower_margin_m = 1.0;
  /// How far a level looks ahead [m]: its primitives are checked over min(library.duration_s,
  /// lookahead_m / v), so a fast level's arcs stay within what the depth history can verify
  /// (the paper's 3 m/s library looks 6 m ahead; at 6 m/s, 2 s would be 12 m, beyond the
  /// camera's 10 m).
  double lookahead_m = 6.0;
  /// Starts: from below min_speed_mps (the take-off, going again after a stop) a primitive
  /// blends to its arc as fast as the stop's limits allow (library.stop: a start is a stop
  /// played backwards, the same 7th-order profile, so the same peak acceleration and jerk),
  /// at least min_blend_s, instead of over the whole look-ahead; otherwise the blend is the
  /// look-ahead, as in the paper (smooth speed changes).
  double min_blend_s = 0.8;
  /// Lower the cap before a bend of the guidance path out of sight, as the fixed-speed planner
  /// does (guidance.min_bend_rad). Off: the levels take the bend, a slower one winning where its
  /// arcs turn onto the path and the fast ones cannot; the cap still comes down for the goal.
  bool slow_for_bends = false;
  /// > 0: the cap comes down for the goal only as far as its bearing asks. The arc from the
  /// takeover state through the goal (distance d, bearing beta off the heading) has radius
  /// d / (2 sin|beta|) (|beta| >= 90 deg: d / 2); the cap lets arcs of that radius divided by
  /// this margin turn there (3: a goal abeam gets arcs of d / 6). 0: the fixed-speed rule,
  /// arcs of radius d / 4 whatever the bearing. A goal within reach but hidden (the guidance
  /// map has an obstacle on the straight line) gets the fixed-speed rule, d along the path:
  /// passing the obstacle puts the goal off the heading, whatever its bearing now.
  double goal_turn_margin = 3.0;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("enabled", &enabled);
    a->Visit("speed_fractions", &speed_fractions);
    a->Visit("min_speed_mps", &min_speed_mps);
    a->Visit("slower_margin_m", &slower_margin_m);
    a->Visit("lookahead_m", &lookahead_m);
    a->Visit("min_blend_s", &min_blend_s);
    a->Visit("slow_for_bends", &slow_for_bends);
    a->Visit("goal_turn_margin", &goal_turn_margin);
  }
  void Validate(const std::string& path) const;
};

/// Two odometry estimates further apart than this [s] are not compared for a jump
/// (ForwardArcOptions::odometry_jump_m): over a gap the integrated velocity says too little.
inline constexpr double kOdometryJumpMaxGapS = 0.1;

struct ForwardArcOptions {
  /// The library Γ = V_z × Ω at v_x = library.speed_mps, its duration T, sample spacing and
  /// the stop limits (primitives/library.h).
  LibraryOptions library;
  /// Planning period t_p [s]; the paper plans at 12 Hz.
  double period_s = 1.0 / 12.0;
  /// Rounds that come up to this late or early [s] plan from the round's nominal time, the last
  /// commit's t_k plus a whole number of periods (RoundTime): the simulator runs a round at the
  /// first physics tick at or after k · t_p (up to 1 ms late), a node at its timer's callback.
  /// A round that planned from its late arrival time would take over past the end of the
  /// primitive the last round committed, inside that primitive's stop: every such round
  /// inherited a little of the stop's deceleration, and the reference cruised 4–8 % under the
  /// library's speed. 0: plan from the arrival time.
  double round_slack_s = 0.01;
  /// A takeover state that lies inside a pass's radius by at most this [m] plans that pass at
  /// the largest radius it is free at instead (the round's verified radius): nothing committed
  /// comes nearer to a surface than the vehicle already is. Without it a vehicle that the narrow
  /// pass brought to rest at its 0.45 m from a trunk, which newer frames sample 1 mm nearer,
  /// fails every primitive at its first sample and turns in place until the time limit. 0: off.
  double pin_tolerance_m = 0.02;
  /// The same for a takeover state no faster than the narrow pass's speed (narrow.speed_mps)
  /// [m] (at least pin_tolerance_m applies). At rest a vehicle turns in place on the spot, and
  /// its depth history samples the surfaces beside it from new angles: a narrow pass that
  /// brought it to rest at 0.45 m from a pipe's wall by the frames of then may find it 3–7 cm
  /// inside once the turn shows the wall nearer (sewer5 pair 6: turning in place until the time
  /// limit). It holds while the vehicle leaves at up to that speed (a rule for rest alone let the
  /// round after the start find the vehicle pinned again, and stop it), where the tracking error
  /// is a fraction of what r_coll allows for at speed. 0: pin_tolerance_m alone.
  double pin_tolerance_slow_m = 0.1;
  /// A sample is in collision when an obstacle point of the answering frame lies within this
  /// [m]. The simulated vehicle's sphere is 0.3 m; the rest is margin for tracking error,
  /// sampling and depth quantization (docs/forward_arc.md derives it).
  double collision_radius_m = 0.6;
  /// The depth history (1 s of frames, policies). The planner's answer rule is held_view: a
  /// frame answers for a sample only when the whole ball of the pass's collision radius about
  /// it lies in that frame's view and range, so every surface that could be within r_coll is in
  /// view; a sample no frame holds is answered only in the near field of the camera (r_coll /
  /// sin of the narrowest half-angle: 1.22 m for 0.6 m at 424x240), against every kept frame's
  /// points. Up to 10 keyframes (10 s), so that a vehicle that slows down still remembers the
  /// walls beside it (docs/forward_arc.md, "Safety in enclosed scenes").
  DepthHistoryOptions history = [] {
    DepthHistoryOptions h;
    h.answer_rule = AnswerRule::kHeldView;
    h.max_keyframes = 10;
    return h;
  }();
  /// A stop is committed when the takeover state is this close to the goal [m].
  double goal_tolerance_m = 1.0;
  /// Check every primitive (true: the paper evaluates the whole library) or only until the
  /// first feasible one in cost order (false: the same choice, tested, with a fraction of the
  /// queries). Rounds whose details are kept (KeepRoundDetails: replay pages, snapshots, the
  /// ROS node's markers) check every primitive whatever this says, so that every candidate has
  /// its verdict.
  bool check_all_primitives = false;
  /// Recovery (arcnav's extension, not in the paper): when nothing is feasible and the
  /// takeover state is at rest, turn in place at this yaw rate [rad/s] (toward the goal's side
  /// first, then on in the same sense) so the camera sees new space; 0 disables. A turn in
  /// place never leaves the point where the verified schedule stopped. 1.5 rad/s: the library's
  /// fastest turn (library.max_yaw_rate_radps), as safe as any rate on the spot, and half the
  /// time of 0.8 to see round a dead end.
  double recovery_yaw_rate_radps = 1.5;
  /// Goal approach (arcnav's extension, not in the paper): within reach of the goal the
  /// library's forward speed is lowered to v = clamp(sqrt(a_lat·d/4), min, v_des) (d: distance
  /// from the takeover state to the goal, a_lat: library.max_lateral_accel_mps2), so the arcs'
  /// turning radius v²/a_lat is at most d/4 and the goal stays reachable; at the library speed
  /// alone a fast vehicle that misses the 1 m goal circle orbits it (5 m/s: radius 8.3 m).
  /// 0 disables (the fixed-speed library of the paper).
  double goal_approach_min_speed_mps = 1.0;
  /// Goal guidance (arcnav's extension, not in the paper; planning/guidance.h): the cost of a
  /// primitive is the cost-to-go of its end along the shortest path to the goal on a map of
  /// everything seen so far (unknown space free) instead of the straight-line distance, so
  /// the vehicle goes around walls and out of dead ends it has seen. It ranks primitives only:
  /// feasibility stays with the depth history. enabled: false gives the paper's cost.
  GuidanceOptions guidance;
  /// A primitive whose velocity along its heading falls below −this [m/s] anywhere is
  /// rejected (`limits`): the 7th-order blend from a hard-braking takeover state to a new arc
  /// can swing backwards by metres before it goes forward (arcnav's rule; large = off). A fast
  /// start's blend (adaptive speed) that overshoots the cap by more than 5 % is rejected too.
  double max_backward_speed_mps = 0.1;
  /// A primitive whose velocity points more than 45° off its heading (outside about the
  /// camera's horizontal view: a D455's half-angle is 43.5°) at a speed above this [m/s]
  /// anywhere is rejected (`limits`): a blend from rest into a sharp arc can slide the
  /// vehicle half a metre sideways, into space no frame in view holds, where only the near
  /// field answers (docs/forward_arc.md, "Sideways swings"). 0 = off (the simulator's
  /// default, the paper's library); vehicle.yaml and the realistic campaigns use 0.5.
  double max_sideways_speed_mps = 0.0;
  /// The slow, close pass for narrow passages (above).
  NarrowPassageOptions narrow;
  /// Clutter-adaptive speed (above).
  AdaptiveSpeedOptions adaptive_speed;
  /// The speed cap that stops for the thinnest obstacle in time (above).
  ThinObstacleOptions thin_obstacle;
  /// Odometry jumps (arcnav's extension; 0 = off, the paper's planner): when the odometry's
  /// position moves by more than this [m] beyond what its velocities integrate to between two
  /// consecutive estimates (at most kOdometryJumpMaxGapS apart), the estimator has jumped (a
  /// VIO correction or relocalization; an altitude step during a stop). The depth history's
  /// frames taken before it, the committed reference and the last takeover are then moved by
  /// the jump, so that they stay registered with the frames after it and the vehicle, which
  /// tracks its estimate, stays where it physically was. The guidance map is left as it is (it
  /// only ranks primitives).
  double odometry_jump_m = 0.0;
  /// The vehicle's radius [m]. Not a key of this section: it is vehicle.radius_m, set by the
  /// planner factory (planners/planner_factory.h). The planner derives the depth history's
  /// own neighbourhood (history.self_radius_m) and the guidance map's clearance
  /// (guidance.blocked_radius_m) from it, and both collision radii must exceed it.
  double vehicle_radius_m = 0.3;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("library", &library);
    a->Visit("period_s", &period_s);
    a->Visit("round_slack_s", &round_slack_s);
    a->Visit("pin_tolerance_m", &pin_tolerance_m);
    a->Visit("pin_tolerance_slow_m", &pin_tolerance_slow_m);
    a->Visit("collision_radius_m", &collision_radius_m);
    a->Visit("history", &history);
    a->Visit("goal_tolerance_m", &goal_tolerance_m);
    a->Visit("check_all_primitives", &check_all_primitives);
    a->Visit("recovery_yaw_rate_radps", &recovery_yaw_rate_radps);
    a->Visit("goal_approach_min_speed_mps", &goal_approach_min_speed_mps);
    a->Visit("guidance", &guidance);
    a->Visit("max_backward_speed_mps", &max_backward_speed_mps);
    a->Visit("max_sideways_speed_mps", &max_sideways_speed_mps);
    a->Visit("narrow", &narrow);
    a->Visit("adaptive_speed", &adaptive_speed);
    a->Visit("thin_obstacle", &thin_obstacle);
    a->Visit("odometry_jump_m", &odometry_jump_m);
  }
  void Validate(const std::string& path = "forward_arc") const;
};

/// The thin-obstacle speed cap (ThinObstacleOptions) for a focal length [px]: the largest speed
/// up to library.speed_mps that stops for thin_obstacle.diameter_m in time, to 1 mm/s; at
/// least kMinSightSpeedMps.
double SightSpeed(const ForwardArcOptions& options, double focal_px);

class ForwardArcPlanner final : public Planner {
 public:
  /// The planner with the default options.
  ForwardArcPlanner();
  /// Throws InputError naming the key if `options` do not validate.
  explicit ForwardArcPlanner(const ForwardArcOptions& options);

  std::string name() const override { return "forward_arc"; }
  TimeNs period_ns() const override { return period_ns_; }

  const ForwardArcOptions& options() const { return options_; }
  const Schedule& schedule() const { return schedule_; }
  const DepthHistory& history() const { return history_; }
  const Guidance& guidance() const { return guidance_; }
  /// Odometry jumps found since the last Reset (odometry_jump_m).
  int odometry_jumps() const { return odometry_jumps_; }
  /// The thin-obstacle speed cap for the frames' focal length [m/s] (thin_obstacle); +infinity
  /// while it is off or before the first frame.
  double sight_speed_mps() const { return sight_speed_mps_; }

 private:
  /// One check of the library: built at `library` (its speed; its duration is the blend) from
  /// the takeover state and verified, primitive over [0, horizon_s] (the blend, then its arc)
  /// and stop, at `collision_radius_m`.
  struct Pass {
    const char* name;
    LibraryOptions library;
    double collision_radius_m;
    double horizon_s;
    bool fast_start = false;  ///< its blend is a start's, continued by the next rounds
  };
  /// How primitives are ranked this round, and the cost a primitive must stay under (the
  /// progress rule: with guidance, it must lower the takeover state's cost-to-go).
  struct CostModel {
    enum class Kind {
      kEuclidean,        ///< the paper: ‖g − γ(T)‖
      kClosestApproach,  ///< goal in sight within reach: min_t ‖g − γ(t)‖ (fly through it)
      kCostToGo,         ///< guidance: the cost-to-go of γ(T) on the map (planning/guidance.h)
    };
    Kind kind = Kind::kEuclidean;
    double max_cost = 0.0;
    /// The takeover state's distance to the goal the way the vehicle must go [m]: along the
    /// guidance path (CostToGo) for kCostToGo, else the straight line.
    double to_goal_m = 0.0;
  };
  /// The outcome of one pass: the chosen primitive and its stop (null when none), and what
  /// the pass saw. It holds what it chose, so it stays valid whatever is built later.
  struct Selection {
    std::shared_ptr<const ForwardArcPrimitive> primitive, stop;
    double cost = 0.0;
    int index = -1;  ///< in library order
    int candidates = 0, feasible = 0;
    int count_collision = 0, count_unknown = 0, count_limits = 0;
    bool no_progress = false;  ///< feasible primitives existed, none lowered the cost enough
    std::vector<CandidateView> details;  ///< per primitive, when round details are kept
  };

  void DoReset(const FlatState& start, TimeNs t_ns) override;
  void DoSetGoal(const Eigen::Vector3d& p_WG) override;
  void DoAddDepthFrame(const DepthFrame& frame) override;
  void DoAddOdometry(const Odometry& odometry) override;
  PlanDiagnostics DoPlan(TimeNs t_ns, RoundView* round) override;
  FlatState DoReference(TimeNs t_ns) const override;

  // The stages of a round, in order (DoPlan).
  PlanDiagnostics CommitGoalStop(double t_k, const FlatState& S, RoundView* round);
  /// `t_s`: the takeover time t_k + t_p.
  std::vector<Pass> Passes(const FlatState& S, double t_s, const CostModel& cost) const;
  static bool IsNarrow(const Pass& pass) { return std::string(pass.name) == "narrow"; }
  /// The pass of a library at forward speed v from S, checked at `collision_radius_m` (the
  /// UnpinnedRadius of S): its look-ahead and blend.
  Pass MakePass(const char* name, const FlatState& S, double t_s, const LibraryOptions& base,
                double v, double collision_radius_m) const;
  CostModel Costs(const FlatState& S, bool goal_in_sight) const;
  /// Checks `pass` in cost order; primitives costing more than `cost_bound` are not checked,
  /// and with `first_only` the check stops at the first feasible one. Costs are taken at
  /// `cost_horizon_s` into each primitive (< 0: the pass's own horizon).
  Selection Select(const FlatState& S, const Pass& pass, const CostModel& cost,
                   double cost_bound = std::numeric_limits<double>::infinity(),
                   bool first_only = false, double cost_horizon_s = -1.0);
  PlanDiagnostics Commit(double t_k, const Pass& pass, Selection selection, RoundView* round);
  /// S is at rest (|v| < 5 cm/s, |a| < 0.1 m/s²).
  static bool AtRest(const FlatState& S);
  bool CanTurnInPlace(const FlatState& S) const;
  void CommitRecoveryTurn(double t_k, const FlatState& S, RoundView* round);

  // Helpers of Select.
  double Cost(const CostModel& model, const ForwardArcPrimitive& primitive, double horizon_s) const;
  CandidateVerdict Check(const Trajectory& trajectory, double horizon_s, double speed_bound_mps,
                         double r_coll);
  /// The primitive swings backwards or sideways out of view, or (adaptive speed) overshoots
  /// the cap, or overshoots the thin-obstacle cap by more than 5 %.
  bool OutOfLimits(const ForwardArcPrimitive& primitive) const;
  /// The radius a pass checks at from S: r_coll, or (pin_tolerance_m; pin_tolerance_slow_m up
  /// to the narrow pass's speed) the largest radius S is free at when that is within the
  /// tolerance below r_coll.
  double UnpinnedRadius(const FlatState& S, double r_coll) const;
  /// The pin tolerance in force at S: pin_tolerance_m, up to the narrow pass's speed the larger
  /// of it and pin_tolerance_slow_m.
  double PinTolerance(const FlatState& S) const;
  /// The time a round at t_s plans from: the nominal round time within round_slack_s of it
  /// (the last commit's t_k plus a whole number of periods), else t_s.
  double RoundTime(double t_s) const;
  /// Fills the round's always-kept fields from the schedule (rest time) and the guidance map.
  void RecordSchedule(RoundView* round) const;

  ForwardArcOptions options_;
  TimeNs period_ns_;
  DepthHistory history_;
  Guidance guidance_;
  Schedule schedule_;
  Eigen::Vector3d p_last_ = Eigen::Vector3d::Zero();  ///< the last takeover (or start) position
  bool goal_reached_ = false;
  double recovery_sense_ = 0.0;  ///< +1 / −1 while recovering, 0 otherwise
  /// The radius that verified the last committed primitive and stop [m] (the start: nominal).
  double verified_radius_m_ = 0.0;
  /// A fast start under way (adaptive speed): its blend ends at this time [s], at this speed.
  /// The next rounds at that speed blend to the same end, which continues the same polynomial
  /// exactly instead of re-blending from the middle of the acceleration (which overshoots).
  double start_blend_end_s_ = -std::numeric_limits<double>::infinity();
  double start_blend_speed_mps_ = 0.0;
  /// The last odometry (odometry_jump_m), if any since the last Reset.
  std::optional<Odometry> last_odometry_;
  int odometry_jumps_ = 0;
  double sight_focal_px_ = 0.0;  ///< the focal length sight_speed_mps_ is for
  double sight_speed_mps_ = std::numeric_limits<double>::infinity();
  std::vector<LibraryPrimitive> library_;  ///< scratch of Select (rebuilt every pass)
};

}  // namespace arcnav
