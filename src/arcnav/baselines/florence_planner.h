#pragma once
// The Florence baseline (Florence, Carter, Tedrake, WAFR 2016; Florence et al., NanoMap, ICRA
// 2018) behind the common Planner interface, as the paper (Lee et al. 2024, §IV) ran it: no
// "dolphin" oscillation, no z-modulating motions (altitude held). DESIGN §6.
//
// Every period (default 30 Hz, one round per depth frame) from the committed reference S = Σ(t):
//   1. the motion library (florence_motion.h): the best goal-seeking acceleration, zero
//      acceleration, and circles of horizontal accelerations at radii
//      {1, 0.6, 0.4, 0.15}·a_max × 16 headings (66 motions), each reached through a 0.2 s jerk
//      ramp and saturated at the desired speed. a_max grows with speed:
//        a_max(v) = min(accel_max_mps2, accel_base_mps2 + accel_gain_per_s·|v_h|).
//      The goal-seeking acceleration drives the velocity towards v_des·ĝ (ĝ: horizontal unit
//      vector to the goal): a = sat_{a_max}(goal_gain_per_s·(v_des·ĝ − v_h)).
//   2. each motion is sampled at `samples` times t_i = i·horizon/samples, i = 1..samples, and
//      every sample gets a collision probability from the depth history (NanoMap query):
//        - seen free by frame i (Query's answering frame) with nearest obstacle point at d:
//            p = Φ((r − d)/σ),  σ² = σ_depth(z)² + σ_prop(i)²,
//          the probability that the nearest obstacle point, displaced by a Gaussian error of
//          standard deviation σ along the line to the sample, lies inside the robot's sphere
//          of radius r = robot_radius_m. σ_depth(z) = depth_sigma_m + depth_sigma_per_m2·z²
//          (stereo error grows with the square of the depth z of the sample in that frame);
//          σ_prop is the uncertainty propagated through the chain of relative transforms
//          from the newest frame to frame i (see FlorenceUncertainty);
//        - behind, outside the field of view or beyond range in every frame: p_fov (0.5);
//        - occluded: p_occluded (0.999); no data: p_fov.
//      combined per motion as P = 1 − Π(1 − p_i).
//   3. the objective J = (w_goal·progress + w_speed·speed)·(1 − P) − collision_weight·P with
//      progress = |g − p(0)|_h − |g − p(T)|_h [m] and speed = −| |v_h(T)| − v_des | [m/s];
//      the motion with the largest J is committed from t.
//   4. emergency stop: if every motion has P >= emergency_threshold (0.6), the planner commits
//      a maximal braking manoeuvre at a large tilt (deceleration g·tan(emergency_tilt_rad)) and
//      keeps it for its whole duration, returning kEmergencyStop on every round meanwhile. The
//      simulated controller clips tilt at 45°: like the paper's vehicle, it cannot track such a
//      stop exactly.
// Terminal behaviour: when S is within goal_tolerance_m of the goal, a stop at
// accel_max_mps2 is committed and rounds return kGoalReached.
//
// Odometry is validated and otherwise unused: the planner plans from its own reference.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "arcnav/baselines/florence_motion.h"
#include "arcnav/perception/depth_history.h"
#include "arcnav/planning/planner.h"

namespace arcnav {

/// Model of the uncertainty carried from the newest frame (0) to an older answering frame i:
///   σ_prop(i)² = i·sigma_per_frame_m² + (drift_per_m·|t_C0Ci|)² + (drift_per_rad·θ_C0Ci·z)²
/// where t_C0Ci and θ_C0Ci are the translation and rotation angle of the relative transform
/// X_C0Ci (NanoMap's edges; odometry error accumulates with the distance and the rotation
/// travelled) and z the sample's depth in frame i (a rotation error moves far points more).
/// In frame 0 (the newest) σ_prop = 0. NanoMap's own propagation (disabled in the paper) grows
/// a covariance per edge the same way.
struct FlorenceUncertainty {
  double sigma_per_frame_m = 0.01;  ///< per-edge random-walk std [m], >= 0
  double drift_per_m = 0.02;        ///< std per metre of relative translation [-], >= 0
  double drift_per_rad = 0.02;      ///< std per radian of relative rotation [rad/rad], >= 0

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("sigma_per_frame_m", &sigma_per_frame_m);
    a->Visit("drift_per_m", &drift_per_m);
    a->Visit("drift_per_rad", &drift_per_rad);
  }
  void Validate(const std::string& path) const;
};

