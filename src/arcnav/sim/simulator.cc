#include "arcnav/sim/simulator.h"

#include <algorithm>
#include <cmath>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"

namespace arcnav {
namespace {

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

// Validates the setup before any member is built from it.
const SimulatorSetup& Checked(const SimulatorSetup& setup) {
  ARCNAV_THROW_UNLESS(setup.scene != nullptr && setup.scene->committed(),
                      "simulator: the scene must be committed");
  ARCNAV_THROW_UNLESS(
      setup.start_W.allFinite() && setup.goal_W.allFinite() && std::isfinite(setup.start_yaw_rad),
      "simulator: start and goal must be finite");
  CheckPositive("speed_mps", setup.speed_mps);
  setup.trial.Validate();
  setup.vehicle.Validate();
  setup.camera.Validate();
  setup.sensing.Validate();
  const TimeNs tick_ns = setup.vehicle.quadrotor.physics_period_ns();
  const TimeNs control_ns = setup.vehicle.outer_period_ns();
  ARCNAV_THROW_UNLESS(control_ns % tick_ns == 0,
                      "vehicle.controller.outer_rate_hz: the controller period "
                          << control_ns << " ns is not a multiple of the physics period " << tick_ns
                          << " ns");
  return setup;
}

}  // namespace

void TrialOptions::Validate(const std::string& path) const {
  CheckPositive(path + ".goal_tolerance_m", goal_tolerance_m);
  CheckNonNegative(path + ".timeout_base_s", timeout_base_s);
  CheckNonNegative(path + ".timeout_factor", timeout_factor);
  CheckInRange(path + ".record_rate_hz", record_rate_hz, 1.0, 1000.0);
}

Simulator::Simulator(const SimulatorSetup& setup)
    : setup_(Checked(setup)),
      camera_(setup_.camera),
      quad_(setup_.vehicle.quadrotor,
            QuadrotorState::Hover(setup_.vehicle.quadrotor, setup_.start_W, setup_.start_yaw_rad)),
      controller_(setup_.vehicle.quadrotor, setup_.vehicle.controller),
      metrics_(setup_.goal_W, setup_.vehicle.radius_m, setup_.speed_mps),
      tick_ns_(setup_.vehicle.quadrotor.physics_period_ns()),
      control_ns_(setup_.vehicle.outer_period_ns()),
      record_ns_(FromSeconds(1.0 / setup_.trial.record_rate_hz)),
      reference_(FlatState::Hover(setup_.start_W, setup_.start_yaw_rad)) {
  const double distance_m = (setup_.goal_W - setup_.start_W).norm();
  time_limit_s_ = setup_.trial.TimeLimit_s(distance_m, setup_.speed_mps);
  limit_ns_ = FromSeconds(time_limit_s_);
  if (setup_.sensing.fast_depth_model()) {
    depth_model_ = std::make_unique<StereoDepthModel>(
        setup_.sensing.depth, setup_.sensing.thin_structure, setup_.sensing_seed);
  }
  if (setup_.sensing.sgm_depth_model()) {
    sgm_model_ = std::make_unique<SgmDepthModel>(
        setup_.sensing.sgm, setup_.camera, setup_.sensing.depth.baseline_m, setup_.sensing_seed);
  }
  if (setup_.sensing.odometry_model()) {
    odometry_model_ = std::make_unique<OdometryErrorModel>(setup_.sensing.odometry,
                                                           setup_.sensing_seed, quad_.state());
  }
}

Odometry Simulator::CurrentOdometry() const {
  if (!odometry_model_) return ToOdometry(quad_.state(), t_);
  return odometry_model_->Observe(t_, quad_.state());
}

QuadrotorState Simulator::EstimatedState() const {
  return odometry_model_ ? odometry_model_->Estimate(quad_.state()) : quad_.state();
}

DepthFrame Simulator::RenderFrame() {
  const QuadrotorState& s = quad_.state();
  const Eigen::Isometry3d X_WB = Eigen::Translation3d(s.p_WB) * s.q_WB;
  // The high-fidelity mode renders its own IR pair (from the true pose) and matches it.
  DepthFrame frame = sgm_model_ ? sgm_model_->Sense(*setup_.scene, X_WB, t_, frame_k_)
                                : camera_.Render(*setup_.scene, X_WB, t_);
  if (odometry_model_) frame.X_WC = odometry_model_->EstimatePose(X_WB) * camera_.X_BC();
  if (depth_model_) depth_model_->Apply(frame_k_, &frame);
  next_frame_ = CeilToTick(EventTime(++frame_k_, setup_.camera.rate_hz), tick_ns_);
  return frame;
}

void Simulator::RecordRound(const RoundView& round) {
  const bool narrow = round.committed && round.diagnostics.status == PlanStatus::kCommitted &&
                      round.pass == "narrow";
  metrics_.AddPlanRound(round.diagnostics, narrow);
  failures_.Round(t_, round.diagnostics.status);
}

void Simulator::Step(const FlatState& reference) {
  if (done()) return;
  const QuadrotorState& state = quad_.state();
  if (ControlDue()) {
    ARCNAV_THROW_UNLESS(reference.AllFinite(),
                        "simulator: non-finite reference at t=" << ToSeconds(t_) << " s");
    reference_ = reference;
    if (odometry_model_) {
      odometry_model_->Update(t_, state);
      controller_.UpdateOuter(odometry_model_->Estimate(state), reference_);
    } else {
      controller_.UpdateOuter(state, reference_);
    }
    metrics_.AddReferenceSample(ToSeconds(t_), reference_);
    next_control_ += control_ns_;
  }
  if (t_ >= next_record_) {
    TrialSample s;
    s.t_s = ToSeconds(t_);
    s.p_WB = state.p_WB;
    s.v_WB = state.v_WB;
    s.p_ref_W = reference_.p_W;
    s.v_ref_W = reference_.v_W;
    s.rpy_rad = RollPitchYaw(state.q_WB);
    s.yaw_ref_rad = reference_.yaw;
    if (odometry_model_) {
      const QuadrotorState estimate = odometry_model_->Estimate(state);
      s.p_est_W = estimate.p_WB;
      s.yaw_est_rad = RollPitchYaw(estimate.q_WB).z();
    } else {
      s.p_est_W = s.p_WB;
      s.yaw_est_rad = s.rpy_rad.z();
    }
    trajectory_.push_back(s);
    next_record_ += record_ns_;
  }
  quad_.Step(ToSeconds(tick_ns_), controller_.RotorCommands(quad_.state()));
  t_ += tick_ns_;
  Judge();
}

void Simulator::Judge() {
  const QuadrotorState& after = quad_.state();
  ARCNAV_THROW_UNLESS(after.AllFinite(),
                      "simulator: the vehicle state became non-finite at t=" << ToSeconds(t_));
  const double distance = setup_.scene->DistanceToSurface(after.p_WB);
  const double yaw_rate_radps = (after.q_WB * after.w_B).z();
  metrics_.AddVehicleSample(ToSeconds(t_), after.p_WB, after.v_WB, yaw_rate_radps, distance,
                            reference_.p_W);
  // The goal is where the vehicle's own estimate says (as on hardware, where it is given in
  // the odometry's frame); collisions are judged on the truth. Without the odometry model the
  // two are the same.
  const Eigen::Vector3d p_nav_W =
      odometry_model_ ? odometry_model_->Estimate(after).p_WB : after.p_WB;
  const double goal_distance_m = (p_nav_W - setup_.goal_W).norm();
  failures_.GoalDistance(t_, goal_distance_m);
  const double radius = setup_.vehicle.radius_m;
  if (distance < radius) {
    outcome_ = TrialOutcome::kCollision;
    collision_reference_clearance_m_ = setup_.scene->DistanceToSurface(reference_.p_W) - radius;
    collision_tracking_error_m_ = (after.p_WB - reference_.p_W).norm();
    // What was hit: a capsule (a branch) when one is as near as the nearest surface.
    for (const Capsule& capsule : setup_.scene->capsules()) {
      if (DistanceToCapsule(capsule, after.p_WB) <= distance + 1e-6) {
        collision_branch_diameter_m_ = 2.0 * capsule.radius_m;
        break;
      }
    }
    double estimate_tracking_error_m = -1.0;  // ideal odometry: the estimate is the truth
    if (odometry_model_) {
      const Eigen::Vector3d p_est_W = odometry_model_->Estimate(after).p_WB;
      estimate_tracking_error_m = (p_est_W - reference_.p_W).norm();
      collision_odometry_error_m_ = (p_est_W - after.p_WB).norm();
    }
    failure_mode_ =
        failures_.Collision(collision_reference_clearance_m_, collision_tracking_error_m_,
                            reference_.v_W.norm(), estimate_tracking_error_m);
  } else if (goal_distance_m < setup_.trial.goal_tolerance_m) {
    outcome_ = TrialOutcome::kSuccess;
  } else if (t_ >= limit_ns_) {
    outcome_ = TrialOutcome::kTimeout;
    failure_mode_ = failures_.Timeout(t_, goal_distance_m);
  }
}

SimulatorResult Simulator::Result() const {
  SimulatorResult r;
  r.metrics = metrics_.Finish(outcome_.value_or(TrialOutcome::kTimeout), ToSeconds(t_));
  r.trajectory = trajectory_;
  r.time_limit_s = time_limit_s_;
  r.sim_time_s = ToSeconds(t_);
  r.failure_mode = failure_mode_;
  r.collision_reference_clearance_m = collision_reference_clearance_m_;
  r.collision_tracking_error_m = collision_tracking_error_m_;
  if (odometry_model_) r.odometry_error = odometry_model_->stats();
  r.collision_odometry_error_m = collision_odometry_error_m_;
  r.collision_branch_diameter_m = collision_branch_diameter_m_;
  return r;
}

}  // namespace arcnav
