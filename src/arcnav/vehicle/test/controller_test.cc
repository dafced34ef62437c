#include "arcnav/vehicle/controller.h"

#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "arcnav/common/time.h"

namespace arcnav {
namespace {

using ::testing::HasSubstr;
using ReferenceFn = std::function<FlatState(double t_s)>;

// One physics tick after it ran: time after the step, the vehicle, the controller, commands.
using Visitor = std::function<void(TimeNs t_ns, const Quadrotor& quad,
                                   const CascadedController& ctrl, const Eigen::Vector4d& cmd)>;

// Lock-step flight as the trial runner will do it: outer loop every outer period, rate loop
// and RK4 every physics period, all on an integer-nanosecond clock.
QuadrotorState Fly(const VehicleParams& vp, const QuadrotorState& initial, double duration_s,
                   const ReferenceFn& reference, const Visitor& visit = nullptr) {
  Quadrotor quad(vp.quadrotor, initial);
  CascadedController ctrl(vp.quadrotor, vp.controller);
  const TimeNs h_ns = vp.quadrotor.physics_period_ns();
  const TimeNs outer_ns = vp.outer_period_ns();
  const TimeNs end_ns = FromSeconds(duration_s);
  for (TimeNs t = 0; t < end_ns; t += h_ns) {
    if (t % outer_ns == 0) ctrl.UpdateOuter(quad.state(), reference(ToSeconds(t)));
    const Eigen::Vector4d cmd = ctrl.RotorCommands(quad.state());
    quad.Step(ToSeconds(h_ns), cmd);
    if (visit) visit(t + h_ns, quad, ctrl, cmd);
  }
  return quad.state();
}

double Yaw(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d R = q.toRotationMatrix();
  return std::atan2(R(1, 0), R(0, 0));
}

double WrapAngle(double a) { return std::remainder(a, 2.0 * std::numbers::pi); }

struct StepResponse {
  double overshoot_m = 0.0;      // beyond the target, along the step
  double settling_time_s = 0.0;  // last time outside the ±2 cm band
  double final_error_m = 0.0;
  double max_cross_error_m = 0.0;  // off the step axis
};

StepResponse FlyStep(const Eigen::Vector3d& step_W, double duration_s) {
  const VehicleParams vp;
  const Eigen::Vector3d p0(0.0, 0.0, 2.0);
  const Eigen::Vector3d target = p0 + step_W;
  const Eigen::Vector3d axis = step_W.normalized();
  StepResponse r;
  const QuadrotorState final_state = Fly(
      vp, QuadrotorState::Hover(vp.quadrotor, p0, 0.0), duration_s,
      [&](double) { return FlatState::Hover(target, 0.0); },
      [&](TimeNs t, const Quadrotor& quad, const CascadedController&, const Eigen::Vector4d&) {
        const Eigen::Vector3d e = quad.state().p_WB - target;
        r.overshoot_m = std::max(r.overshoot_m, e.dot(axis));
        r.max_cross_error_m = std::max(r.max_cross_error_m, (e - e.dot(axis) * axis).norm());
        if (e.norm() > 0.02) r.settling_time_s = ToSeconds(t);
      });
  r.final_error_m = (final_state.p_WB - target).norm();
  return r;
}

FlatState Circle(double t, double radius_m, double speed_mps, double height_m) {
  const double w = speed_mps / radius_m;
  const double c = std::cos(w * t), s = std::sin(w * t);
  FlatState f;
  f.p_W = Eigen::Vector3d(radius_m * c, radius_m * s, height_m);
  f.v_W = Eigen::Vector3d(-radius_m * w * s, radius_m * w * c, 0.0);
  f.a_W = Eigen::Vector3d(-radius_m * w * w * c, -radius_m * w * w * s, 0.0);
  f.j_W = Eigen::Vector3d(radius_m * w * w * w * s, -radius_m * w * w * w * c, 0.0);
  f.s_W = Eigen::Vector3d(radius_m * std::pow(w, 4) * c, radius_m * std::pow(w, 4) * s, 0.0);
  f.yaw = w * t + std::numbers::pi / 2.0;  // heading along the velocity
  f.yaw_rate = w;
  return f;
}

// The vehicle at the reference's flat state (position, velocity, attitude, rates), motors at
// the steady thrust, so tracking starts without a transient.
QuadrotorState StateOnReference(const VehicleParams& vp, const FlatState& ref) {
  const Se3Controller se3(vp.quadrotor, vp.controller);
  QuadrotorState s = QuadrotorState::Hover(vp.quadrotor, ref.p_W, ref.yaw);
  s.v_WB = ref.v_W;
  const OuterCommand cmd = se3.Compute(s, ref);
  s.q_WB = cmd.q_WD;
  s.w_B = se3.Compute(s, ref).w_ff_B;
  s.rotor_thrust_N.setConstant(vp.quadrotor.mass_kg *
                               (ref.a_W + Eigen::Vector3d(0, 0, 9.81)).norm() / 4.0);
  return s;
}

struct CircleResult {
  double rms_position_error_m = 0.0;
  double max_position_error_m = 0.0;
  double rms_yaw_error_rad = 0.0;
};

CircleResult FlyCircle(const VehicleParams& vp, double radius_m, double speed_mps) {
  const double duration_s = 4.0 * 2.0 * std::numbers::pi * radius_m / speed_mps;  // 4 laps
  const ReferenceFn ref = [&](double t) { return Circle(t, radius_m, speed_mps, 2.0); };
  double sum_sq = 0.0, sum_yaw_sq = 0.0;
  int count = 0;
  CircleResult r;
  Fly(vp, StateOnReference(vp, ref(0.0)), duration_s, ref,
      [&](TimeNs t, const Quadrotor& quad, const CascadedController&, const Eigen::Vector4d&) {
        const FlatState f = ref(ToSeconds(t));
        const double e = (quad.state().p_WB - f.p_W).norm();
        sum_sq += e * e;
        r.max_position_error_m = std::max(r.max_position_error_m, e);
        const double ey = WrapAngle(Yaw(quad.state().q_WB) - f.yaw);
        sum_yaw_sq += ey * ey;
        ++count;
      });
  r.rms_position_error_m = std::sqrt(sum_sq / count);
  r.rms_yaw_error_rad = std::sqrt(sum_yaw_sq / count);
  return r;
}

TEST(CascadedControllerTest, HoverHoldsPosition) {
  const VehicleParams vp;
  const Eigen::Vector3d p0(1.0, -2.0, 1.5);
  double max_drift = 0.0;
  Fly(
      vp, QuadrotorState::Hover(vp.quadrotor, p0, 0.7), 10.0,
      [&](double) { return FlatState::Hover(p0, 0.7); },
      [&](TimeNs, const Quadrotor& quad, const CascadedController&, const Eigen::Vector4d&) {
        max_drift = std::max(max_drift, (quad.state().p_WB - p0).norm());
      });
  EXPECT_LT(max_drift, 0.01);
  RecordProperty("hover_max_drift_m", std::to_string(max_drift));
}

TEST(CascadedControllerTest, HoverRecoversFromAnOffsetAndTilt) {
  const VehicleParams vp;
  const Eigen::Vector3d p0(0.0, 0.0, 2.0);
  QuadrotorState s = QuadrotorState::Hover(vp.quadrotor, p0 + Eigen::Vector3d(0.3, -0.2, 0.1), 0.0);
  s.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, 1, 0).normalized()));
  s.w_B = Eigen::Vector3d(1.0, -1.0, 0.5);
  const QuadrotorState end = Fly(vp, s, 6.0, [&](double) { return FlatState::Hover(p0, 0.3); });
  EXPECT_LT((end.p_WB - p0).norm(), 0.01);
  EXPECT_LT(std::abs(WrapAngle(Yaw(end.q_WB) - 0.3)), 0.01);
}

