#include "arcnav/vehicle/quadrotor.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "arcnav/common/yaml_archive.h"
#include "arcnav/vehicle/controller.h"
#include "arcnav/vehicle/motor_mixer.h"

namespace arcnav {
namespace {

using ::testing::HasSubstr;

double StateDistance(const QuadrotorState& a, const QuadrotorState& b) {
  // q and −q are the same attitude.
  const double dq = std::min((a.q_WB.coeffs() - b.q_WB.coeffs()).norm(),
                             (a.q_WB.coeffs() + b.q_WB.coeffs()).norm());
  return (a.p_WB - b.p_WB).norm() + (a.v_WB - b.v_WB).norm() + dq + (a.w_B - b.w_B).norm() +
         (a.rotor_thrust_N - b.rotor_thrust_N).norm();
}

bool BitIdentical(const QuadrotorState& a, const QuadrotorState& b) {
  return std::memcmp(a.p_WB.data(), b.p_WB.data(), sizeof(double) * 3) == 0 &&
         std::memcmp(a.v_WB.data(), b.v_WB.data(), sizeof(double) * 3) == 0 &&
         std::memcmp(a.q_WB.coeffs().data(), b.q_WB.coeffs().data(), sizeof(double) * 4) == 0 &&
         std::memcmp(a.w_B.data(), b.w_B.data(), sizeof(double) * 3) == 0 &&
         std::memcmp(a.rotor_thrust_N.data(), b.rotor_thrust_N.data(), sizeof(double) * 4) == 0;
}

QuadrotorState Integrate(const QuadrotorParams& params, const QuadrotorState& initial,
                         const Eigen::Vector4d& cmd, double duration_s, int steps) {
  Quadrotor quad(params, initial);
  for (int i = 0; i < steps; ++i) quad.Step(duration_s / steps, cmd);
  return quad.state();
}

QuadrotorState TumblingState() {
  QuadrotorState s;
  s.p_WB = Eigen::Vector3d(1.0, -2.0, 3.0);
  s.v_WB = Eigen::Vector3d(4.0, 1.0, -0.5);
  s.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()));
  s.w_B = Eigen::Vector3d(1.5, -0.8, 2.0);
  s.rotor_thrust_N = Eigen::Vector4d(3.0, 9.0, 5.0, 12.0);
  return s;
}

TEST(QuadrotorTest, FreeFallMatchesBallisticMotion) {
  QuadrotorParams params;
  params.drag_coefficient_Ns2pm2.setZero();
  QuadrotorState s;
  s.p_WB = Eigen::Vector3d(0.0, 0.0, 100.0);
  s.v_WB = Eigen::Vector3d(2.0, -1.0, 3.0);
  s.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()));
  Quadrotor quad(params, s);
  const double g = params.gravity_mps2;
  for (int k = 1; k <= 3000; ++k) {
    quad.Step(1e-3, Eigen::Vector4d::Zero());
    const double t = 1e-3 * k;
    const Eigen::Vector3d p_expected =
        s.p_WB + s.v_WB * t - 0.5 * g * t * t * Eigen::Vector3d::UnitZ();
    ASSERT_LT((quad.state().p_WB - p_expected).norm(), 1e-9) << "t = " << t;
    ASSERT_LT((quad.state().v_WB - (s.v_WB - g * t * Eigen::Vector3d::UnitZ())).norm(), 1e-9);
  }
  // Attitude untouched without torque.
  EXPECT_LT(StateDistance(QuadrotorState{quad.state().p_WB, quad.state().v_WB, s.q_WB, s.w_B,
                                         s.rotor_thrust_N},
                          quad.state()),
            1e-12);
}

TEST(QuadrotorTest, DragOnlyDissipatesMechanicalEnergy) {
  QuadrotorParams params;  // default drag
  QuadrotorState s = TumblingState();
  s.rotor_thrust_N.setZero();
  s.w_B.setZero();
  Quadrotor quad(params, s);
  auto energy = [&](const QuadrotorState& x) {
    return 0.5 * params.mass_kg * x.v_WB.squaredNorm() +
           params.mass_kg * params.gravity_mps2 * x.p_WB.z();
  };
  double previous = energy(quad.state());
  const double initial = previous;
  for (int k = 0; k < 3000; ++k) {
    quad.Step(1e-3, Eigen::Vector4d::Zero());
    const double e = energy(quad.state());
    ASSERT_LE(e, previous + 1e-9) << "step " << k;
    previous = e;
  }
  EXPECT_LT(previous, initial - 1.0);  // drag at several m/s removes a noticeable amount
}

