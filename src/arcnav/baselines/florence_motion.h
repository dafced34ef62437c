#pragma once
// Florence's motion model (Florence, Carter, Tedrake, WAFR 2016; NanoMap, ICRA 2018; DESIGN §6):
// constant-acceleration motions reached through a jerk ramp from the current reference state,
// with a speed limit, and the emergency stop (maximal braking, ending at rest).
//
// A FlorenceMotion is a chain of constant-jerk pieces in W, so p, v and a are continuous
// everywhere and jerk is piecewise constant (snap is zero):
//   1. ramp:      [0, τ]         jerk (a_cmd − a0)/τ, so a goes linearly from a0 to a_cmd;
//   2. hold:      [τ, t_sat]     constant acceleration a_cmd;
//   3. ramp-down: [t_sat, t_sat+τ_d] jerk −a(t_sat)/τ_d, so a goes linearly to 0 (τ_d = τ
//                 except as below);
//   4. cruise:    [t_sat+τ_d, ∞) constant velocity.
// Pieces 3–4 exist only if the motion saturates. Speed limit: t_sat is the earliest time at
// which ramping the acceleration down over τ would leave the horizontal speed at exactly
// speed_limit_mps while that speed is growing (if t_sat < τ the ramp-down starts mid-ramp).
// When the start is already at or over that point (a replan taken mid-ramp-down), t_sat = 0
// and the ramp-down is shortened (to no less than 0.1·τ) so that it still ends at the limit;
// otherwise every replan would add a little overshoot. So a motion never ends faster than the
// limit unless it started faster than it (then it ends as close to it as that ramp allows). A
// motion that slows down is not saturated (its speed falls), and may later saturate in the other
// direction.
//
// Yaw tracks the horizontal velocity heading (the camera looks where the vehicle goes) when the
// horizontal speed is at least yaw_min_speed_mps, and holds the start yaw below it; yaw rate
// and acceleration are the analytic derivatives of the heading.
//
// Evaluate(t): before 0 the start state; any t >= 0 follows the pieces (past duration_s() the
// motion continues: a saturated or stopping motion cruises at constant velocity or rests; an
// unsaturated one keeps its constant acceleration). duration_s() is the planning horizon (or,
// for a stop, the time it reaches rest).

#include <limits>
#include <vector>

#include <Eigen/Core>

#include "arcnav/primitives/trajectory.h"

namespace arcnav {

/// Parameters shared by every motion of a round.
struct FlorenceMotionParams {
  double ramp_s = 0.2;             ///< jerk ramp τ [s], > 0
  double horizon_s = 1.5;          ///< duration_s() of acceleration motions [s], > 0
  double speed_limit_mps = 3.0;    ///< horizontal speed limit [m/s], > 0
  double yaw_min_speed_mps = 0.3;  ///< yaw tracks the heading at or above this speed [m/s]
};

class FlorenceMotion final : public Trajectory {
 public:
  /// A hover at p_W with the given yaw (zero motion forever).
  static FlorenceMotion Hold(const Eigen::Vector3d& p_W, double yaw);

  /// The constant-acceleration motion towards a_cmd_W [m/s²] from `start` (its p, v, a and yaw
  /// are used; its jerk is not matched). Pre-conditions (InputError): finite inputs, params
  /// positive.
  static FlorenceMotion Acceleration(const FlatState& start, const Eigen::Vector3d& a_cmd_W,
                                     const FlorenceMotionParams& params);

  /// Braking to rest at up to decel_mps2 [m/s²]: the acceleration ramps over τ to
  /// −decel·ŵ, holds, and ramps back to 0 over τ, where w = v0 + a0·τ/2 is the velocity the
  /// start would keep if its acceleration were ramped out; the hold time is |w|/decel (at least
  /// τ, then with a smaller deceleration), so the motion ends exactly at rest at duration_s().
  static FlorenceMotion Stop(const FlatState& start, double decel_mps2, double ramp_s,
                             double yaw_min_speed_mps);

  double duration_s() const override { return duration_s_; }
  FlatState Evaluate(double t_s) const override;

  /// The commanded acceleration a_cmd [m/s²] (Stop: the braking acceleration).
  const Eigen::Vector3d& command_W() const { return a_cmd_W_; }
  /// Start of the ramp-down [s]; +inf if the motion never saturates.
  double saturation_time_s() const { return t_sat_s_; }
  /// Piece boundaries [s] (the first is 0), for tests.
  std::vector<double> PieceStarts_s() const;

 private:
  struct Piece {
    double t0_s;
    Eigen::Vector3d p, v, a, j;  // state at t0 and the piece's jerk
  };
  FlorenceMotion() = default;
  void AddPiece(double t0_s, const Eigen::Vector3d& jerk);  // starts at the chain's state at t0
  Piece StateAt(double t_s) const;                          // p, v, a, j at t (j of its piece)

  std::vector<Piece> pieces_;
  double duration_s_ = 0.0;
  double t_sat_s_ = std::numeric_limits<double>::infinity();
  Eigen::Vector3d a_cmd_W_ = Eigen::Vector3d::Zero();
  double yaw0_ = 0.0;
  double yaw_min_speed_mps_ = 0.3;
};

}  // namespace arcnav