TEST(CascadedControllerTest, HorizontalStepIsTracked) {
  const StepResponse r = FlyStep(Eigen::Vector3d(1.0, 0.0, 0.0), 6.0);
  // Stated: overshoot < 5 cm (5 %), settled within ±2 cm in < 2.5 s, no altitude excursion.
  EXPECT_LT(r.overshoot_m, 0.05);
  EXPECT_LT(r.settling_time_s, 2.5);
  EXPECT_LT(r.final_error_m, 1e-3);
  EXPECT_LT(r.max_cross_error_m, 0.02);
  RecordProperty("x_step_overshoot_m", std::to_string(r.overshoot_m));
  RecordProperty("x_step_settling_s", std::to_string(r.settling_time_s));
}

TEST(CascadedControllerTest, VerticalStepIsTracked) {
  const StepResponse up = FlyStep(Eigen::Vector3d(0.0, 0.0, 1.0), 5.0);
  const StepResponse down = FlyStep(Eigen::Vector3d(0.0, 0.0, -1.0), 5.0);
  // Stated: overshoot < 2 cm, settled within ±2 cm in < 2.5 s, both directions.
  for (const StepResponse& r : {up, down}) {
    EXPECT_LT(r.overshoot_m, 0.02);
    EXPECT_LT(r.settling_time_s, 2.5);
    EXPECT_LT(r.final_error_m, 1e-3);
    EXPECT_LT(r.max_cross_error_m, 1e-6);
  }
  RecordProperty("z_step_up_settling_s", std::to_string(up.settling_time_s));
  RecordProperty("z_step_down_settling_s", std::to_string(down.settling_time_s));
}