TEST(QuadrotorTest, TorqueFreeRotationConservesEnergyAndAngularMomentum) {
  QuadrotorParams params;
  params.drag_coefficient_Ns2pm2.setZero();
  QuadrotorState s = TumblingState();
  s.rotor_thrust_N.setZero();
  s.w_B = Eigen::Vector3d(2.0, -1.0, 3.0);  // spin about no principal axis
  Quadrotor quad(params, s);
  const Eigen::Vector3d J = params.inertia_kgm2;
  auto energy = [&](const QuadrotorState& x) { return 0.5 * x.w_B.dot(J.cwiseProduct(x.w_B)); };
  auto momentum_W = [&](const QuadrotorState& x) {
    return Eigen::Vector3d(x.q_WB * J.cwiseProduct(x.w_B));
  };
  const double e0 = energy(s);
  const Eigen::Vector3d h0 = momentum_W(s);
  for (int k = 0; k < 5000; ++k) quad.Step(1e-3, Eigen::Vector4d::Zero());
  EXPECT_NEAR(energy(quad.state()), e0, 1e-8 * e0);
  EXPECT_LT((momentum_W(quad.state()) - h0).norm(), 1e-8 * h0.norm());
  EXPECT_NEAR(quad.state().q_WB.norm(), 1.0, 1e-14);
  // And the body really tumbled (the test is not trivially static).
  EXPECT_GT((quad.state().w_B - s.w_B).norm(), 0.1);
}

TEST(QuadrotorTest, Rk4ConvergesWithFourthOrder) {
  QuadrotorParams params;
  const QuadrotorState s = TumblingState();
  const Eigen::Vector4d cmd(10.0, 4.0, 14.0, 6.0);  // within limits: smooth dynamics
  const double T = 0.5;
  const QuadrotorState reference = Integrate(params, s, cmd, T, 8192);
  const double e1 = StateDistance(Integrate(params, s, cmd, T, 32), reference);
  const double e2 = StateDistance(Integrate(params, s, cmd, T, 64), reference);
  const double e3 = StateDistance(Integrate(params, s, cmd, T, 128), reference);
  EXPECT_GT(e1 / e2, 12.0);
  EXPECT_LT(e1 / e2, 20.0);
  EXPECT_GT(e2 / e3, 12.0);
  EXPECT_LT(e2 / e3, 20.0);
  RecordProperty("rk4_ratio_32_64", std::to_string(e1 / e2));
  RecordProperty("rk4_ratio_64_128", std::to_string(e2 / e3));
}

TEST(QuadrotorTest, MotorLagIsFirstOrder) {
  QuadrotorParams params;
  QuadrotorState s = QuadrotorState::Hover(params, Eigen::Vector3d::Zero(), 0.0);
  s.rotor_thrust_N.setConstant(2.0);
  Quadrotor quad(params, s);
  const Eigen::Vector4d cmd(12.0, 8.0, 100.0, -5.0);  // the last two exceed the limits
  const Eigen::Vector4d clamped(12.0, 8.0, params.rotor_thrust_max_N, params.rotor_thrust_min_N);
  for (int k = 1; k <= 200; ++k) {
    quad.Step(1e-3, cmd);
    const double decay = std::exp(-1e-3 * k / params.motor_time_constant_s);
    const Eigen::Vector4d expected = clamped + (Eigen::Vector4d::Constant(2.0) - clamped) * decay;
    ASSERT_LT((quad.state().rotor_thrust_N - expected).cwiseAbs().maxCoeff(), 1e-7);
    ASSERT_LE(quad.state().rotor_thrust_N.maxCoeff(), params.rotor_thrust_max_N);
    ASSERT_GE(quad.state().rotor_thrust_N.minCoeff(), params.rotor_thrust_min_N);
  }
}

TEST(QuadrotorTest, AllocationMatchesRotorForces) {
  QuadrotorParams params;
  const Eigen::Matrix4d A = params.AllocationMatrix();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> f(0.0, params.rotor_thrust_max_N);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Vector4d thrust(f(rng), f(rng), f(rng), f(rng));
    Eigen::Vector3d torque = Eigen::Vector3d::Zero();
    for (int i = 0; i < 4; ++i) {
      torque += params.RotorPosition_B(i).cross(Eigen::Vector3d(0, 0, thrust[i]));
      torque.z() += QuadrotorParams::RotorYawSign(i) * params.rotor_torque_per_thrust_m * thrust[i];
    }
    const Eigen::Vector4d wrench = A * thrust;
    ASSERT_NEAR(wrench[0], thrust.sum(), 1e-12);
    ASSERT_LT((wrench.tail<3>() - torque).norm(), 1e-12);
  }
  // Layout: rotor 0 is front-left (+x, +y).
  EXPECT_GT(params.RotorPosition_B(0).x(), 0.0);
  EXPECT_GT(params.RotorPosition_B(0).y(), 0.0);
}

