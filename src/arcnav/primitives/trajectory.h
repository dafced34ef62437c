#pragma once
// A reference trajectory evaluable at any time for the whole flat state (DESIGN §2).

#include "arcnav/common/flat_state.h"

namespace arcnav {

/// A trajectory over local time [0, duration_s()]. Evaluate accepts any finite t: before 0 it
/// returns the start state; past the end, each implementation documents its continuation
/// (a state at rest — a stop, a hover — stays at rest there, so "clamped" and "continued"
/// agree for it). Implementations are immutable after construction and safe to evaluate
/// from several threads.
class Trajectory {
 public:
  virtual ~Trajectory() = default;
  virtual double duration_s() const = 0;
  virtual FlatState Evaluate(double t_s) const = 0;
};

/// A state held forever (a hover): every derivative zero, yaw constant. Used as the initial
/// segment of a Schedule.
class HoverTrajectory final : public Trajectory {
 public:
  /// Keeps position and yaw of `state`; its derivatives are set to zero.
  explicit HoverTrajectory(const FlatState& state)
      : state_(FlatState::Hover(state.p_W, state.yaw)) {}
  double duration_s() const override { return 0.0; }
  FlatState Evaluate(double /*t_s*/) const override { return state_; }

 private:
  FlatState state_;
};

}  // namespace arcnav
