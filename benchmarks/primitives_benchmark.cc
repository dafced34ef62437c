// Cost of the forward-arc primitives on the planner's hot path (docs/primitives.md): building
// the default library (15 primitives) from a flying start, building its 15 stops, sampling
// everything at the collision spacing, and single evaluations.
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include "arcnav/primitives/forward_arc.h"
#include "arcnav/primitives/library.h"
#include "arcnav/primitives/schedule.h"
#include "arcnav/primitives/stop.h"

namespace arcnav {
namespace {

constexpr double kPeriodS = 1.0 / 12.0;

// A flying start: 3 m/s, turning, mid-transient (a, j, snap non-zero), as a planner sees it.
FlatState FlyingStart() {
  FlatState s;
  s.p_W = {1.0, 2.0, 1.5};
  s.v_W = {2.9, 0.4, 0.05};
  s.a_W = {0.3, 1.2, 0.0};
  s.j_W = {-0.5, 0.4, 0.1};
  s.s_W = {0.2, -1.0, 0.0};
  s.yaw = 0.2;
  s.yaw_rate = 0.4;
  s.yaw_acc = 0.1;
  return s;
}

void BM_BuildLibrary(benchmark::State& state) {
  const LibraryOptions options;
  const FlatState start = FlyingStart();
  std::vector<LibraryPrimitive> library;
  for (auto _ : state) {
    BuildLibrary(start, options, &library);
    benchmark::DoNotOptimize(library.data());
  }
  state.counters["primitives"] = static_cast<double>(library.size());
}
BENCHMARK(BM_BuildLibrary);

void BM_BuildStops(benchmark::State& state) {
  const LibraryOptions options;
  std::vector<LibraryPrimitive> library;
  BuildLibrary(FlyingStart(), options, &library);
  int lengthenings = 0;
  for (auto _ : state) {
    for (const LibraryPrimitive& p : library) {
      StopReport report;
      const ForwardArcPrimitive stop =
          MakeStopPrimitive(p.trajectory.Evaluate(kPeriodS), options.stop, &report);
      lengthenings += report.lengthenings;
      benchmark::DoNotOptimize(&stop);
    }
  }
  state.counters["lengthenings_per_stop"] = benchmark::Counter(
      static_cast<double>(lengthenings) / library.size(), benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_BuildStops);

// One planning round's primitive work: library, stops, and every collision sample of both.
void BM_LibraryRound(benchmark::State& state) {
  const LibraryOptions options;
  const FlatState start = FlyingStart();
  std::vector<LibraryPrimitive> library;
  std::vector<Eigen::Vector3d> samples;
  std::size_t sample_count = 0;
  for (auto _ : state) {
    BuildLibrary(start, options, &library);
    sample_count = 0;
    for (const LibraryPrimitive& p : library) {
      SamplePositions(p.trajectory, options.sample_spacing_m, &samples);
      sample_count += samples.size();
      const ForwardArcPrimitive stop =
          MakeStopPrimitive(p.trajectory.Evaluate(kPeriodS), options.stop);
      samples.clear();
      AppendSamplePositions(stop, 0.0, stop.duration_s(), stop.SpeedBound_mps(),
                            options.sample_spacing_m, &samples);
      sample_count += samples.size();
      benchmark::DoNotOptimize(samples.data());
    }
  }
  state.counters["samples"] = static_cast<double>(sample_count);
}
BENCHMARK(BM_LibraryRound)->Unit(benchmark::kMicrosecond);

void BM_SampleLibrary(benchmark::State& state) {
  const LibraryOptions options;
  std::vector<LibraryPrimitive> library;
  BuildLibrary(FlyingStart(), options, &library);
  std::vector<Eigen::Vector3d> samples;
  for (auto _ : state) {
    for (const LibraryPrimitive& p : library) {
      SamplePositions(p.trajectory, options.sample_spacing_m, &samples);
      benchmark::DoNotOptimize(samples.data());
    }
  }
}
BENCHMARK(BM_SampleLibrary)->Unit(benchmark::kMicrosecond);

void BM_Evaluate(benchmark::State& state) {
  const ForwardArcPrimitive prim(FlyingStart(), {3.0, 0.0, 0.5}, 2.0);
  double t = 0.0;
  for (auto _ : state) {
    t = t > 2.0 ? 0.0 : t + 1e-3;
    benchmark::DoNotOptimize(prim.Evaluate(t));
  }
}
BENCHMARK(BM_Evaluate);

void BM_Position(benchmark::State& state) {
  const ForwardArcPrimitive prim(FlyingStart(), {3.0, 0.0, 0.5}, 2.0);
  double t = 0.0;
  for (auto _ : state) {
    t = t > 2.0 ? 0.0 : t + 1e-3;
    benchmark::DoNotOptimize(prim.Position(t));
  }
}
BENCHMARK(BM_Position);

void BM_ScheduleEvaluate(benchmark::State& state) {
  Schedule schedule;
  schedule.Reset(FlatState::Hover({0, 0, 1}, 0.0), 0.0);
  const LibraryOptions options;
  const std::vector<ArcCommand> commands = LibraryCommands(options);
  for (int k = 0; k < 60; ++k) {
    const double t_k = k * kPeriodS;
    auto prim = std::make_shared<ForwardArcPrimitive>(schedule.Evaluate(t_k + kPeriodS),
                                                      commands[(k * 7) % commands.size()], 2.0);
    auto stop = std::make_shared<ForwardArcPrimitive>(
        MakeStopPrimitive(prim->Evaluate(kPeriodS), options.stop));
    schedule.Commit(t_k, kPeriodS, prim, stop);
  }
  double t = 0.0;
  for (auto _ : state) {
    t = t > schedule.end_time_s() ? 0.0 : t + 1e-3;
    benchmark::DoNotOptimize(schedule.Evaluate(t));
  }
}
BENCHMARK(BM_ScheduleEvaluate);

}  // namespace
}  // namespace arcnav

BENCHMARK_MAIN();