/// Florence parameters. Defaults: DESIGN §6 and the papers; see config/florence.yaml.
struct FlorenceOptions {
  double speed_mps = 3.0;         ///< desired speed v_des, also the speed limit [m/s]
  double period_s = 1.0 / 30.0;   ///< planning period: one round per depth frame [s]
  double horizon_s = 1.5;         ///< motion horizon T [s]
  int samples = 20;               ///< collision samples per motion
  double jerk_ramp_s = 0.2;       ///< jerk ramp τ to the commanded acceleration [s]
  double accel_base_mps2 = 3.0;   ///< a_max at rest [m/s²]
  double accel_gain_per_s = 1.0;  ///< a_max growth per m/s of horizontal speed [1/s]
  double accel_max_mps2 = 8.0;    ///< cap of a_max [m/s²]
  std::vector<double> circle_radii = {1.0, 0.6, 0.4, 0.15};  ///< circle radii as fractions of a_max
  int circle_headings = 16;                                  ///< headings per circle
  double goal_gain_per_s = 2.0;       ///< gain of the goal-seeking acceleration [1/s]
  double robot_radius_m = 0.45;       ///< r: vehicle sphere (0.3 m) plus tracking margin [m]
  double depth_sigma_m = 0.05;        ///< depth noise std at zero depth [m]
  double depth_sigma_per_m2 = 0.002;  ///< quadratic growth of depth noise [1/m]
  FlorenceUncertainty uncertainty;    ///< propagation to older frames
  double p_fov = 0.5;                 ///< probability for behind / outside view / beyond range
  double p_occluded = 0.999;          ///< probability for occluded samples
  double goal_weight = 1.0;           ///< w_goal [1/m]
  double speed_weight = 1.0;          ///< w_speed [s/m]
  double collision_weight = 10000.0;  ///< weight of P in the objective
  double emergency_threshold = 0.6;   ///< emergency stop when every motion's P >= this
  double emergency_tilt_rad = 1.0471975511965976;  ///< 60°: braking at g·tan(tilt)
  double gravity_mps2 = 9.81;
  double yaw_min_speed_mps = 0.3;  ///< yaw tracks the velocity heading above this [m/s]
  double goal_tolerance_m = 1.0;   ///< terminal stop this close to the goal [m]
  DepthHistoryOptions history;     ///< the NanoMap-style depth history (1 s, 30 frames)
  /// The vehicle's radius [m]: vehicle.radius_m, set by the planner factory (not a key of this
  /// section). The history's own neighbourhood is it; robot_radius_m must be at least it.
  double vehicle_radius_m = 0.3;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("speed_mps", &speed_mps);
    a->Visit("period_s", &period_s);
    a->Visit("horizon_s", &horizon_s);
    a->Visit("samples", &samples);
    a->Visit("jerk_ramp_s", &jerk_ramp_s);
    a->Visit("accel_base_mps2", &accel_base_mps2);
    a->Visit("accel_gain_per_s", &accel_gain_per_s);
    a->Visit("accel_max_mps2", &accel_max_mps2);
    a->Visit("circle_radii", &circle_radii);
    a->Visit("circle_headings", &circle_headings);
    a->Visit("goal_gain_per_s", &goal_gain_per_s);
    a->Visit("robot_radius_m", &robot_radius_m);
    a->Visit("depth_sigma_m", &depth_sigma_m);
    a->Visit("depth_sigma_per_m2", &depth_sigma_per_m2);
    a->Visit("uncertainty", &uncertainty);
    a->Visit("p_fov", &p_fov);
    a->Visit("p_occluded", &p_occluded);
    a->Visit("goal_weight", &goal_weight);
    a->Visit("speed_weight", &speed_weight);
    a->Visit("collision_weight", &collision_weight);
    a->Visit("emergency_threshold", &emergency_threshold);
    a->Visit("emergency_tilt_rad", &emergency_tilt_rad);
    a->Visit("gravity_mps2", &gravity_mps2);
    a->Visit("yaw_min_speed_mps", &yaw_min_speed_mps);
    a->Visit("goal_tolerance_m", &goal_tolerance_m);
    a->Visit("history", &history);
  }
  /// Throws InputError naming the key (e.g. "florence.samples").
  void Validate(const std::string& path = "florence") const;

  /// a_max(v) [m/s²] at horizontal speed v [m/s] (the rule above).
  double MaxAccel(double speed_mps) const;
  /// Number of motions: 2 + |circle_radii|·circle_headings (66 with the defaults).
  int MotionCount() const { return 2 + static_cast<int>(circle_radii.size()) * circle_headings; }
};

