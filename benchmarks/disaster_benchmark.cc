// The disaster suite (DESIGN §7): build time and triangle count per scene, and the cost of a
// 424x240 depth frame (D455 defaults, 10 m range) rendered on one core from poses along the
// scene's checked start-goal paths, looking along the path.
//   build-*/benchmarks/disaster_benchmark --benchmark_min_time=0.5
#include <map>
#include <memory>

#include <benchmark/benchmark.h>

#include "arcnav/scene/depth_camera.h"
#include "arcnav/scene/disaster_reachability.h"
#include "arcnav/scene/disaster_scenes.h"

namespace arcnav {
namespace {

struct Built {
  SceneInstance scene;
  std::vector<Eigen::Isometry3d> poses;
};

const Built& Get(const std::string& name) {
  static std::map<std::string, std::unique_ptr<Built>> cache;
  auto& slot = cache[name];
  if (!slot) {
    slot = std::make_unique<Built>(Built{MakeDisasterScene(name, 1), {}});
    const ClearanceGrid grid(slot->scene.scene, DisasterSearchRegion(slot->scene),
                             DisasterReachability());
    for (const StartGoalPair& p : slot->scene.pairs) {
      const auto path = grid.FindPath(p.start_W, p.goal_W);
      if (!path) continue;
      for (std::size_t i = 0; i + 4 < path->size(); i += 4) {
        const Eigen::Vector3d d = (*path)[i + 4] - (*path)[i];
        Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
        X.translation() = (*path)[i];
        X.linear() = Eigen::AngleAxisd(std::atan2(d.y(), d.x()), Eigen::Vector3d::UnitZ())
                         .toRotationMatrix();
        slot->poses.push_back(X);
      }
    }
  }
  return *slot;
}

void BM_Build(benchmark::State& state, std::string name) {
  std::size_t triangles = 0;
  for (auto _ : state) {
    SceneInstance s = MakeDisasterScene(name, 1);
    triangles = s.scene.triangle_count();
    benchmark::DoNotOptimize(s.pairs.data());
  }
  state.counters["triangles"] = static_cast<double>(triangles);
}

void BM_Render(benchmark::State& state, std::string name) {
  const Built& b = Get(name);
  const DepthCamera camera;
  DepthFrame frame;
  std::size_t k = 0, valid = 0, pixels = 0;
  for (auto _ : state) {
    camera.RenderInto(b.scene.scene, b.poses[k++ % b.poses.size()], 0, &frame);
    valid += frame.CountValid();
    pixels += frame.depth_m.size();
  }
  state.counters["valid_fraction"] = static_cast<double>(valid) / static_cast<double>(pixels);
  state.counters["poses"] = static_cast<double>(b.poses.size());
}

const bool registered = [] {
  for (const DisasterSceneInfo& info : DisasterScenes()) {
    benchmark::RegisterBenchmark(("BM_Build/" + info.name).c_str(), BM_Build, info.name)
        ->Unit(benchmark::kMillisecond)
        ->Iterations(1);
    benchmark::RegisterBenchmark(("BM_Render/" + info.name).c_str(), BM_Render, info.name)
        ->Unit(benchmark::kMillisecond);
  }
  return true;
}();

}  // namespace
}  // namespace arcnav

BENCHMARK_MAIN();