TEST(CascadedControllerTest, CircleIsTracked) {
  const VehicleParams vp;
  const CircleResult r = FlyCircle(vp, 3.0, 3.0);
  // Stated: radius 3 m at 3 m/s with heading along the path, default (unmodelled) drag:
  // RMS < 5 cm, max < 10 cm, yaw RMS < 0.05 rad. The residual is the steady lag from drag
  // (0.19 m/s² at 3 m/s against kp = 6.5 /s²), which no feed-forward here models.
  EXPECT_LT(r.rms_position_error_m, 0.05);
  EXPECT_LT(r.max_position_error_m, 0.10);
  EXPECT_LT(r.rms_yaw_error_rad, 0.05);
  RecordProperty("circle_rms_m", std::to_string(r.rms_position_error_m));
  RecordProperty("circle_max_m", std::to_string(r.max_position_error_m));
}

TEST(CascadedControllerTest, JerkFeedForwardMakesTrackingExactWithoutDisturbances) {
  // Without drag the model the controller assumes is exact: with acceleration and jerk
  // feed-forward, a vehicle started on the reference stays on it; without jerk feed-forward
  // the attitude loop must lag to produce the body rates, and the path error grows.
  VehicleParams vp;
  vp.quadrotor.drag_coefficient_Ns2pm2.setZero();
  const CircleResult with_ff = FlyCircle(vp, 3.0, 3.0);
  vp.controller.jerk_feedforward = false;
  const CircleResult without_ff = FlyCircle(vp, 3.0, 3.0);
  EXPECT_LT(with_ff.max_position_error_m, 1e-3);
  EXPECT_GT(without_ff.rms_position_error_m, 0.02);
  EXPECT_LT(with_ff.rms_position_error_m, 0.1 * without_ff.rms_position_error_m);
  RecordProperty("circle_no_drag_rms_m", std::to_string(with_ff.rms_position_error_m));
  RecordProperty("circle_no_drag_no_jerk_ff_rms_m",
                 std::to_string(without_ff.rms_position_error_m));
}

TEST(CascadedControllerTest, FeedForwardRatesMatchTheFlatnessOfTheReference) {
  // On the reference (zero tracking error), the desired attitude D(t) must rotate at the
  // feed-forward rate: compare with central finite differences over random smooth references.
  const VehicleParams vp;
  const Se3Controller se3(vp.quadrotor, vp.controller);
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> amp(-1.5, 1.5), freq(0.3, 1.5), phase(0.0, 6.28);
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::Vector3d A, w, ph;
    for (int i = 0; i < 3; ++i) {
      A[i] = amp(rng);
      w[i] = freq(rng);
      ph[i] = phase(rng);
    }
    const double yaw_rate = amp(rng);
    auto ref = [&](double t) {
      FlatState f;
      for (int i = 0; i < 3; ++i) {
        const double s = std::sin(w[i] * t + ph[i]), c = std::cos(w[i] * t + ph[i]);
        f.p_W[i] = A[i] * s;
        f.v_W[i] = A[i] * w[i] * c;
        f.a_W[i] = -A[i] * w[i] * w[i] * s;
        f.j_W[i] = -A[i] * w[i] * w[i] * w[i] * c;
      }
      f.yaw = 0.3 + yaw_rate * t;
      f.yaw_rate = yaw_rate;
      return f;
    };
    auto attitude_at = [&](double t) {
      const FlatState f = ref(t);
      QuadrotorState s = QuadrotorState::Hover(vp.quadrotor, f.p_W, f.yaw);
      s.v_WB = f.v_W;
      return se3.Compute(s, f).q_WD.toRotationMatrix();
    };
    const double t = 1.7, h = 1e-5;
    const FlatState f = ref(t);
    QuadrotorState s = QuadrotorState::Hover(vp.quadrotor, f.p_W, f.yaw);
    s.v_WB = f.v_W;
    s.q_WB = Eigen::Quaterniond(attitude_at(t));
    const OuterCommand cmd = se3.Compute(s, f);
    ASSERT_FALSE(cmd.tilt_saturated || cmd.collective_saturated);
    const Eigen::Matrix3d dR = (attitude_at(t + h) - attitude_at(t - h)) / (2.0 * h);
    const Eigen::Matrix3d skew = attitude_at(t).transpose() * dR;  // R_Dᵀ Ṙ_D = [w_D]×
    const Eigen::Vector3d w_fd(skew(2, 1), skew(0, 2), skew(1, 0));
    ASSERT_LT((cmd.w_ff_B - w_fd).norm(), 1e-5) << "trial " << trial;
    // With B = D the rate command is the feed-forward alone.
    ASSERT_LT((cmd.w_cmd_B - cmd.w_ff_B).norm(), 1e-9);
  }
}

