// Depth history hot paths at 424x240 with a 1 s history (30 frames), on one core
// (docs/perception.md). Scene: a forest of vertical trunks (0.075 trunks/m^2, radius
// 0.1-0.35 m) on a ground plane, rendered analytically; the camera flies forward at 3 m/s,
// 1.5 m above the ground, at 30 Hz. Queries: the samples of 15 forward arcs (yaw rates
// -1..1 rad/s, 3 m/s, 1.5 s, 30 samples each) from the newest pose, r_coll = 0.5 m.
//
//   build-perc/benchmarks/perception_benchmark --benchmark_repetitions=5
//       --benchmark_report_aggregates_only=true   (one line)

#include <algorithm>
#include <cmath>
#include <ctime>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>
#include <nanoflann.hpp>

#include "arcnav/perception/depth_history.h"
#include "arcnav/perception/test/analytic_scene.h"

namespace arcnav {
namespace {

constexpr double kSpeedMps = 3.0;
constexpr double kHeightM = 1.5;
constexpr TimeNs kPeriodNs = kNsPerSecond / 30;
constexpr double kRCollM = 0.5;
constexpr int kPrimitives = 15;
constexpr int kSamples = 30;

struct Fixture {
  std::vector<DepthFrame> frames;        // oldest first, 40 frames
  std::vector<Eigen::Vector3d> samples;  // kPrimitives * kSamples, primitive-major
  Eigen::Vector3d p_WB_newest;

  Fixture() {
    std::mt19937_64 rng(2024);
    test::AnalyticScene scene;
    scene.ground_z_m = 0.0;
    std::uniform_real_distribution<double> x(0.0, 60.0), y(-20.0, 20.0), r(0.1, 0.35);
    const int trunks = static_cast<int>(0.075 * 60.0 * 40.0);
    while (static_cast<int>(scene.cylinders.size()) < trunks) {
      const double cy = y(rng);
      if (std::abs(cy) < 0.6) continue;  // keep the flight line itself clear
      scene.cylinders.push_back({x(rng), cy, r(rng), 8.0});
    }
    const CameraIntrinsics K;  // D455 at 424x240
    for (int i = 0; i < 40; ++i) {
      const Eigen::Vector3d p(-5.0 + kSpeedMps * i * 1e-9 * kPeriodNs, 0.0, kHeightM);
      frames.push_back(scene.Render(K, test::CameraPose(p, 0.0, 0.0), i * kPeriodNs));
      p_WB_newest = p;
    }
    for (int k = 0; k < kPrimitives; ++k) {
      const double w = -1.0 + 2.0 * k / (kPrimitives - 1);
      for (int s = 0; s < kSamples; ++s) {
        const double t = 1.5 * s / (kSamples - 1);
        const double yaw = w * t;
        const Eigen::Vector3d d = std::abs(w) < 1e-9
                                      ? Eigen::Vector3d(kSpeedMps * t, 0, 0)
                                      : Eigen::Vector3d(kSpeedMps / w * std::sin(yaw),
                                                        kSpeedMps / w * (1 - std::cos(yaw)), 0);
        samples.push_back(p_WB_newest + d);
      }
    }
  }

