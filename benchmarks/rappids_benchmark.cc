// Wall time of one RAPPIDS planning round at 424x240 on forest-like synthetic frames, for the
// default budget and a few others. Run: build/benchmarks/rappids_benchmark
#include <benchmark/benchmark.h>

#include "arcnav/baselines/rappids_planner.h"
#include "arcnav/baselines/test/rappids_test_scene.h"

namespace arcnav {
namespace {

// A forest of 0.75 m trunks at density rho with a ground plane; the vehicle at 1.5 m, at
// hover or (moving) flying toward +x at 0.9 × `speed` (below the cap, as a capped cruise is),
// goal 70 m ahead; the planner commanded `speed`.
struct Setup {
  RappidsPlanner planner;
  DepthFrame frame;
  FlatState start;
  explicit Setup(int budget, double rho, double speed, std::uint64_t seed, bool moving)
      : planner([&] {
          RappidsOptions o;
          o.budget_candidates = budget;
          o.speed_mps = speed;
          return o;
        }()) {
    const test::SyntheticScene forest = test::Forest(seed, rho, 0.5, 30.0, -15.0, 15.0, 1.5);
    const Eigen::Vector3d p(0, 0, 1.5);
    start = FlatState::Hover(p, 0.0);
    if (moving) start.v_W = Eigen::Vector3d(0.9 * speed, 0, 0);
    frame = test::Render(forest, CameraIntrinsics{}, test::CameraPose(p, 0.0), 0);
    planner.Reset(start, 0);
    planner.SetGoal(Eigen::Vector3d(70, 0, 1.5));
  }
};

void BM_RappidsPlanRound(benchmark::State& state) {
  const int budget = static_cast<int>(state.range(0));
  const double rho = state.range(1) / 1000.0;
  const bool moving = state.range(2) != 0;
  std::vector<std::unique_ptr<Setup>> setups;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    setups.push_back(std::make_unique<Setup>(budget, rho, 3.0, seed, moving));
  }
  double checked = 0, committed = 0, rounds = 0, pyramids = 0, end_point = 0, full = 0, speed = 0,
         input = 0, collision = 0, outside = 0;
  std::size_t i = 0;
  for (auto _ : state) {
    Setup& s = *setups[i++ % setups.size()];
    s.planner.Reset(s.start, 0);
    s.planner.SetGoal(Eigen::Vector3d(70, 0, 1.5));
    s.planner.AddDepthFrame(s.frame);
    const PlanDiagnostics d = s.planner.Plan(0);
    benchmark::DoNotOptimize(d);
    const RappidsRoundStats& st = s.planner.last_stats();
    checked += st.candidates_checked;
    end_point += st.end_point_blocked;
    full += st.full_checks;
    speed += st.speed_rejected;
    input += st.input_infeasible;
    collision += st.collision_blocked;
    outside += st.outside_view;
    pyramids += static_cast<double>(st.pyramids_grown);
    committed += d.status == PlanStatus::kCommitted;
    rounds += 1;
  }
  state.counters["checked_per_round"] = checked / rounds;
  state.counters["end_point_blocked"] = end_point / rounds;
  state.counters["full_checks"] = full / rounds;
  state.counters["speed"] = speed / rounds;
  state.counters["input"] = input / rounds;
  state.counters["collision"] = collision / rounds;
  state.counters["outside"] = outside / rounds;
  state.counters["pyramids_per_round"] = pyramids / rounds;
  state.counters["committed_fraction"] = committed / rounds;
}
// (budget, density·1000, moving): default budget 500 on the paper's 0.075 forest, and
// neighbours, from hover and in flight (2.7 m/s).
BENCHMARK(BM_RappidsPlanRound)
    ->Args({500, 75, 0})
    ->Args({1000, 75, 0})
    ->Args({300, 75, 0})
    ->Args({2000, 75, 0})
    ->Args({1000, 50, 0})
    ->Args({1000, 100, 0})
    ->Args({500, 75, 1})
    ->Args({1000, 75, 1})
    ->Args({1000, 100, 1})
    ->Unit(benchmark::kMillisecond);
// A fixed number of rounds (8 passes over the 8 frames) for repeatable instruction counts:
//   valgrind --tool=callgrind --toggle-collect='arcnav::RappidsPlanner::DoPlan*'
//     build/benchmarks/rappids_benchmark --benchmark_filter='PlanRound/1000/75/0/iterations'
// (one command; instructions per round = the collected total / 64).
BENCHMARK(BM_RappidsPlanRound)->Args({1000, 75, 0})->Iterations(64)->Unit(benchmark::kMillisecond);

// The collision check alone for one trajectory straight ahead, on a fresh frame (tables built).
void BM_RappidsCollisionCheck(benchmark::State& state) {
  const test::SyntheticScene forest = test::Forest(3, 0.075, 0.5, 30.0, -15.0, 15.0, 1.5);
  const Eigen::Vector3d p(0, 0, 1.5);
  const DepthFrame frame = test::Render(forest, CameraIntrinsics{}, test::CameraPose(p, 0.0), 0);
  FlatState start = FlatState::Hover(p, 0.0);
  start.v_W = Eigen::Vector3d(3, 0, 0);
  const MuellerTrajectory tr =
      MuellerTrajectory::ToRest(start, p + Eigen::Vector3d(2.5, 0.2, 0.3), 1.0, {});
  // Reset per iteration as the planner does per frame: no pyramid reused, tables rebuilt in
  // the kept storage (a fresh partitioner would also pay ≈ 7 MB of page faults).
  PyramidPartitioner partitioner(frame, RappidsCollisionOptions{});
  for (auto _ : state) {
    partitioner.Reset(frame);
    benchmark::DoNotOptimize(partitioner.IsCollisionFree(tr));
  }
}
// Worst case: a wall 1.2 m ahead blocks every candidate, so the whole budget is examined.
void BM_RappidsBlockedRound(benchmark::State& state) {
  RappidsOptions o;
  o.budget_candidates = static_cast<int>(state.range(0));
  RappidsPlanner planner(o);
  test::SyntheticScene wall;
  wall.ground = true;
  wall.boxes.push_back({Eigen::Vector3d(1.2, -20, -20), Eigen::Vector3d(1.5, 20, 20)});
  const Eigen::Vector3d p(0, 0, 1.5);
  const DepthFrame frame = test::Render(wall, CameraIntrinsics{}, test::CameraPose(p, 0.0), 0);
  for (auto _ : state) {
    planner.Reset(FlatState::Hover(p, 0.0), 0);
    planner.SetGoal(Eigen::Vector3d(70, 0, 1.5));
    planner.AddDepthFrame(frame);
    benchmark::DoNotOptimize(planner.Plan(0));
  }
}
BENCHMARK(BM_RappidsBlockedRound)->Arg(500)->Arg(1000)->Arg(300)->Unit(benchmark::kMillisecond);

BENCHMARK(BM_RappidsCollisionCheck)->Unit(benchmark::kMicrosecond);

void BM_MuellerFeasibility(benchmark::State& state) {
  FlatState start;
  start.v_W = Eigen::Vector3d(3, 0, 0);
  const MuellerTrajectory tr =
      MuellerTrajectory::ToRest(start, Eigen::Vector3d(2.5, 0.5, 0.2), 1.0, {});
  for (auto _ : state) benchmark::DoNotOptimize(CheckInputFeasibility(tr, MuellerInputLimits{}));
}
BENCHMARK(BM_MuellerFeasibility)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace arcnav

BENCHMARK_MAIN();