TEST(CascadedControllerTest, AggressiveManoeuvreRespectsLimits) {
  // A 4 m circle at 9 m/s asks for 20 m/s² of horizontal acceleration (more than the 45° tilt
  // allows), then a 15 m jump back to hover: thrust, tilt and rate limits all engage.
  const VehicleParams vp;
  const QuadrotorParams& q = vp.quadrotor;
  const ReferenceFn ref = [](double t) {
    if (t < 6.0) return Circle(t, 4.0, 9.0, 3.0);
    return FlatState::Hover(Eigen::Vector3d(-10.0, 10.0, 8.0), 2.5);
  };
  double max_rate_ratio_actual = 0.0;
  double max_tilt_cmd = 0.0, max_tilt_actual = 0.0;
  bool saw_tilt_limit = false, saw_rate_limit = false, saw_mixer_limit = false;
  const QuadrotorState end =
      Fly(vp, StateOnReference(vp, Circle(0.0, 4.0, 9.0, 3.0)), 12.0, ref,
          [&](TimeNs, const Quadrotor& quad, const CascadedController& ctrl,
              const Eigen::Vector4d& cmd) {
            const QuadrotorState& s = quad.state();
            ASSERT_TRUE(s.AllFinite());
            ASSERT_LE(cmd.maxCoeff(), q.rotor_thrust_max_N);
            ASSERT_GE(cmd.minCoeff(), q.rotor_thrust_min_N);
            ASSERT_LE(s.rotor_thrust_N.maxCoeff(), q.rotor_thrust_max_N);
            ASSERT_GE(s.rotor_thrust_N.minCoeff(), q.rotor_thrust_min_N);
            const OuterCommand& o = ctrl.outer_command();
            for (int i = 0; i < 3; ++i) {
              ASSERT_LE(std::abs(o.w_cmd_B[i]), q.max_body_rate_radps[i] * (1.0 + 1e-12));
              max_rate_ratio_actual =
                  std::max(max_rate_ratio_actual, std::abs(s.w_B[i]) / q.max_body_rate_radps[i]);
            }
            max_tilt_cmd = std::max(max_tilt_cmd, TiltAngle(o.q_WD));
            max_tilt_actual = std::max(max_tilt_actual, TiltAngle(s.q_WB));
            saw_tilt_limit |= o.tilt_saturated;
            saw_rate_limit |= o.rate_saturated;
            saw_mixer_limit |= ctrl.diagnostics().mixer.any();
          });
  EXPECT_TRUE(saw_tilt_limit);
  EXPECT_TRUE(saw_rate_limit);
  EXPECT_TRUE(saw_mixer_limit);
  EXPECT_LE(max_tilt_cmd, vp.controller.max_tilt_rad + 1e-9);
  // Stated: the actual tilt overshoots the commanded limit by < 5°, actual body rates exceed
  // the commanded limit by < 15 % (the rate loop's transient).
  EXPECT_LT(max_tilt_actual, vp.controller.max_tilt_rad + 5.0 * std::numbers::pi / 180.0);
  EXPECT_LT(max_rate_ratio_actual, 1.15);
  // And it still arrives: hover at the final point after the saturated transient.
  EXPECT_LT((end.p_WB - Eigen::Vector3d(-10.0, 10.0, 8.0)).norm(), 0.05);
  RecordProperty("aggressive_max_tilt_deg",
                 std::to_string(max_tilt_actual * 180 / std::numbers::pi));
  RecordProperty("aggressive_max_rate_ratio", std::to_string(max_rate_ratio_actual));
}

