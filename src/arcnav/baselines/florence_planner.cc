#include "arcnav/baselines/florence_planner.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {

void FlorenceUncertainty::Validate(const std::string& path) const {
  CheckInRange(path + ".sigma_per_frame_m", sigma_per_frame_m, 0.0, 10.0);
  CheckInRange(path + ".drift_per_m", drift_per_m, 0.0, 10.0);
  CheckInRange(path + ".drift_per_rad", drift_per_rad, 0.0, 10.0);
}

void FlorenceOptions::Validate(const std::string& path) const {
  CheckInRange(path + ".speed_mps", speed_mps, 0.1, 30.0);
  CheckInRange(path + ".period_s", period_s, 1e-3, 1.0);
  CheckInRange(path + ".horizon_s", horizon_s, 0.1, 10.0);
  ARCNAV_THROW_UNLESS(period_s < horizon_s, path << ".period_s (" << period_s
                                                 << ") must be shorter than " << path
                                                 << ".horizon_s (" << horizon_s << ")");
  CheckAtLeast(path + ".samples", samples, 1);
  CheckInRange(path + ".jerk_ramp_s", jerk_ramp_s, 1e-3, 5.0);
  CheckInRange(path + ".accel_base_mps2", accel_base_mps2, 0.01, 100.0);
  CheckInRange(path + ".accel_gain_per_s", accel_gain_per_s, 0.0, 100.0);
  CheckInRange(path + ".accel_max_mps2", accel_max_mps2, accel_base_mps2, 100.0);
  ARCNAV_THROW_UNLESS(!circle_radii.empty(), path << ".circle_radii: must not be empty");
  for (std::size_t i = 0; i < circle_radii.size(); ++i) {
    CheckInRange(path + ".circle_radii[" + std::to_string(i) + "]", circle_radii[i], 1e-6, 1.0);
  }
  CheckAtLeast(path + ".circle_headings", circle_headings, 1);
  CheckInRange(path + ".goal_gain_per_s", goal_gain_per_s, 1e-3, 100.0);
  CheckInRange(path + ".robot_radius_m", robot_radius_m, 0.01, 10.0);
  CheckInRange(path + ".depth_sigma_m", depth_sigma_m, 1e-4, 10.0);
  CheckInRange(path + ".depth_sigma_per_m2", depth_sigma_per_m2, 0.0, 10.0);
  uncertainty.Validate(path + ".uncertainty");
  CheckInRange(path + ".p_fov", p_fov, 0.0, 1.0);
  CheckInRange(path + ".p_occluded", p_occluded, 0.0, 1.0);
  CheckInRange(path + ".goal_weight", goal_weight, 0.0, 1e6);
  CheckInRange(path + ".speed_weight", speed_weight, 0.0, 1e6);
  CheckInRange(path + ".collision_weight", collision_weight, 0.0, 1e9);
  CheckInRange(path + ".emergency_threshold", emergency_threshold, 0.0, 1.0);
  CheckInRange(path + ".emergency_tilt_rad", emergency_tilt_rad, 0.01, 1.5);
  CheckInRange(path + ".gravity_mps2", gravity_mps2, 0.1, 100.0);
  CheckInRange(path + ".yaw_min_speed_mps", yaw_min_speed_mps, 0.0, 10.0);
  CheckPositive(path + ".goal_tolerance_m", goal_tolerance_m);
  history.Validate(path + ".history");
  CheckInRange("vehicle.radius_m", vehicle_radius_m, 0.01, 10.0);
  ARCNAV_THROW_UNLESS(robot_radius_m >= vehicle_radius_m,
                      path << ".robot_radius_m (" << robot_radius_m
                           << ") must be at least the vehicle's radius vehicle.radius_m ("
                           << vehicle_radius_m << ")");
}

namespace {
FlorenceOptions WithVehicleRadius(FlorenceOptions o) {
  o.Validate();
  o.history.self_radius_m = o.vehicle_radius_m;
  return o;
}
}  // namespace

double FlorenceOptions::MaxAccel(double speed_mps) const {
  return std::min(accel_max_mps2, accel_base_mps2 + accel_gain_per_s * std::abs(speed_mps));
}

double FlorenceCollisionProbability(double distance_m, double robot_radius_m, double sigma_m) {
  if (std::isnan(distance_m)) return 1.0;
  return std::clamp(0.5 * std::erfc((distance_m - robot_radius_m) / (std::sqrt(2.0) * sigma_m)),
                    0.0, 1.0);
}

double CombineProbabilities(const std::vector<double>& p) {
  double free = 1.0;
  for (double x : p) free *= 1.0 - std::clamp(x, 0.0, 1.0);
  return 1.0 - free;
}

