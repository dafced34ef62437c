#include "arcnav/sim/trial.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {
namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// The first multiple of `tick` at or after t.
TimeNs CeilToTick(TimeNs t, TimeNs tick) { return ((t + tick - 1) / tick) * tick; }

// Time of the k-th event of a periodic stream with rate `rate_hz`, exact in integer ns.
TimeNs EventTime(long long k, double rate_hz) {
  return static_cast<TimeNs>(std::llround(static_cast<double>(k) * 1e9 / rate_hz));
}

Eigen::Vector3d RollPitchYaw(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d R = q.toRotationMatrix();
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return {roll, pitch, yaw};
}

}  // namespace

void TrialOptions::Validate(const std::string& path) const {
  CheckPositive(path + ".vehicle_radius_m", vehicle_radius_m);
  CheckPositive(path + ".goal_tolerance_m", goal_tolerance_m);
  CheckNonNegative(path + ".timeout_base_s", timeout_base_s);
  CheckNonNegative(path + ".timeout_factor", timeout_factor);
  CheckInRange(path + ".record_rate_hz", record_rate_hz, 1.0, 1000.0);
}

TrialResult RunTrial(const TrialSetup& setup, Planner* planner, const TrialOptions& options,
                     const TrialObservers& observers) {
  const auto wall_start = Clock::now();
  ARCNAV_THROW_UNLESS(setup.scene != nullptr && setup.scene->committed(),
                      "trial: the scene must be committed");
  ARCNAV_THROW_UNLESS(planner != nullptr, "trial: no planner");
  ARCNAV_THROW_UNLESS(
      setup.start_W.allFinite() && setup.goal_W.allFinite() && std::isfinite(setup.start_yaw_rad),
      "trial: start and goal must be finite");
  CheckPositive("trial.speed_mps", setup.speed_mps);
  options.Validate();
  setup.vehicle.Validate();

  const QuadrotorParams& qp = setup.vehicle.quadrotor;
  const TimeNs tick_ns = qp.physics_period_ns();
  const TimeNs control_ns = setup.vehicle.outer_period_ns();
  ARCNAV_THROW_UNLESS(control_ns % tick_ns == 0,
                      "trial: controller period "
                          << control_ns << " ns is not a multiple of the physics period " << tick_ns
                          << " ns");
  const double dt_s = ToSeconds(tick_ns);
  const TimeNs plan_ns = planner->period_ns();
  ARCNAV_THROW_UNLESS(plan_ns > 0, "trial: planner period must be positive");
  const TimeNs record_ns = FromSeconds(1.0 / options.record_rate_hz);

  DepthCamera camera(setup.camera);
  Quadrotor quad(qp, QuadrotorState::Hover(qp, setup.start_W, setup.start_yaw_rad));
  CascadedController controller(qp, setup.vehicle.controller);

  const FlatState start_ref = FlatState::Hover(setup.start_W, setup.start_yaw_rad);
  planner->Reset(start_ref, 0);
  planner->SetGoal(setup.goal_W);

  TrialResult result;
  const double distance_m = (setup.goal_W - setup.start_W).norm();
  result.time_limit_s = options.TimeLimit_s(distance_m, setup.speed_mps);
  const TimeNs limit_ns = FromSeconds(result.time_limit_s);

  MetricsRecorder metrics(setup.goal_W, options.vehicle_radius_m);
  long long frame_k = 0, plan_k = 0;
  TimeNs next_frame = 0, next_plan = 0, next_control = 0, next_record = 0;
  FlatState reference = start_ref;
  TrialOutcome outcome = TrialOutcome::kTimeout;
  TimeNs t = 0;
  // For the failure mode: round times without a feasible plan, goal distance once a second.
  std::vector<double> no_feasible_t_s, round_t_s;
  std::vector<std::pair<double, double>> goal_distance_1hz;
  TimeNs next_progress = 0;
  for (;;) {
    const QuadrotorState& state = quad.state();
    const Eigen::Isometry3d X_WB = Eigen::Translation3d(state.p_WB) * state.q_WB;
    if (t >= next_frame) {
      const auto t0 = Clock::now();
      const DepthFrame frame = camera.Render(*setup.scene, X_WB, t);
      const auto t1 = Clock::now();
      planner->AddDepthFrame(frame);
      result.render_wall_s += std::chrono::duration<double>(t1 - t0).count();
      result.planner_wall_s += SecondsSince(t1);
      ++result.frames;
      if (observers.on_frame) observers.on_frame(frame);
      next_frame = CeilToTick(EventTime(++frame_k, setup.camera.rate_hz), tick_ns);
    }
    const bool control_tick = t >= next_control;
    if (control_tick) planner->AddOdometry(ToOdometry(state, t));
    if (t >= next_plan) {
      const auto t0 = Clock::now();
      PlanDiagnostics d = planner->Plan(t);
      d.compute_ms = SecondsSince(t0) * 1e3;
      result.planner_wall_s += d.compute_ms * 1e-3;
      metrics.AddPlanRound(d);
      round_t_s.push_back(ToSeconds(t));
      if (d.status == PlanStatus::kNoFeasiblePlan) no_feasible_t_s.push_back(ToSeconds(t));
      if (observers.on_round) observers.on_round(t, d);
      if (observers.on_planner) observers.on_planner(t, *planner);
      next_plan = CeilToTick(++plan_k * plan_ns, tick_ns);
    }
    if (control_tick) {
      reference = planner->Reference(t);
      ARCNAV_THROW_UNLESS(reference.AllFinite(),
                          planner->name() << ": non-finite reference at t=" << ToSeconds(t));
      controller.UpdateOuter(state, reference);
      metrics.AddReferenceSample(ToSeconds(t), reference);
      next_control += control_ns;
    }
    if (t >= next_record) {
      TrialSample s;
      s.t_s = ToSeconds(t);
      s.p_WB = state.p_WB;
      s.v_WB = state.v_WB;
      s.p_ref_W = reference.p_W;
      s.v_ref_W = reference.v_W;
      s.rpy_rad = RollPitchYaw(state.q_WB);
      s.yaw_ref_rad = reference.yaw;
      result.trajectory.push_back(s);
      next_record += record_ns;
    }

    quad.Step(dt_s, controller.RotorCommands(quad.state()));
    t += tick_ns;

    const QuadrotorState& after = quad.state();
    ARCNAV_THROW_UNLESS(after.AllFinite(),
                        "trial: vehicle state became non-finite at t=" << ToSeconds(t));
    const double distance = setup.scene->DistanceToSurface(after.p_WB);
    metrics.AddVehicleSample(ToSeconds(t), after.p_WB, after.v_WB, distance, reference.p_W);
    if (t >= next_progress) {
      goal_distance_1hz.emplace_back(ToSeconds(t), (after.p_WB - setup.goal_W).norm());
      next_progress += FromSeconds(1.0);
    }
    if (distance < options.vehicle_radius_m) {
      outcome = TrialOutcome::kCollision;
      result.collision_reference_clearance_m =
          setup.scene->DistanceToSurface(reference.p_W) - options.vehicle_radius_m;
      result.collision_tracking_error_m = (after.p_WB - reference.p_W).norm();
      constexpr double kTrackingM = 0.05, kRestMps = 0.05;
      if (result.collision_reference_clearance_m > 0.0 &&
          result.collision_tracking_error_m > kTrackingM) {
        result.failure_mode = "collision_tracking";
      } else if (reference.v_W.norm() < kRestMps) {
        result.failure_mode = "collision_at_rest";
      } else {
        result.failure_mode = "collision_while_committed";
      }
      break;
    }
    if ((after.p_WB - setup.goal_W).norm() < options.goal_tolerance_m) {
      outcome = TrialOutcome::kSuccess;
      break;
    }
    if (t >= limit_ns) {
      outcome = TrialOutcome::kTimeout;
      const double t_end = ToSeconds(t);
      const auto count_since = [](const std::vector<double>& v, double t0) {
        return static_cast<double>(v.end() - std::lower_bound(v.begin(), v.end(), t0));
      };
      const double rounds10 = count_since(round_t_s, t_end - 10.0);
      const double stuck10 = count_since(no_feasible_t_s, t_end - 10.0);
      double progress20 = 0.0;
      for (const auto& [ts, dist] : goal_distance_1hz) {
        if (ts >= t_end - 20.0) {
          progress20 = dist - (after.p_WB - setup.goal_W).norm();
          break;
        }
      }
      if (rounds10 > 0 && stuck10 >= 0.5 * rounds10) {
        result.failure_mode = "stuck_no_feasible";
      } else if (progress20 < 2.0) {
        result.failure_mode = "no_progress";
      } else {
        result.failure_mode = "too_slow";
      }
      break;
    }
  }
  result.sim_time_s = ToSeconds(t);
  result.metrics = metrics.Finish(outcome, ToSeconds(t));
  result.wall_time_s = SecondsSince(wall_start);
  return result;
}

}  // namespace arcnav
