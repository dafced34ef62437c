#include "arcnav/sim/trial.h"

#include <chrono>

#include "arcnav/common/check.h"

namespace arcnav {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// The first multiple of `tick` at or after t.
TimeNs CeilToTick(TimeNs t, TimeNs tick) { return ((t + tick - 1) / tick) * tick; }

}  // namespace

TrialResult RunTrial(const SimulatorSetup& setup, Planner* planner,
                     const TrialObservers& observers) {
  const auto wall_start = Clock::now();
  ARCNAV_THROW_UNLESS(planner != nullptr, "trial: no planner");
  Simulator sim(setup);
  const TimeNs plan_ns = planner->period_ns();
  ARCNAV_THROW_UNLESS(plan_ns > 0, "trial: planner period must be positive");
  planner->Reset(FlatState::Hover(setup.start_W, setup.start_yaw_rad), 0);
  planner->SetGoal(setup.goal_W);

  TrialResult result;
  long long plan_k = 0;
  TimeNs next_plan = 0;
  FlatState reference;
  while (!sim.done()) {
    const TimeNs t = sim.t_ns();
    if (sim.FrameDue()) {
      const auto t0 = Clock::now();
      const DepthFrame frame = sim.RenderFrame();
      const auto t1 = Clock::now();
      planner->AddDepthFrame(frame);
      result.render_wall_s += std::chrono::duration<double>(t1 - t0).count();
      result.planner_wall_s += SecondsSince(t1);
      ++result.frames;
      if (observers.on_frame) observers.on_frame(frame);
    }
    const bool control_tick = sim.ControlDue();
    if (control_tick) planner->AddOdometry(sim.CurrentOdometry());
    if (t >= next_plan) {
      const PlanDiagnostics d = planner->Plan(t);
      result.planner_wall_s += d.compute_ms * 1e-3;
      sim.RecordRound(planner->last_round());
      if (observers.on_round) observers.on_round(*planner);
      if (observers.on_round_truth) {
        observers.on_round_truth(*planner, sim.state(), sim.EstimatedState());
      }
      next_plan = CeilToTick(++plan_k * plan_ns, sim.physics_period_ns());
    }
    if (control_tick) {
      reference = planner->Reference(t);
      ARCNAV_THROW_UNLESS(reference.AllFinite(),
                          planner->name() << ": non-finite reference at t=" << ToSeconds(t));
    }
    sim.Step(reference);
  }
  static_cast<SimulatorResult&>(result) = sim.Result();
  result.wall_time_s = SecondsSince(wall_start);
  return result;
}

}  // namespace arcnav