  // A history holding the 30 newest frames.
  DepthHistory FullHistory() const {
    DepthHistory h;
    for (const DepthFrame& f : frames) h.Insert(f);
    return h;
  }
};

const Fixture& F() {
  static const Fixture f;
  return f;
}

// Inserting frames into a full window (30), one per iteration.
void InsertFrames(benchmark::State& state, const DepthHistoryOptions& options) {
  std::vector<DepthFrame> frames = F().frames;
  DepthHistory h(options);
  TimeNs t = 0;
  std::size_t k = 0;
  for (int i = 0; i < 30; ++i, ++k) {
    frames[k % frames.size()].stamp_ns = (t += kPeriodNs);
    h.Insert(frames[k % frames.size()]);
  }
  for (auto _ : state) {
    DepthFrame& f = frames[k++ % frames.size()];
    f.stamp_ns = (t += kPeriodNs);
    h.Insert(f);
  }
  state.counters["frames"] = h.size();
  state.counters["bytes_per_frame"] = static_cast<double>(h.FrameMemoryBytes(0));
  state.counters["compared_per_frame"] =
      static_cast<double>(h.compared_returns()) / static_cast<double>(state.iterations() + 30);
}

// Arg: confirm_frames (0: off, the default; 2: each frame's edge returns checked against the
// two frames before it).
void BM_Insert(benchmark::State& state) {
  DepthHistoryOptions options;
  options.confirm_frames = static_cast<int>(state.range(0));
  InsertFrames(state, options);
}
BENCHMARK(BM_Insert)->Arg(0)->Arg(2)->Unit(benchmark::kMicrosecond);

// Arg: beyond_range_fill_px under the unknown policy (0: off; 24: the vehicle's). The forest's
// ground beyond the range is flagged in these frames, so the fill runs on every one.
void BM_InsertUnknownFill(benchmark::State& state) {
  DepthHistoryOptions options;
  options.no_return_policy = NoReturnPolicy::kUnknown;
  options.beyond_range_fill_px = static_cast<int>(state.range(0));
  InsertFrames(state, options);
}
BENCHMARK(BM_InsertUnknownFill)->Arg(0)->Arg(24)->Unit(benchmark::kMicrosecond);

void BM_IsFree(benchmark::State& state) {
  const DepthHistory h = F().FullHistory();
  const auto& pts = F().samples;
  std::size_t k = 0;
  int free = 0;
  for (auto _ : state) {
    const QueryStatus s = h.IsFree(pts[k], kRCollM);
    if (++k == pts.size()) k = 0;
    free += s == QueryStatus::kFree;
    benchmark::DoNotOptimize(s);
  }
  state.counters["free_fraction"] = static_cast<double>(free) / state.iterations();
}
BENCHMARK(BM_IsFree)->Unit(benchmark::kNanosecond);

// Thread CPU time [ns]: the machine is shared, so wall-clock percentiles would measure the
// other jobs.
double ThreadCpuNs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e9 + ts.tv_nsec;
}

// Per-query latency percentiles over the 450 samples (each timed over kReps repeated calls,
// thread CPU time).
void BM_IsFreeLatencyPercentiles(benchmark::State& state) {
  constexpr int kReps = 256;
  const DepthHistory h = F().FullHistory();
  const auto& pts = F().samples;
  std::vector<double> ns(pts.size());
  for (auto _ : state) {
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const double t0 = ThreadCpuNs();
      for (int rep = 0; rep < kReps; ++rep) benchmark::DoNotOptimize(h.IsFree(pts[i], kRCollM));
      ns[i] = (ThreadCpuNs() - t0) / kReps;
    }
  }
  std::sort(ns.begin(), ns.end());
  state.counters["p50_ns"] = ns[ns.size() / 2];
  state.counters["p90_ns"] = ns[ns.size() * 9 / 10];
  state.counters["p99_ns"] = ns[ns.size() * 99 / 100];
  state.counters["max_ns"] = ns.back();
}
BENCHMARK(BM_IsFreeLatencyPercentiles)->Unit(benchmark::kMicrosecond)->Iterations(3);

void BM_QueryNearest(benchmark::State& state) {
  const DepthHistory h = F().FullHistory();
  const auto& pts = F().samples;
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(h.Query(pts[k], kRCollM));
    if (++k == pts.size()) k = 0;
  }
}
BENCHMARK(BM_QueryNearest)->Unit(benchmark::kNanosecond);

// A planning round's collision checks: 15 primitives x 30 samples, each stopping at its first
// failure.
void BM_TrajectoryBatch(benchmark::State& state) {
  const DepthHistory h = F().FullHistory();
  const auto& pts = F().samples;
  long long checked = 0;
  for (auto _ : state) {
    for (int p = 0; p < kPrimitives; ++p) {
      const BatchResult b = h.IsFreeBatch(
          std::span<const Eigen::Vector3d>(pts.data() + p * kSamples, kSamples), kRCollM);
      checked += b.samples_checked;
      benchmark::DoNotOptimize(b);
    }
  }
  state.counters["samples_checked"] = static_cast<double>(checked) / state.iterations();
}
BENCHMARK(BM_TrajectoryBatch)->Unit(benchmark::kMicrosecond);

// Reference: what NanoMap does per frame, a k-d tree over the frame's points (nanoflann).
struct Cloud {
  std::vector<float> x, y, z;
  std::size_t kdtree_get_point_count() const { return x.size(); }
  float kdtree_get_pt(std::size_t i, std::size_t d) const {
    return d == 0 ? x[i] : (d == 1 ? y[i] : z[i]);
  }
  template <class B>
  bool kdtree_get_bbox(B&) const {
    return false;
  }
};
using KdTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Cloud>, Cloud, 3>;

void BM_ReferenceKdTreeBuild(benchmark::State& state) {
  const DepthFrame& f = F().frames.back();
  const CameraIntrinsics& K = f.intrinsics;
  for (auto _ : state) {
    Cloud c;
    for (int v = 0; v < K.height_px; ++v) {
      for (int u = 0; u < K.width_px; ++u) {
        const float d = f.Depth(u, v);
        if (d <= 0.0f) continue;
        const Eigen::Vector3d q = K.BackProject(u, v, d);
        c.x.push_back(static_cast<float>(q.x()));
        c.y.push_back(static_cast<float>(q.y()));
        c.z.push_back(static_cast<float>(q.z()));
      }
    }
    KdTree tree(3, c, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    benchmark::DoNotOptimize(tree.root_node);
    state.counters["points"] = static_cast<double>(c.x.size());
  }
}
BENCHMARK(BM_ReferenceKdTreeBuild)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace arcnav

BENCHMARK_MAIN();
