// Scene hot paths (DESIGN §7, §11): rendering a 424x240 forest frame (ρ = 0.1) on one core,
// and the ground-truth distance query.
//   build-*/benchmarks/scene_benchmark --benchmark_repetitions=5 --benchmark_report_aggregates_only
#include <random>

#include <benchmark/benchmark.h>

#include "arcnav/scene/depth_camera.h"
#include "arcnav/scene/forest.h"
#include "arcnav/scene/scene_registry.h"

namespace arcnav {
namespace {

const SceneInstance& Forest(double density) {
  static SceneInstance s01 = [] {
    SceneOptions o;
    o.forest.density_per_m2 = 0.1;
    return MakeScene("forest", o, 1);
  }();
  static SceneInstance s0075 = [] {
    SceneOptions o;
    o.forest.density_per_m2 = 0.075;
    return MakeScene("forest", o, 1);
  }();
  static SceneInstance s005 = [] {
    SceneOptions o;
    o.forest.density_per_m2 = 0.05;
    return MakeScene("forest", o, 1);
  }();
  return density > 0.08 ? s01 : (density > 0.06 ? s0075 : s005);
}

// Poses along the first pair's line, 1 m apart, looking at the goal: every frame differs.
std::vector<Eigen::Isometry3d> FlightPoses(const SceneInstance& s) {
  std::vector<Eigen::Isometry3d> poses;
  for (const StartGoalPair& p : s.pairs) {
    for (double x = 0.0; x < 60.0; x += 1.0) {
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.translation() = p.start_W + Eigen::Vector3d(x, 0, 0);
      if (s.scene.DistanceToSurface(X.translation()) > 0.5) poses.push_back(X);
    }
  }
  return poses;
}

void BM_RenderForestFrame(benchmark::State& state) {
  const SceneInstance& s = Forest(state.range(0) / 1000.0);
  const DepthCamera camera;
  const auto poses = FlightPoses(s);
  DepthFrame frame;
  std::size_t i = 0;
  long valid = 0;
  for (auto _ : state) {
    camera.RenderInto(s.scene, poses[i++ % poses.size()], 0, &frame);
    benchmark::DoNotOptimize(frame.depth_m.data());
    valid += frame.CountValid();
  }
  state.counters["trunks"] = static_cast<double>(s.obstacles.size());
  state.counters["valid_px"] = static_cast<double>(valid) / state.iterations();
}
// Arg: density [1/1000 m^2].
BENCHMARK(BM_RenderForestFrame)->Arg(100)->Arg(75)->Arg(50)->Unit(benchmark::kMillisecond);

// The floor: ground plane only (ray set-up, the analytic ground, quantisation).
void BM_RenderEmptyFrame(benchmark::State& state) {
  const SceneInstance s = MakeScene("empty", SceneOptions{}, 1);
  const DepthCamera camera;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  X_WB.translation() = s.pairs[0].start_W;
  DepthFrame frame;
  for (auto _ : state) {
    camera.RenderInto(s.scene, X_WB, 0, &frame);
    benchmark::DoNotOptimize(frame.depth_m.data());
  }
}
BENCHMARK(BM_RenderEmptyFrame)->Unit(benchmark::kMillisecond);

void BM_DistanceToSurface(benchmark::State& state) {
  const SceneInstance& s = Forest(0.1);
  std::mt19937_64 rng(1);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 4096; ++i) {
    points.emplace_back(UniformFromBits(rng()) * 90.0, (UniformFromBits(rng()) - 0.5) * 60.0,
                        state.range(0) == 0 ? 1.5 : UniformFromBits(rng()) * 8.0);
  }
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(s.scene.DistanceToSurface(points[i++ & 4095]));
}
// 0: at flight altitude 1.5 m (the ground bounds the search); 1: heights up to 8 m.
BENCHMARK(BM_DistanceToSurface)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_BuildForestScene(benchmark::State& state) {
  SceneOptions o;
  std::uint64_t seed = 0;
  for (auto _ : state) benchmark::DoNotOptimize(MakeScene("forest", o, ++seed).obstacles.size());
}
BENCHMARK(BM_BuildForestScene)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace arcnav

BENCHMARK_MAIN();