TEST(QuadrotorTest, StepsAreDeterministicAndQuaternionStaysUnit) {
  QuadrotorParams params;
  auto run = [&]() {
    Quadrotor quad(params, TumblingState());
    std::mt19937_64 rng(42);
    std::uniform_real_distribution<double> f(-2.0, 20.0);  // includes out-of-limit commands
    for (int k = 0; k < 2000; ++k) {
      quad.Step(1e-3, Eigen::Vector4d(f(rng), f(rng), f(rng), f(rng)));
      EXPECT_NEAR(quad.state().q_WB.norm(), 1.0, 1e-14);
    }
    return quad.state();
  };
  const QuadrotorState a = run();
  const QuadrotorState b = run();
  EXPECT_TRUE(a.AllFinite());
  EXPECT_TRUE(BitIdentical(a, b));
}

TEST(QuadrotorTest, StepRejectsMalformedInput) {
  QuadrotorParams params;
  Quadrotor quad(params, QuadrotorState::Hover(params, Eigen::Vector3d::Zero(), 0.0));
  const Eigen::Vector4d hover = Eigen::Vector4d::Constant(params.hover_rotor_thrust_N());
  EXPECT_THROW(quad.Step(0.0, hover), InputError);
  EXPECT_THROW(quad.Step(-1e-3, hover), InputError);
  EXPECT_THROW(quad.Step(std::nan(""), hover), InputError);
  EXPECT_THROW(quad.Step(1e-3, Eigen::Vector4d(1.0, std::nan(""), 1.0, 1.0)), InputError);
  QuadrotorState bad;
  bad.v_WB.x() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(quad.set_state(bad), InputError);
  // Hover is an equilibrium.
  for (int k = 0; k < 1000; ++k) quad.Step(1e-3, hover);
  EXPECT_LT(quad.state().p_WB.norm(), 1e-12);
}

TEST(QuadrotorTest, OdometryCarriesTheState) {
  const QuadrotorState s = TumblingState();
  const Odometry odom = ToOdometry(s, 123456789);
  EXPECT_EQ(odom.stamp_ns, 123456789);
  EXPECT_EQ(odom.p_WB, s.p_WB);
  EXPECT_EQ(odom.v_WB, s.v_WB);
  EXPECT_EQ(odom.w_B, s.w_B);
  EXPECT_EQ(odom.q_WB.coeffs(), s.q_WB.coeffs());
}

// ---- Parameters ----

TEST(QuadrotorParamsTest, DefaultsAreValidAndDocumentedRatios) {
  QuadrotorParams params;
  EXPECT_NO_THROW(params.Validate());
  const double thrust_to_weight =
      4.0 * params.rotor_thrust_max_N / (params.mass_kg * params.gravity_mps2);
  EXPECT_GT(thrust_to_weight, 2.0);
  EXPECT_LT(thrust_to_weight, 3.0);
  EXPECT_EQ(params.physics_period_ns(), 1'000'000);
}

void ExpectInvalid(QuadrotorParams params, const std::string& key) {
  try {
    params.Validate();
    ADD_FAILURE() << "expected InputError naming " << key;
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(key));
  }
}

TEST(QuadrotorParamsTest, BadValuesNameTheKey) {
  QuadrotorParams p;
  p.mass_kg = std::nan("");
  ExpectInvalid(p, "mass_kg");
  p = QuadrotorParams{};
  p.mass_kg = -1.0;
  ExpectInvalid(p, "mass_kg");
  p = QuadrotorParams{};
  p.inertia_kgm2.y() = 0.0;
  ExpectInvalid(p, "inertia_kgm2[1]");
  p = QuadrotorParams{};
  p.inertia_kgm2.z() = 1.0;
  ExpectInvalid(p, "inertia_kgm2");
  p = QuadrotorParams{};
  p.rotor_thrust_max_N = 5.0;  // cannot hover 2.8 kg
  ExpectInvalid(p, "rotor_thrust_max_N");
  p = QuadrotorParams{};
  p.rotor_thrust_min_N = 20.0;
  ExpectInvalid(p, "rotor_thrust_max_N");
  p = QuadrotorParams{};
  p.physics_rate_hz = 400.0;
  ExpectInvalid(p, "physics_rate_hz");
  p = QuadrotorParams{};
  p.physics_rate_hz = 700.0;  // 1428571.43 ns
  ExpectInvalid(p, "physics_rate_hz");
  p = QuadrotorParams{};
  p.motor_time_constant_s = std::numeric_limits<double>::infinity();
  ExpectInvalid(p, "motor_time_constant_s");
  p = QuadrotorParams{};
  p.drag_coefficient_Ns2pm2.x() = -0.1;
  ExpectInvalid(p, "drag_coefficient_Ns2pm2[0]");
}

