// The disaster suite (DESIGN §7): build time and triangle count per scene, and the cost of a
// 424x240 depth frame (D455 defaults, 10 m range) rendered on one core from poses along the
// scene's checked start-goal paths, looking along the path; and Forward-Arc's goal guidance
// (planning/guidance.h) on those frames: inserting one frame, the first update of a map that
// holds a whole flight's frames (blocked cells rebuilt + A*), and the cost-to-go of 15 arc ends;
// and a Forward-Arc planning round from hover with 30 of those frames in its history, with and
// without the near-field check against every kept frame.
//   build-*/benchmarks/disaster_benchmark --benchmark_min_time=0.5
#include <map>
#include <memory>

#include <benchmark/benchmark.h>

#include "arcnav/planning/forward_arc_planner.h"
#include "arcnav/planning/guidance.h"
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

// Frames along pair 0's checked path, and a guidance map for pair 0 holding all of them.
struct GuidanceSetup {
  std::vector<DepthFrame> frames;
  Eigen::Vector3d start, goal;
};

const GuidanceSetup& GetGuidance(const std::string& name) {
  static std::map<std::string, std::unique_ptr<GuidanceSetup>> cache;
  auto& slot = cache[name];
  if (!slot) {
    const Built& b = Get(name);
    slot = std::make_unique<GuidanceSetup>();
    slot->start = b.scene.pairs[0].start_W;
    slot->goal = b.scene.pairs[0].goal_W;
    const DepthCamera camera;
    for (std::size_t i = 0; i < b.poses.size(); i += 2) {
      DepthFrame f;
      camera.RenderInto(b.scene.scene, b.poses[i], 0, &f);
      slot->frames.push_back(std::move(f));
    }
  }
  return *slot;
}

// Arg: guidance.edge_window_px (0: every return; 2: vehicle.yaml's, returns behind a depth
// edge left out).
void BM_GuidanceInsert(benchmark::State& state, std::string name) {
  const GuidanceSetup& s = GetGuidance(name);
  GuidanceOptions options;
  options.edge_window_px = static_cast<int>(state.range(0));
  Guidance g(options);
  g.SetGoal(s.goal, s.start);
  std::size_t k = 0;
  for (auto _ : state) g.Insert(s.frames[k++ % s.frames.size()]);
  state.counters["points"] = static_cast<double>(g.stats().points_inserted) / state.iterations();
}

void BM_GuidanceFirstUpdate(benchmark::State& state, std::string name) {
  const GuidanceSetup& s = GetGuidance(name);
  Guidance g;
  g.SetGoal(s.goal, s.start);
  for (const DepthFrame& f : s.frames) g.Insert(f);
  double t = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    g.SetGoal(s.goal, s.start);  // forgets the path and the blocked cells, keeps the returns
    state.ResumeTiming();
    g.Update(s.start, t += 1.0);
  }
  state.counters["blocked_cells"] = g.stats().blocked_cells;
  state.counters["expansions"] = g.stats().last_expansions;
}

void BM_GuidanceCostToGo15(benchmark::State& state, std::string name) {
  const GuidanceSetup& s = GetGuidance(name);
  Guidance g;
  g.SetGoal(s.goal, s.start);
  for (const DepthFrame& f : s.frames) g.Insert(f);
  g.Update(s.start, 0.0);
  std::vector<Eigen::Vector3d> ends;
  for (int i = 0; i < 15; ++i) {
    const double a = -1.2 + 2.4 * i / 14.0;
    ends.push_back(s.start + 6.0 * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0));
  }
  for (auto _ : state) {
    double c = 0.0;
    for (const Eigen::Vector3d& e : ends) c += g.CostToGo(e);
    benchmark::DoNotOptimize(c);
  }
  state.counters["path_points"] = static_cast<double>(g.path().size());
}

// One round of the planner from hover at the 30th frame's pose (a third of the way along pair
// 0's path), the 30 frames before it in the history; Arg 1: the planner's held_view answer
// rule, 0: NanoMap's rule.
void BM_ForwardArcRound(benchmark::State& state, std::string name) {
  const GuidanceSetup& s = GetGuidance(name);
  ForwardArcOptions options;
  options.history.answer_rule = state.range(0) != 0 ? AnswerRule::kHeldView : AnswerRule::kNanoMap;
  ForwardArcPlanner planner(options);
  const std::size_t last = std::min<std::size_t>(s.frames.size() / 3 + 30, s.frames.size()) - 1;
  const std::size_t first = last >= 29 ? last - 29 : 0;
  const Eigen::Isometry3d& X = s.frames[last].X_WC;
  const Eigen::Vector3d forward = X.linear().col(2);
  const FlatState hover = FlatState::Hover(X.translation(), std::atan2(forward.y(), forward.x()));
  constexpr TimeNs kFrame = 33'333'333;
  int feasible = 0, narrow = 0;
  for (auto _ : state) {
    state.PauseTiming();
    planner.Reset(hover, 0);
    planner.SetGoal(s.goal);
    for (std::size_t i = first; i <= last; ++i) {
      DepthFrame f = s.frames[i];
      f.stamp_ns = static_cast<TimeNs>(i - first) * kFrame;
      planner.AddDepthFrame(f);
    }
    state.ResumeTiming();
    const PlanDiagnostics d = planner.Plan(static_cast<TimeNs>(last - first) * kFrame);
    feasible = d.feasible_count;
    narrow = planner.last_round().pass == "narrow" ? 1 : 0;
    benchmark::DoNotOptimize(d.cost);
  }
  state.counters["feasible"] = feasible;
  state.counters["narrow"] = narrow;
}

const bool registered = [] {
  for (const DisasterSceneInfo& info : DisasterScenes()) {
    benchmark::RegisterBenchmark(("BM_Build/" + info.name).c_str(), BM_Build, info.name)
        ->Unit(benchmark::kMillisecond)
        ->Iterations(1);
    benchmark::RegisterBenchmark(("BM_Render/" + info.name).c_str(), BM_Render, info.name)
        ->Unit(benchmark::kMillisecond);
  }
  for (const std::string name : {"cave2", "sewer5"}) {
    benchmark::RegisterBenchmark(("BM_GuidanceInsert/" + name).c_str(), BM_GuidanceInsert, name)
        ->Arg(0)
        ->Arg(2)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("BM_GuidanceFirstUpdate/" + name).c_str(), BM_GuidanceFirstUpdate,
                                 name)
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("BM_GuidanceCostToGo15/" + name).c_str(), BM_GuidanceCostToGo15,
                                 name)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("BM_ForwardArcRound/" + name).c_str(), BM_ForwardArcRound, name)
        ->Arg(1)
        ->Arg(0)
        ->Unit(benchmark::kMillisecond);
  }
  return true;
}();

}  // namespace
}  // namespace arcnav

BENCHMARK_MAIN();
