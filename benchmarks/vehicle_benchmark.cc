// One simulated second of flight: 1000 RK4 physics steps with the body-rate loop and mixer,
// plus 100 SE(3) outer-loop updates, tracking an analytic circle (no rendering, no planner).
//
//   build/benchmarks/vehicle_benchmark
//
// Results: docs/vehicle.md.

#include <cmath>

#include <benchmark/benchmark.h>

#include "arcnav/common/flat_state.h"
#include "arcnav/vehicle/controller.h"
#include "arcnav/vehicle/quadrotor.h"

namespace arcnav {
namespace {

FlatState Circle(double t) {
  const double r = 3.0, w = 1.0;
  const double c = std::cos(w * t), s = std::sin(w * t);
  FlatState f;
  f.p_W = Eigen::Vector3d(r * c, r * s, 2.0);
  f.v_W = Eigen::Vector3d(-r * w * s, r * w * c, 0.0);
  f.a_W = Eigen::Vector3d(-r * w * w * c, -r * w * w * s, 0.0);
  f.j_W = Eigen::Vector3d(r * w * w * w * s, -r * w * w * w * c, 0.0);
  f.yaw = w * t;
  f.yaw_rate = w;
  return f;
}

void BM_SimulatedSecondOfFlight(benchmark::State& bench) {
  const VehicleParams vp;
  const TimeNs h_ns = vp.quadrotor.physics_period_ns();
  const TimeNs outer_ns = vp.outer_period_ns();
  const double h_s = ToSeconds(h_ns);
  Quadrotor quad(vp.quadrotor, QuadrotorState::Hover(vp.quadrotor, Circle(0.0).p_W, 0.0));
  CascadedController ctrl(vp.quadrotor, vp.controller);
  TimeNs t = 0;
  for (auto _ : bench) {
    for (int k = 0; k < 1000; ++k, t += h_ns) {
      if (t % outer_ns == 0) ctrl.UpdateOuter(quad.state(), Circle(ToSeconds(t)));
      quad.Step(h_s, ctrl.RotorCommands(quad.state()));
    }
    benchmark::DoNotOptimize(quad.state().p_WB.data());
  }
  bench.counters["real_time_factor"] =
      benchmark::Counter(static_cast<double>(bench.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimulatedSecondOfFlight)->Unit(benchmark::kMicrosecond);

void BM_QuadrotorStep(benchmark::State& bench) {
  const QuadrotorParams params;
  Quadrotor quad(params, QuadrotorState::Hover(params, Eigen::Vector3d::Zero(), 0.0));
  const Eigen::Vector4d cmd = Eigen::Vector4d::Constant(params.hover_rotor_thrust_N());
  for (auto _ : bench) {
    quad.Step(1e-3, cmd);
    benchmark::DoNotOptimize(quad.state().p_WB.data());
  }
}
BENCHMARK(BM_QuadrotorStep)->Unit(benchmark::kNanosecond);

void BM_OuterUpdate(benchmark::State& bench) {
  const VehicleParams vp;
  CascadedController ctrl(vp.quadrotor, vp.controller);
  const QuadrotorState s = QuadrotorState::Hover(vp.quadrotor, Eigen::Vector3d(3.1, 0.1, 2), 0.1);
  const FlatState ref = Circle(0.3);
  for (auto _ : bench) {
    ctrl.UpdateOuter(s, ref);
    benchmark::DoNotOptimize(ctrl.outer_command().w_cmd_B.data());
  }
}
BENCHMARK(BM_OuterUpdate)->Unit(benchmark::kNanosecond);

}  // namespace
}  // namespace arcnav

BENCHMARK_MAIN();