std::vector<Eigen::Vector3d> FlorenceCommands(const FlatState& start, const Eigen::Vector3d& p_WG,
                                              const FlorenceOptions& o) {
  const Eigen::Vector2d v_h = start.v_W.head<2>();
  const double a_max = o.MaxAccel(v_h.norm());
  std::vector<Eigen::Vector3d> out;
  out.reserve(o.MotionCount());
  const Eigen::Vector2d to_goal = (p_WG - start.p_W).head<2>();
  const Eigen::Vector2d g_hat =
      to_goal.norm() > 1e-9 ? Eigen::Vector2d(to_goal.normalized()) : Eigen::Vector2d::Zero();
  Eigen::Vector2d a_goal = o.goal_gain_per_s * (o.speed_mps * g_hat - v_h);
  if (a_goal.norm() > a_max) a_goal *= a_max / a_goal.norm();
  out.emplace_back(a_goal.x(), a_goal.y(), 0.0);
  out.emplace_back(Eigen::Vector3d::Zero());
  for (double r : o.circle_radii) {
    for (int k = 0; k < o.circle_headings; ++k) {
      const double th = 2.0 * M_PI * k / o.circle_headings;
      out.emplace_back(r * a_max * std::cos(th), r * a_max * std::sin(th), 0.0);
    }
  }
  return out;
}

FlorencePlanner::FlorencePlanner(const FlorenceOptions& options)
    : options_(WithVehicleRadius(options)),
      period_ns_(FromSeconds(options_.period_s)),
      history_(options_.history),
      committed_(FlorenceMotion::Hold(Eigen::Vector3d::Zero(), 0.0)) {
  Reset(FlatState(), 0);
}

void FlorencePlanner::DoReset(const FlatState& start, TimeNs t_ns) {
  history_.Clear();
  committed_ = FlorenceMotion::Hold(start.p_W, start.yaw);
  committed_start_ns_ = t_ns;
  emergency_until_ns_ = t_ns;
  in_emergency_ = false;
  goal_reached_ = false;
  emergency_stop_count_ = 0;
  round_ = FlorenceRound();
}

void FlorencePlanner::DoSetGoal(const Eigen::Vector3d& /*p_WG*/) { goal_reached_ = false; }

void FlorencePlanner::DoAddDepthFrame(const DepthFrame& frame) { history_.Insert(frame); }

FlatState FlorencePlanner::DoReference(TimeNs t_ns) const {
  return committed_.Evaluate(ToSeconds(t_ns - committed_start_ns_));
}

double FlorencePlanner::SampleSigma(int frame_index, double z_m) const {
  const FlorenceOptions& o = options_;
  const double s_depth = o.depth_sigma_m + o.depth_sigma_per_m2 * z_m * z_m;
  double var = s_depth * s_depth;
  if (frame_index > 0) {
    const Eigen::Isometry3d X_C0Ci = history_.X_CiCj(0, frame_index);
    const double t = X_C0Ci.translation().norm();
    const double th = Eigen::AngleAxisd(X_C0Ci.linear()).angle();
    const FlorenceUncertainty& u = o.uncertainty;
    var += frame_index * u.sigma_per_frame_m * u.sigma_per_frame_m +
           std::pow(u.drift_per_m * t, 2) + std::pow(u.drift_per_rad * th * z_m, 2);
  }
  return std::sqrt(var);
}

double FlorencePlanner::SampleProbability(const Eigen::Vector3d& p_W) const {
  const FlorenceOptions& o = options_;
  // The nearest obstacle point matters only within r + 8σ: beyond, p < 7e-16, which does not
  // change 1 − p in double precision. The search stops there (the ground, or a trunk two metres
  // away, no longer costs a wide branch-and-bound).
  double sigma = 0.0;
  const QueryResult q = history_.Query(p_W, [&](int frame_index, const Eigen::Vector3d& p_C) {
    sigma = SampleSigma(frame_index, std::max(0.0, p_C.z()));
    return o.robot_radius_m + kProbabilityCutoffSigmas * sigma;
  });
  switch (q.status) {
    case QueryStatus::kFree:
    case QueryStatus::kNearObstacle:
      if (!std::isfinite(q.nearest_distance_m)) return 0.0;
      return FlorenceCollisionProbability(q.nearest_distance_m, o.robot_radius_m, sigma);
    case QueryStatus::kOccluded:
      return o.p_occluded;
    case QueryStatus::kOutsideView:
    case QueryStatus::kBeyondRange:
    case QueryStatus::kBehind:
    case QueryStatus::kNoData:
      return o.p_fov;
  }
  return 1.0;
}

