#pragma once
// A reference trajectory evaluable at any time for the whole flat state (DESIGN §2).

#include <memory>
#include <utility>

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

/// Another trajectory moved by a constant offset in W (every derivative unchanged): a committed
/// schedule re-expressed after the odometry's frame jumped (Schedule::Translate).
class TranslatedTrajectory final : public Trajectory {
 public:
  TranslatedTrajectory(std::shared_ptr<const Trajectory> inner, const Eigen::Vector3d& delta_W)
      : inner_(std::move(inner)), delta_W_(delta_W) {}
  double duration_s() const override { return inner_->duration_s(); }
  FlatState Evaluate(double t_s) const override {
    FlatState s = inner_->Evaluate(t_s);
    s.p_W += delta_W_;
    return s;
  }

 private:
  std::shared_ptr<const Trajectory> inner_;
  Eigen::Vector3d delta_W_;
};

}  // namespace arcnav