TEST(CascadedControllerTest, FallingReferenceKeepsThrustPositive) {
  // A reference accelerating downward faster than gravity: thrust stays at its floor.
  const VehicleParams vp;
  const Se3Controller se3(vp.quadrotor, vp.controller);
  FlatState ref = FlatState::Hover(Eigen::Vector3d(0, 0, 5), 0.0);
  ref.a_W = Eigen::Vector3d(3.0, 0.0, -30.0);
  const OuterCommand cmd = se3.Compute(QuadrotorState::Hover(vp.quadrotor, ref.p_W, 0.0), ref);
  EXPECT_TRUE(cmd.collective_saturated);
  EXPECT_NEAR(cmd.a_cmd_W.z(), vp.controller.min_collective_accel_mps2, 1e-12);
  EXPECT_LE(TiltAngle(cmd.q_WD), vp.controller.max_tilt_rad + 1e-9);
  EXPECT_GT(cmd.collective_thrust_N, 0.0);
}

TEST(CascadedControllerTest, NonFiniteReferenceThrowsNamingTheField) {
  const VehicleParams vp;
  CascadedController ctrl(vp.quadrotor, vp.controller);
  const QuadrotorState s = QuadrotorState::Hover(vp.quadrotor, Eigen::Vector3d(0, 0, 1), 0.0);
  auto message_for = [&](const FlatState& ref) -> std::string {
    try {
      ctrl.UpdateOuter(s, ref);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  FlatState ref = FlatState::Hover(Eigen::Vector3d(0, 0, 1), 0.0);
  FlatState bad = ref;
  bad.p_W.x() = std::nan("");
  EXPECT_THAT(message_for(bad), HasSubstr("p_W"));
  bad = ref;
  bad.a_W.z() = std::numeric_limits<double>::infinity();
  EXPECT_THAT(message_for(bad), HasSubstr("a_W"));
  bad = ref;
  bad.j_W.y() = std::nan("");
  EXPECT_THAT(message_for(bad), HasSubstr("j_W"));
  bad = ref;
  bad.yaw = std::nan("");
  EXPECT_THAT(message_for(bad), HasSubstr("yaw"));
  // The held command is untouched by a rejected update: still the hover command.
  EXPECT_EQ(ctrl.diagnostics().outer_updates, 0);
  const Eigen::Vector4d cmd = ctrl.RotorCommands(s);
  EXPECT_TRUE(cmd.allFinite());
  EXPECT_LT((cmd - Eigen::Vector4d::Constant(vp.quadrotor.hover_rotor_thrust_N())).norm(), 1e-12);
}

TEST(CascadedControllerTest, FlightIsBitDeterministic) {
  const VehicleParams vp;
  const ReferenceFn ref = [](double t) { return Circle(t, 3.0, 5.0, 2.0); };
  std::vector<QuadrotorState> a, b;
  auto record = [](std::vector<QuadrotorState>* out) {
    return [out](TimeNs, const Quadrotor& quad, const CascadedController&, const Eigen::Vector4d&) {
      out->push_back(quad.state());
    };
  };
  Fly(vp, StateOnReference(vp, ref(0.0)), 3.0, ref, record(&a));
  Fly(vp, StateOnReference(vp, ref(0.0)), 3.0, ref, record(&b));
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(std::memcmp(a[i].p_WB.data(), b[i].p_WB.data(), 3 * sizeof(double)), 0);
    ASSERT_EQ(std::memcmp(a[i].q_WB.coeffs().data(), b[i].q_WB.coeffs().data(), 4 * sizeof(double)),
              0);
    ASSERT_EQ(
        std::memcmp(a[i].rotor_thrust_N.data(), b[i].rotor_thrust_N.data(), 4 * sizeof(double)), 0);
  }
}

TEST(ControllerParamsTest, BadValuesNameTheKey) {
  VehicleParams vp;
  vp.controller.max_tilt_rad = 1.5;
  EXPECT_THROW(vp.Validate(), InputError);
  try {
    vp.Validate();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("controller.max_tilt_rad"));
  }
  vp = VehicleParams{};
  vp.controller.kd_velocity_per_s.z() = std::nan("");
  try {
    vp.Validate();
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("controller.kd_velocity_per_s[2]"));
  }
  vp = VehicleParams{};
  vp.quadrotor.mass_kg = -2.8;
  EXPECT_THROW(CascadedController(vp.quadrotor, vp.controller), InputError);
}

}  // namespace
}  // namespace arcnav