PlanDiagnostics FlorencePlanner::DoPlan(TimeNs t_ns, RoundView* view) {
  PlanDiagnostics d;
  const std::int64_t queries_before = history_.query_count();
  auto finish = [&](PlanStatus status, const char* reason = "") {
    d.status = status;
    d.reason = reason;
    d.queries = history_.query_count() - queries_before;
    return d;
  };
  const FlorenceOptions& o = options_;
  round_ = FlorenceRound();
  const FlatState S = DoReference(t_ns);
  round_.start = S;
  view->takeover = S;
  if (in_emergency_) {
    if (t_ns < emergency_until_ns_) return finish(PlanStatus::kEmergencyStop, "braking");
    in_emergency_ = false;
  }
  if (goal_reached_) return finish(PlanStatus::kGoalReached, "stopped at the goal");
  if (!goal() || history_.empty()) {
    return finish(PlanStatus::kWaitingForData, !goal() ? "no goal yet" : "no depth frame yet");
  }
  const Eigen::Vector3d& g = *goal();
  if ((S.p_W - g).norm() < o.goal_tolerance_m) {
    committed_ = FlorenceMotion::Stop(S, o.accel_max_mps2, o.jerk_ramp_s, o.yaw_min_speed_mps);
    committed_start_ns_ = t_ns;
    goal_reached_ = true;
    view->committed = true;
    return finish(PlanStatus::kGoalReached, "stop at the goal");
  }

  const FlorenceMotionParams params{o.jerk_ramp_s, o.horizon_s, o.speed_mps, o.yaw_min_speed_mps};
  const std::vector<Eigen::Vector3d> commands = FlorenceCommands(S, g, o);
  const double dist0 = (g - S.p_W).head<2>().norm();
  std::vector<double> p(o.samples);
  round_.motions.resize(commands.size());
  const bool details = keeps_round_details();
  if (details) view->candidates.resize(commands.size());
  double best = -std::numeric_limits<double>::infinity();
  int chosen = -1;
  std::optional<FlorenceMotion> chosen_motion;
  for (std::size_t m = 0; m < commands.size(); ++m) {
    FlorenceMotion motion = FlorenceMotion::Acceleration(S, commands[m], params);
    for (int i = 0; i < o.samples; ++i) {
      p[i] = SampleProbability(motion.Evaluate(o.horizon_s * (i + 1) / o.samples).p_W);
    }
    const double P = CombineProbabilities(p);
    const FlatState end = motion.Evaluate(o.horizon_s);
    const double progress = dist0 - (g - end.p_W).head<2>().norm();
    const double speed = -std::abs(end.v_W.head<2>().norm() - o.speed_mps);
    const double J =
        (o.goal_weight * progress + o.speed_weight * speed) * (1.0 - P) - o.collision_weight * P;
    round_.motions[m] = {commands[m], P, J};
    round_.min_probability = std::min(round_.min_probability, P);
    ++d.candidates_evaluated;
    const bool feasible = P < o.emergency_threshold;
    if (feasible) {
      ++d.feasible_count;
    } else {
      ++view->count_collision;
    }
    if (details) {
      CandidateView& c = view->candidates[m];
      c.trajectory = std::make_shared<const FlorenceMotion>(motion);
      c.verdict = feasible ? CandidateVerdict::kFeasible : CandidateVerdict::kCollision;
      c.cost = -J;
    }
    if (J > best) {  // ties keep the earlier motion (the goal-seeking one first)
      best = J;
      chosen = static_cast<int>(m);
      chosen_motion = std::move(motion);
    }
  }
  if (d.feasible_count == 0) {
    const double decel = o.gravity_mps2 * std::tan(o.emergency_tilt_rad);
    committed_ = FlorenceMotion::Stop(S, decel, o.jerk_ramp_s, o.yaw_min_speed_mps);
    committed_start_ns_ = t_ns;
    emergency_until_ns_ = t_ns + FromSeconds(committed_.duration_s());
    in_emergency_ = true;
    round_.emergency_triggered = true;
    ++emergency_stop_count_;
    view->committed = true;
    return finish(PlanStatus::kEmergencyStop, "every motion's collision probability is too high");
  }
  committed_ = std::move(*chosen_motion);
  committed_start_ns_ = t_ns;
  round_.chosen = chosen;
  view->chosen = chosen;
  view->committed = true;
  d.chosen_index = chosen;
  d.cost = -best;
  return finish(PlanStatus::kCommitted);
}

}  // namespace arcnav