std::string ErrorOf(const std::string& yaml) {
  try {
    LoadOptions<VehicleParams>(ParseYaml(yaml, "test"), "vehicle");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(QuadrotorParamsTest, YamlErrorsNameTheKeyPath) {
  EXPECT_THAT(ErrorOf("quadrotor: {mas_kg: 3.0}"), HasSubstr("vehicle.quadrotor.mas_kg"));
  EXPECT_THAT(ErrorOf("quadrotor: {mass_kg: -3.0}"), HasSubstr("quadrotor.mass_kg"));
  EXPECT_THAT(ErrorOf("quadrotor: {mass_kg: .nan}"), HasSubstr("vehicle.quadrotor.mass_kg"));
  EXPECT_THAT(ErrorOf("controller: {max_tilt_rad: 2.0}"), HasSubstr("controller.max_tilt_rad"));
  EXPECT_THAT(ErrorOf("controller: {outer_rate_hz: 300}"), HasSubstr("controller.outer_rate_hz"));
  EXPECT_THAT(ErrorOf("controller: {kp_position_per_s2: [1, 2]}"),
              HasSubstr("controller.kp_position_per_s2"));
  EXPECT_THAT(ErrorOf("wheels: 4"), HasSubstr("vehicle.wheels"));
  EXPECT_EQ(ErrorOf("quadrotor: {mass_kg: 2.0}"), "");
}

TEST(QuadrotorParamsTest, ShippedConfigIsValidAndMatchesDefaults) {
  const VehicleParams loaded =
      LoadVehicleParamsFile(std::string(ARCNAV_SOURCE_DIR) + "/config/vehicle.yaml");
  EXPECT_EQ(CanonicalYaml(SaveOptions(loaded)), CanonicalYaml(SaveOptions(VehicleParams{})));
  // Round trip of a modified struct.
  VehicleParams modified;
  modified.quadrotor.mass_kg = 2.0;
  modified.controller.jerk_feedforward = false;
  const VehicleParams back = LoadOptions<VehicleParams>(SaveOptions(modified), "vehicle");
  EXPECT_EQ(back.quadrotor.mass_kg, 2.0);
  EXPECT_FALSE(back.controller.jerk_feedforward);
  EXPECT_EQ(loaded.outer_period_ns(), 10'000'000);
}

// ---- Mixer ----

TEST(MotorMixerTest, FeasibleWrenchesAreReproducedExactly) {
  QuadrotorParams params;
  const MotorMixer mixer(params);
  const Eigen::Matrix4d A = params.AllocationMatrix();
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> f(params.rotor_thrust_min_N, params.rotor_thrust_max_N);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector4d thrust(f(rng), f(rng), f(rng), f(rng));
    const Eigen::Vector4d wrench = A * thrust;
    MixerSaturation sat;
    const Eigen::Vector4d mixed = mixer.Mix(wrench[0], wrench.tail<3>(), &sat);
    ASSERT_LT((mixed - thrust).norm(), 1e-9);
    ASSERT_FALSE(sat.any());
  }
}

TEST(MotorMixerTest, InfeasibleWrenchesKeepLimitsAndPriorities) {
  QuadrotorParams params;
  const MotorMixer mixer(params);
  const Eigen::Matrix4d A = params.AllocationMatrix();
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> F(-20.0, 100.0);
  std::uniform_real_distribution<double> tau(-10.0, 10.0);
  std::uniform_real_distribution<double> tau_z(-2.0, 2.0);
  int saturated = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const Eigen::Vector3d torque(tau(rng), tau(rng), tau_z(rng));
    const double collective = F(rng);
    MixerSaturation sat;
    const Eigen::Vector4d mixed = mixer.Mix(collective, torque, &sat);
    ASSERT_LE(mixed.maxCoeff(), params.rotor_thrust_max_N + 1e-12);
    ASSERT_GE(mixed.minCoeff(), params.rotor_thrust_min_N - 1e-12);
    const Eigen::Vector4d achieved = A * mixed;
    if (!sat.roll_pitch) {
      // Roll/pitch torque is kept whenever it alone fits.
      ASSERT_LT((achieved.segment<2>(1) - torque.head<2>()).norm(), 1e-9);
    } else {
      // Else its direction is kept.
      ASSERT_LT(std::abs(achieved[1] * torque.y() - achieved[2] * torque.x()), 1e-6);
    }
    if (!sat.collective) {
      ASSERT_NEAR(achieved[0], collective, 1e-9);
    }
    if (!sat.yaw) {
      ASSERT_NEAR(achieved[3], torque.z(), 1e-9);
    }
    // Yaw never reverses.
    ASSERT_GE(achieved[3] * torque.z(), -1e-12);
    if (sat.any()) ++saturated;
  }
  EXPECT_GT(saturated, 100);  // the sampled range really exercises saturation
  EXPECT_THROW(mixer.Mix(std::nan(""), Eigen::Vector3d::Zero(), nullptr), InputError);
}

}  // namespace
}  // namespace arcnav
