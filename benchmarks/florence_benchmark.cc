// Wall time of one Florence planning round (66 motions x 20 samples, each a NanoMap query with
// the exact nearest distance) at 424x240 with a full 30-frame history, on forest-like synthetic
// frames (trunks 0.75 m, ground plane), mid-flight at 3 m/s. Run:
// build/benchmarks/florence_benchmark
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include "arcnav/baselines/florence_planner.h"
#include "arcnav/baselines/test/rappids_test_scene.h"

namespace arcnav {
namespace {

// Flies the planner (perfect tracking) through the forest for `frames` frames, so the history
// holds 30 frames and the reference is at speed.
struct Setup {
  FlorencePlanner planner;
  TimeNs t_ns = 0;
  Setup(double rho, std::uint64_t seed, int frames) {
    const test::SyntheticScene forest = test::Forest(seed, rho, 2.0, 40.0, -15.0, 15.0, 2.0);
    planner.Reset(FlatState::Hover(Eigen::Vector3d(0, 0, 1.5), 0.0), 0);
    planner.SetGoal(Eigen::Vector3d(70, 0, 1.5));
    for (int k = 0; k < frames; ++k) {
      t_ns = k * planner.period_ns();
      const FlatState ref = planner.Reference(t_ns);
      planner.AddDepthFrame(
          test::Render(forest, CameraIntrinsics{}, test::CameraPose(ref.p_W, ref.yaw), t_ns));
      planner.Plan(t_ns);
    }
    t_ns += planner.period_ns();
    const FlatState ref = planner.Reference(t_ns);
    planner.AddDepthFrame(
        test::Render(forest, CameraIntrinsics{}, test::CameraPose(ref.p_W, ref.yaw), t_ns));
  }
};

void BM_FlorencePlanRound(benchmark::State& state) {
  const double rho = state.range(0) / 1000.0;
  std::vector<std::unique_ptr<Setup>> setups;
  for (std::uint64_t seed = 1; seed <= 3; ++seed)
    setups.push_back(std::make_unique<Setup>(rho, seed, 60));
  double queries = 0, rounds = 0, history = 0, estops = 0;
  std::size_t i = 0;
  for (auto _ : state) {
    Setup& s = *setups[i++ % setups.size()];
    const PlanDiagnostics d = s.planner.Plan(s.t_ns);
    benchmark::DoNotOptimize(d);
    queries += static_cast<double>(d.queries);
    history += s.planner.history().size();
    estops += d.status == PlanStatus::kEmergencyStop;
    rounds += 1;
  }
  state.counters["queries_per_round"] = queries / rounds;
  state.counters["history_frames"] = history / rounds;
  state.counters["emergency_fraction"] = estops / rounds;
}
// density·1000: the paper's 0.075 forest, a denser one, and an empty field (no trunks).
BENCHMARK(BM_FlorencePlanRound)->Arg(75)->Arg(100)->Arg(0)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace arcnav

BENCHMARK_MAIN();
