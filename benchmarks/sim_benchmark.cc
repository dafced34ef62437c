// A simulated second of a forest trial at 424x240, including and excluding rendering, and the
// real-time factor of a whole Forward-Arc forest trial. Single-threaded.
#include <benchmark/benchmark.h>

#include "arcnav/planning/forward_arc_planner.h"
#include "arcnav/scene/scene_registry.h"
#include "arcnav/sim/flight.h"
#include "arcnav/sim/trial.h"

namespace arcnav {
namespace {

// Flies the Forward-Arc planner for `sim_s` simulated seconds of a ρ = 0.1 forest.
void FlyFor(benchmark::State& state, bool render) {
  SceneOptions options;
  options.forest.density_per_m2 = 0.1;
  const SceneInstance scene = MakeScene("forest", options, 1);
  const double sim_s = 3.0;
  double total_sim = 0.0;
  for (auto _ : state) {
    ForwardArcPlanner planner;
    SimulatorSetup setup;
    setup.scene = &scene.scene;
    setup.start_W = scene.pairs[4].start_W;
    setup.goal_W = scene.pairs[4].goal_W;
    setup.speed_mps = 3.0;
    if (!render) {
      // A 1x1 camera: the loop, physics, control, planner and collision checks without the
      // cost of a 424x240 frame.
      setup.camera.intrinsics.width_px = 1;
      setup.camera.intrinsics.height_px = 1;
      setup.camera.intrinsics.cx_px = 0.0;
      setup.camera.intrinsics.cy_px = 0.0;
    }
    setup.trial.timeout_base_s = sim_s;
    setup.trial.timeout_factor = 0.0;
    const TrialResult r = RunTrial(setup, &planner);
    total_sim += r.sim_time_s;
    benchmark::DoNotOptimize(r.metrics.path_length_m);
  }
  state.counters["sim_s_per_iteration"] = total_sim / static_cast<double>(state.iterations());
  state.counters["realtime_factor"] = benchmark::Counter(total_sim, benchmark::Counter::kIsRate);
}

void BM_SimSecondIncludingRendering(benchmark::State& state) { FlyFor(state, true); }
void BM_SimSecondExcludingRendering(benchmark::State& state) { FlyFor(state, false); }
BENCHMARK(BM_SimSecondIncludingRendering)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SimSecondExcludingRendering)->Unit(benchmark::kMillisecond)->UseRealTime();

// A whole 70 m forest trial (ρ = 0.075, 3 m/s), the paper's reference cell.
void BM_ForestTrial(benchmark::State& state) {
  double total_sim = 0.0;
  for (auto _ : state) {
    FlightRequest request;
    request.density_per_m2 = 0.075;
    request.pair = 3;
    const FlightOutput out = Fly(request);
    total_sim += out.trial.sim_time_s;
  }
  state.counters["realtime_factor"] = benchmark::Counter(total_sim, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ForestTrial)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(2);

}  // namespace
}  // namespace arcnav

BENCHMARK_MAIN();