/// p = Φ((r − d)/σ): collision probability of a sample whose nearest obstacle point is d [m]
/// away, for robot radius r [m] and total std σ [m] > 0. In [0, 1], non-increasing in d.
double FlorenceCollisionProbability(double distance_m, double robot_radius_m, double sigma_m);

/// 1 − Π(1 − p_i), each p_i clamped to [0, 1].
double CombineProbabilities(const std::vector<double>& p);

/// The commanded accelerations of the library from `start` [m/s², W, z = 0], in library order:
/// index 0 the goal-seeking one, 1 zero, then circle by circle (radii in order), heading k at
/// angle 2πk/headings from +x_W.
std::vector<Eigen::Vector3d> FlorenceCommands(const FlatState& start, const Eigen::Vector3d& p_WG,
                                              const FlorenceOptions& options);

/// Per-motion details of the last round.
struct FlorenceMotionRecord {
  Eigen::Vector3d a_cmd_W = Eigen::Vector3d::Zero();
  double probability = 0.0;  ///< P of the motion
  double objective = 0.0;    ///< J
};

struct FlorenceRound {
  FlatState start;                            ///< S = Σ(t_k)
  std::vector<FlorenceMotionRecord> motions;  ///< empty on rounds that evaluate nothing
  int chosen = -1;
  double min_probability = 1.0;      ///< smallest P over the motions
  bool emergency_triggered = false;  ///< this round started an emergency stop
};

class FlorencePlanner final : public Planner {
 public:
  /// Throws InputError if options fail Validate().
  explicit FlorencePlanner(const FlorenceOptions& options = {});

  std::string name() const override { return "florence"; }
  TimeNs period_ns() const override { return period_ns_; }

  /// Collision probability of the point p_W [m, W] against the current history (step 2
  /// above); one history query, its nearest-point search cut off at r + 8σ (beyond which
  /// p < 7e-16).
  double SampleProbability(const Eigen::Vector3d& p_W) const;
  /// σ of step 2 for a sample at depth z_m [m] in the answering frame frame_index.
  double SampleSigma(int frame_index, double z_m) const;
  static constexpr double kProbabilityCutoffSigmas = 8.0;

  const FlorenceOptions& options() const { return options_; }
  const DepthHistory& history() const { return history_; }
  const FlorenceMotion& committed() const { return committed_; }
  TimeNs committed_start_ns() const { return committed_start_ns_; }
  /// Florence's own record of the last round (motions' probabilities and objectives); the
  /// generic view is Planner::last_round().
  const FlorenceRound& florence_round() const { return round_; }
  /// Emergency stops triggered since Reset.
  int emergency_stop_count() const { return emergency_stop_count_; }

 private:
  void DoReset(const FlatState& start, TimeNs t_ns) override;
  void DoSetGoal(const Eigen::Vector3d& p_WG) override;
  void DoAddDepthFrame(const DepthFrame& frame) override;
  PlanDiagnostics DoPlan(TimeNs t_ns, RoundView* view) override;
  FlatState DoReference(TimeNs t_ns) const override;

  FlorenceOptions options_;
  TimeNs period_ns_;
  DepthHistory history_;
  FlorenceMotion committed_;
  TimeNs committed_start_ns_ = 0;
  TimeNs emergency_until_ns_ = 0;  // an emergency stop is held while t < this
  bool in_emergency_ = false;
  bool goal_reached_ = false;
  int emergency_stop_count_ = 0;
  FlorenceRound round_;
};

}  // namespace arcnav
