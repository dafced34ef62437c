// The sensor stage's cost per 424x240 frame on one core (docs/sensing.md): the fast stereo
// model (sim/sensing.h: it must add <= 0.3 ms per frame), the high-fidelity SGM mode
// (sim/sgm_depth.h: the IR pair's render and the match apart) and the render of a forest with
// branches (thin obstacles).
//   taskset -c 1 build/benchmarks/sensing_benchmark --benchmark_repetitions=5
//     --benchmark_report_aggregates_only=true   (one line)
#include <map>

#include <benchmark/benchmark.h>

#include "arcnav/scene/depth_camera.h"
#include "arcnav/scene/scene_registry.h"
#include "arcnav/sim/sensing.h"
#include "arcnav/sim/sgm_depth.h"

namespace arcnav {
namespace {

const SceneInstance& Forest(double branches_per_trunk) {
  static std::map<double, SceneInstance> scenes;
  auto it = scenes.find(branches_per_trunk);
  if (it == scenes.end()) {
    SceneOptions o;
    o.forest.density_per_m2 = 0.1;
    o.forest.branches.per_trunk = branches_per_trunk;
    it = scenes.emplace(branches_per_trunk, MakeScene("forest", o, 1)).first;
  }
  return it->second;
}

// Poses along the pairs' lines, 1 m apart, looking at the goals: every frame differs.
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

// The first 64 rendered frames of a flight through the forest (ρ = 0.1, no branches).
const std::vector<DepthFrame>& FlightFrames() {
  static const std::vector<DepthFrame> frames = [] {
    const SceneInstance& s = Forest(0.0);
    const DepthCamera camera;
    std::vector<DepthFrame> f;
    for (const auto& X : FlightPoses(s)) {
      if (f.size() >= 64) break;
      f.push_back(camera.Render(s.scene, X, 0));
    }
    return f;
  }();
  return frames;
}

// The fast model on rendered forest frames (rendered once, outside the timing; each iteration
// copies a frame, ≈ 5 µs, see BM_CopyFrame, and applies the model). Arg: 0 every part at its
// defaults; 1 without thin structure; 2 without flying pixels; 3 without occlusion; 4 noise,
// quantization and dropouts alone; 5 thin structure alone.
void BM_FastStereoModel(benchmark::State& state) {
  const std::vector<DepthFrame>& frames = FlightFrames();
  SensingOptions sensing;  // the defaults
  const int parts = static_cast<int>(state.range(0));
  if (parts == 1) sensing.thin_structure.enabled = false;
  if (parts == 2 || parts == 4) sensing.depth.flying_pixel_probability = 0.0;
  if (parts == 3 || parts == 4) sensing.depth.occlusion = false;
  if (parts == 4) sensing.thin_structure.enabled = false;
  if (parts == 5) sensing.depth.enabled = false;
  StereoDepthModel model(sensing.depth, sensing.thin_structure, 1);
  DepthFrame frame;
  long long k = 0;
  for (auto _ : state) {
    frame = frames[k % frames.size()];
    model.Apply(k++, &frame);
    benchmark::DoNotOptimize(frame.depth_m.data());
  }
}
BENCHMARK(BM_FastStereoModel)->DenseRange(0, 5)->Unit(benchmark::kMicrosecond);

// The fast model at its defaults through each compiled variant (Arg: 0 baseline x86-64, 1 AVX2,
// 2 AVX-512; the same bits, StereoDepthModel.VectorVariantsGiveTheSameBitsAsTheDefault).
// BM_FastStereoModel/0 runs the dispatched one.
void BM_FastStereoModelIsa(benchmark::State& state) {
  const auto isa = static_cast<StereoDepthModel::Isa>(state.range(0));
  if (!StereoDepthModel::Supports(isa)) {
    state.SkipWithError("this CPU lacks the variant's instructions");
    return;
  }
  const std::vector<DepthFrame>& frames = FlightFrames();
  const SensingOptions sensing;  // the defaults
  StereoDepthModel model(sensing.depth, sensing.thin_structure, 1);
  DepthFrame frame;
  long long k = 0;
  for (auto _ : state) {
    frame = frames[k % frames.size()];
    model.ApplyWith(isa, k++, &frame);
    benchmark::DoNotOptimize(frame.depth_m.data());
  }
  state.SetLabel(ToString(isa));
}
BENCHMARK(BM_FastStereoModelIsa)->DenseRange(0, 2)->Unit(benchmark::kMicrosecond);

void BM_CopyFrame(benchmark::State& state) {
  const SceneInstance& s = Forest(0.0);
  const DepthFrame rendered = DepthCamera().Render(s.scene, FlightPoses(s).front(), 0);
  DepthFrame frame;
  for (auto _ : state) {
    frame = rendered;
    benchmark::DoNotOptimize(frame.depth_m.data());
  }
}
BENCHMARK(BM_CopyFrame)->Unit(benchmark::kMicrosecond);

// Rendering the forest (ρ = 0.1) with Arg branches per trunk (0: today's forest).
void BM_RenderForestWithBranches(benchmark::State& state) {
  const SceneInstance& s = Forest(static_cast<double>(state.range(0)));
  const DepthCamera camera;
  const auto poses = FlightPoses(s);
  DepthFrame frame;
  std::size_t i = 0;
  for (auto _ : state) {
    camera.RenderInto(s.scene, poses[i++ % poses.size()], 0, &frame);
    benchmark::DoNotOptimize(frame.depth_m.data());
  }
  state.counters["branches"] = static_cast<double>(s.scene.capsules().size());
}
BENCHMARK(BM_RenderForestWithBranches)->Arg(0)->Arg(2)->Arg(5)->Unit(benchmark::kMillisecond);

// The high-fidelity mode on the same forest poses (2 branches per trunk): Arg 0 the whole
// frame (Sense), 1 the IR pair's render alone, 2 cv::StereoSGBM's match alone (of a pair
// rendered once).
void BM_SgmDepthModel(benchmark::State& state) {
  const SceneInstance& s = Forest(2.0);
  const auto poses = FlightPoses(s);
  SensingOptions sensing;  // the defaults
  SgmDepthModel model(sensing.sgm, DepthCameraOptions{}, sensing.depth.baseline_m, 1);
  const int part = static_cast<int>(state.range(0));
  const IrStereoPair pair = model.RenderPair(s.scene, poses.front(), 0);
  DepthFrame frame;
  long long k = 0;
  for (auto _ : state) {
    const Eigen::Isometry3d& X_WB = poses[k % poses.size()];
    if (part == 0) {
      frame = model.Sense(s.scene, X_WB, 0, k);
      benchmark::DoNotOptimize(frame.depth_m.data());
    } else if (part == 1) {
      const IrStereoPair p = model.RenderPair(s.scene, X_WB, k);
      benchmark::DoNotOptimize(p.left.grey.data());
    } else {
      model.Match(pair, &frame);
      benchmark::DoNotOptimize(frame.depth_m.data());
    }
    ++k;
  }
}
BENCHMARK(BM_SgmDepthModel)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace arcnav

BENCHMARK_MAIN();
