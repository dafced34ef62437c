#include "arcnav/perception/depth_history.h"

#include <cmath>
#include <limits>
#include <map>
#include <random>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/perception/test/analytic_scene.h"

namespace arcnav {
namespace {

using test::AnalyticScene;
using test::CameraPose;
using ::testing::HasSubstr;

constexpr double kInf = std::numeric_limits<double>::infinity();
// Rounding tolerance of the pyramid against brute force (DepthHistory header: < 1e-9 m).
constexpr double kTolM = 1e-9;

CameraIntrinsics SmallCamera(int w, int h) {
  CameraIntrinsics k;
  k.width_px = w;
  k.height_px = h;
  k.fx_px = k.fy_px = 212.5 * w / 424.0;
  k.cx_px = w / 2.0;
  k.cy_px = h / 2.0;
  return k;
}

// ---- Brute-force reference: the semantics of depth_history.h, coded independently. ----

QueryStatus RefSee(const DepthFrame& f, const DepthHistoryOptions& o, const Eigen::Vector3d& p_W) {
  const Eigen::Vector3d p_C = f.X_WC.inverse() * p_W;
  const CameraIntrinsics& K = f.intrinsics;
  if (p_C.norm() <= o.self_radius_m) return QueryStatus::kFree;
  if (p_C.z() <= 0.0) return QueryStatus::kBehind;
  const Eigen::Vector2d uv = K.Project(p_C);
  const double u = std::round(uv.x()), v = std::round(uv.y());
  if (!(u >= 0 && u < K.width_px && v >= 0 && v < K.height_px)) return QueryStatus::kOutsideView;
  if (p_C.z() > K.max_range_m) return QueryStatus::kBeyondRange;
  // A refuted return (confirm_frames) still bounds what its frame sees free.
  const double d = f.Depth(static_cast<int>(u), static_cast<int>(v));
  if (d == 0.0) {
    const std::size_t i = static_cast<std::size_t>(v) * K.width_px + static_cast<std::size_t>(u);
    if (f.BeyondRange(i)) return QueryStatus::kFree;  // a return beyond the range
    return o.no_return_policy == NoReturnPolicy::kUnknown ? QueryStatus::kOccluded
                                                          : QueryStatus::kFree;
  }
  return p_C.z() < d - o.occlusion_margin_m ? QueryStatus::kFree : QueryStatus::kOccluded;
}

// beyond_range_fill_px (kUnknown), coded independently: a pixel without a return is flagged
// beyond range when a flagged pixel and no return lie within h pixels (a (2h+1)-square) of it
// in the frame as it came, scanned pixel by pixel.
DepthFrame RefSpread(const DepthFrame& f, int h) {
  DepthFrame out = f;
  if (f.beyond_range.empty() || h <= 0) return out;
  const int W = f.intrinsics.width_px, H = f.intrinsics.height_px;
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * W + u;
      if (f.depth_m[i] != 0.0f || f.BeyondRange(i)) continue;
      bool flagged = false, returned = false;
      for (int vv = std::max(v - h, 0); vv <= std::min(v + h, H - 1); ++vv) {
        for (int uu = std::max(u - h, 0); uu <= std::min(u + h, W - 1); ++uu) {
          const std::size_t j = static_cast<std::size_t>(vv) * W + uu;
          flagged = flagged || f.BeyondRange(j);
          returned = returned || f.depth_m[j] != 0.0f;
        }
      }
      if (flagged && !returned) out.beyond_range[i] = 1;
    }
  }
  return out;
}

// A reference frame: the inserted frame and which of its returns the multi-view check refuted.
struct RefFrame {
  DepthFrame f;
  std::vector<bool> refuted;  // per pixel; empty: none
};

double RefNearest(const RefFrame& rf, const Eigen::Vector3d& p_W) {
  const DepthFrame& f = rf.f;
  const Eigen::Vector3d p_C = f.X_WC.inverse() * p_W;
  double best = kInf;
  for (int v = 0; v < f.intrinsics.height_px; ++v) {
    for (int u = 0; u < f.intrinsics.width_px; ++u) {
      const double d = f.Depth(u, v);
      const std::size_t i = static_cast<std::size_t>(v) * f.intrinsics.width_px + u;
      if (d > 0.0 && (rf.refuted.empty() || !rf.refuted[i])) {
        best = std::min(best, (f.intrinsics.BackProject(u, v, d) - p_C).norm());
      }
    }
  }
  return best;
}

// The multi-view check of depth_history.h (confirm_frames), coded independently: which returns
// of `f` one of the frames `before` refutes.
std::vector<bool> RefRefuted(const DepthFrame& f, const std::vector<const DepthFrame*>& before,
                             const DepthHistoryOptions& o) {
  const CameraIntrinsics& K = f.intrinsics;
  std::vector<bool> out(f.depth_m.size(), false);
  const auto tol = [&o](double z) {
    return o.confirm_tolerance_m + o.confirm_tolerance_per_m2 * z * z;
  };
  for (int v = 0; v < K.height_px; ++v) {
    for (int u = 0; u < K.width_px; ++u) {
      const double d = f.Depth(u, v);
      if (d <= 0.0) continue;
      bool edge = false;
      const int nb[4][2] = {{u - 1, v}, {u + 1, v}, {u, v - 1}, {u, v + 1}};
      for (const auto& n : nb) {
        if (n[0] < 0 || n[0] >= K.width_px || n[1] < 0 || n[1] >= K.height_px) continue;
        const double dn = f.Depth(n[0], n[1]);
        edge = edge || (dn > 0.0 && std::abs(dn - d) > tol(d));
      }
      if (!edge) continue;
      const Eigen::Vector3d p_W = f.X_WC * K.BackProject(u, v, d);
      for (const DepthFrame* g : before) {
        const CameraIntrinsics& G = g->intrinsics;
        const Eigen::Vector3d p = g->X_WC.inverse() * p_W;
        if (p.z() <= 0.0 || p.z() < G.min_range_m || p.z() > G.max_range_m) continue;
        const Eigen::Vector2d uv = G.Project(p);
        const int uc = static_cast<int>(std::round(uv.x())),
                  vc = static_cast<int>(std::round(uv.y()));
        if (uc < 0 || uc >= G.width_px || vc < 0 || vc >= G.height_px) continue;
        const double dc = g->Depth(uc, vc);
        const std::size_t c = static_cast<std::size_t>(vc) * G.width_px + uc;
        const bool through = dc > 0.0 ? dc > p.z() + tol(p.z()) : g->BeyondRange(c);
        if (!through) continue;
        bool support = false;
        const int w = o.confirm_window_px;
        for (int vv = vc - w; vv <= vc + w; ++vv) {
          for (int uu = uc - w; uu <= uc + w; ++uu) {
            if (uu < 0 || uu >= G.width_px || vv < 0 || vv >= G.height_px) continue;
            const double dq = g->Depth(uu, vv);
            support = support || (dq > 0.0 && std::abs(dq - p.z()) <= tol(p.z()));
          }
        }
        if (!support) out[static_cast<std::size_t>(v) * K.width_px + u] = true;
      }
    }
  }
  return out;
}

// The frustum's four side planes as inward unit normals, from the rays through the outer
// corners of the image (an independent construction from the history's x = a z, y = b z).
std::vector<Eigen::Vector3d> RefSidePlanes(const CameraIntrinsics& K) {
  const double l = -0.5, r = K.width_px - 0.5, t = -0.5, b = K.height_px - 0.5;
  const auto ray = [&](double u, double v) {
    return Eigen::Vector3d((u - K.cx_px) / K.fx_px, (v - K.cy_px) / K.fy_px, 1.0);
  };
  const Eigen::Vector3d tl = ray(l, t), tr = ray(r, t), bl = ray(l, b), br = ray(r, b);
  std::vector<Eigen::Vector3d> n{tl.cross(bl), br.cross(tr), tr.cross(tl), bl.cross(br)};
  const Eigen::Vector3d centre = ray(0.5 * (l + r), 0.5 * (t + b));  // inside the frustum
  for (Eigen::Vector3d& v : n) {
    v.normalize();
    if (v.dot(centre) < 0.0) v = -v;
  }
  return n;
}

// The ball of radius r about p_W lies inside the frame's frustum and range (with kUnknown and
// kFreePastBlindBand, also beyond min_range_m: nearer, a surface leaves no return).
bool RefHolds(const DepthFrame& f, const DepthHistoryOptions& o, const Eigen::Vector3d& p_W,
              double r) {
  const Eigen::Vector3d p_C = f.X_WC.inverse() * p_W;
  if (p_C.z() + r > f.intrinsics.max_range_m) return false;
  if (o.no_return_policy != NoReturnPolicy::kFreeToRange &&
      p_C.z() - r < f.intrinsics.min_range_m) {
    return false;
  }
  for (const Eigen::Vector3d& n : RefSidePlanes(f.intrinsics)) {
    if (n.dot(p_C) < r) return false;
  }
  return true;
}

// r / sin θ, θ the smallest angle between the optical axis and a side plane; 0 when the axis
// is not strictly inside the frustum (a principal point on or beyond the image's edge).
double RefNearField(const CameraIntrinsics& K, double r) {
  double sin_min = 1.0;
  for (const Eigen::Vector3d& n : RefSidePlanes(K)) {
    sin_min = std::min(sin_min, n.dot(Eigen::Vector3d::UnitZ()));
  }
  return sin_min > 1e-12 ? r / sin_min : 0.0;
}

struct RefResult {
  QueryStatus status = QueryStatus::kNoData;
  double distance = 0.0;
  int index = -1;
};

// frames: newest first; takeoff: the first frame inserted. The answer rules of
// depth_history.h, coded independently.
RefResult RefQuery(const std::vector<RefFrame>& frames, const DepthFrame& takeoff,
                   const DepthHistoryOptions& o, const Eigen::Vector3d& p_W, double r) {
  RefResult out;
  const bool held_view = o.answer_rule == AnswerRule::kHeldView && r > 0.0;
  int first_free = -1;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const QueryStatus s = RefSee(frames[i].f, o, p_W);
    if (i == 0) out.status = s;
    if (s != QueryStatus::kFree) continue;
    if (first_free < 0) first_free = static_cast<int>(i);
    if (held_view && !RefHolds(frames[i].f, o, p_W, r)) continue;
    out.index = static_cast<int>(i);
    out.distance = RefNearest(frames[i], p_W);
    out.status = out.distance < r ? QueryStatus::kNearObstacle : QueryStatus::kFree;
    return out;
  }
  if (first_free < 0) return out;
  // held_view, and no frame holds the ball: the near field of the newest frame seeing p free,
  // or with the blind band unseen the take-off camera's, against every frame's points.
  const DepthFrame& f = frames[first_free].f;
  const bool takeoff_zone =
      o.no_return_policy != NoReturnPolicy::kFreeToRange &&
      (p_W - takeoff.X_WC.translation()).norm() <= takeoff.intrinsics.min_range_m + r;
  if (!takeoff_zone && (f.X_WC.inverse() * p_W).norm() > RefNearField(f.intrinsics, r)) {
    out.status = out.status == QueryStatus::kFree ? QueryStatus::kOutsideView : out.status;
    return out;
  }
  out.index = first_free;
  out.distance = kInf;
  for (const RefFrame& g : frames) out.distance = std::min(out.distance, RefNearest(g, p_W));
  out.status = out.distance < r ? QueryStatus::kNearObstacle : QueryStatus::kFree;
  return out;
}

// ---- Random scenes ----

AnalyticScene RandomScene(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> x(0.5, 9.0), y(-4.0, 4.0), z(-2.0, 2.0), rad(0.1, 1.0);
  AnalyticScene s;
  const int n = std::uniform_int_distribution<int>(2, 8)(rng);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d c(x(rng), y(rng), z(rng));
    if (rng() % 2) {
      s.spheres.push_back({c, rad(rng)});
    } else {
      const Eigen::Vector3d h(rad(rng), rad(rng), rad(rng));
      s.boxes.push_back({c - h, c + h});
    }
  }
  if (rng() % 2) s.ground_z_m = -std::uniform_real_distribution<double>(1.0, 2.5)(rng);
  return s;
}

// A sequence of frames (oldest first) from a camera drifting forward with random yaw/pitch.
std::vector<DepthFrame> RandomFrames(const AnalyticScene& scene, const CameraIntrinsics& K,
                                     int count, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<DepthFrame> out;
  Eigen::Vector3d p(-1.0, 0.3 * unit(rng), 0.3 * unit(rng));
  TimeNs t = 5 * kNsPerSecond + static_cast<TimeNs>(rng() % 1000);
  for (int i = 0; i < count; ++i) {
    p += Eigen::Vector3d(0.1 + 0.1 * unit(rng), 0.1 * unit(rng), 0.05 * unit(rng));
    out.push_back(scene.Render(K, CameraPose(p, 0.4 * unit(rng), 0.2 * unit(rng)), t));
    t += 33'333'333 + static_cast<TimeNs>(rng() % 1000);
  }
  return out;
}

// Query points: uniform in the scene box, near obstacle points of a frame, and near cameras.
std::vector<Eigen::Vector3d> QueryPoints(const std::vector<DepthFrame>& frames, int n,
                                         std::mt19937_64& rng) {
  std::uniform_real_distribution<double> x(-2.0, 11.0), y(-5.0, 5.0), z(-3.0, 3.0), off(-0.8, 0.8),
      unit(0.0, 1.0);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < n; ++i) {
    const int kind = i % 3;
    const DepthFrame& f = frames[rng() % frames.size()];
    if (kind == 0) {
      pts.emplace_back(x(rng), y(rng), z(rng));
    } else if (kind == 1) {
      // Near a (random) obstacle point, or at a random depth along a pixel ray.
      const int u = static_cast<int>(rng() % f.intrinsics.width_px);
      const int v = static_cast<int>(rng() % f.intrinsics.height_px);
      const double d = f.Depth(u, v) > 0 ? f.Depth(u, v) : 10.0 * unit(rng);
      const Eigen::Vector3d q_C = f.intrinsics.BackProject(u, v, d * (0.5 + 0.6 * unit(rng)));
      pts.push_back(f.X_WC * q_C + Eigen::Vector3d(off(rng), off(rng), off(rng)) * 0.5);
    } else {
      pts.push_back(f.X_WC.translation() + Eigen::Vector3d(off(rng), off(rng), off(rng)));
    }
  }
  return pts;
}

// Runs history vs brute force on one random scene; returns the status histogram of Query.
void CompareOnRandomScene(std::uint64_t seed, const CameraIntrinsics& K, int frames_count,
                          int queries, std::map<QueryStatus, int>* histogram,
                          std::map<int, int>* answering, int* memo_answers, int* refuted_total,
                          int* spread_total) {
  std::mt19937_64 rng(seed);
  DepthHistoryOptions o;
  o.occlusion_margin_m = std::uniform_real_distribution<double>(0.0, 0.3)(rng);
  o.self_radius_m = std::uniform_real_distribution<double>(0.0, 0.5)(rng);
  constexpr NoReturnPolicy kPolicies[] = {NoReturnPolicy::kFreeToRange, NoReturnPolicy::kUnknown,
                                          NoReturnPolicy::kFreePastBlindBand};
  o.no_return_policy = kPolicies[rng() % 3];
  o.max_frames = 1 + static_cast<int>(rng() % 8);
  o.answer_rule = rng() % 2 ? AnswerRule::kHeldView : AnswerRule::kNanoMap;
  // The multi-view check in half the scenes, with spurious returns (flying pixels in front of
  // the surfaces, returns where there was none) for it to refute.
  const bool confirm = rng() % 2 == 0;
  if (confirm) {
    o.confirm_frames = 1 + static_cast<int>(rng() % 3);
    o.confirm_window_px = static_cast<int>(rng() % 4);
    o.confirm_tolerance_m = std::uniform_real_distribution<double>(0.02, 0.3)(rng);
    o.confirm_tolerance_per_m2 = std::uniform_real_distribution<double>(0.0, 0.05)(rng);
  }
  // beyond_range_fill_px under kUnknown in half the scenes, from a stream of its own (the
  // scenes and queries stay those of the seed).
  std::mt19937_64 fill_rng(seed ^ 0xF111ULL);
  if (o.no_return_policy == NoReturnPolicy::kUnknown && fill_rng() % 2 == 0) {
    o.beyond_range_fill_px = 1 + static_cast<int>(fill_rng() % 4);
  }
  const AnalyticScene scene = RandomScene(rng);
  std::vector<DepthFrame> all = RandomFrames(scene, K, frames_count, rng);
  // Half the scenes flag some pixels without a return as returns beyond the range.
  if (rng() % 2) {
    for (DepthFrame& f : all) {
      f.beyond_range.assign(f.depth_m.size(), 0);
      for (std::size_t i = 0; i < f.depth_m.size(); ++i) {
        f.beyond_range[i] = f.depth_m[i] == 0.0f && rng() % 2 ? 1 : 0;
      }
    }
  }
  if (confirm) {
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (DepthFrame& f : all) {
      for (std::size_t i = 0; i < f.depth_m.size(); ++i) {
        float& d = f.depth_m[i];
        if (unit(rng) >= 0.05 || f.BeyondRange(i)) continue;
        // Within [min_range_m, max_range_m], as DepthFrame::Validate requires.
        const double lo = f.intrinsics.min_range_m, hi = f.intrinsics.max_range_m;
        const double spurious =
            d > 0.0f ? d * (0.2 + 0.75 * unit(rng)) : lo + (hi - lo) * unit(rng);
        d = static_cast<float>(std::clamp(spurious, lo, hi));
      }
    }
  }
  DepthHistory history(o);
  for (const DepthFrame& f : all) history.Insert(f);
  // The frames as the history reads them: with beyond_range_fill_px, flags spread.
  std::vector<DepthFrame> seen;
  for (const DepthFrame& f : all) {
    seen.push_back(
        o.no_return_policy == NoReturnPolicy::kUnknown ? RefSpread(f, o.beyond_range_fill_px) : f);
  }
  *spread_total += [&] {
    int n = 0;
    for (std::size_t k = 0; k < all.size(); ++k) {
      for (std::size_t i = 0; i < all[k].depth_m.size(); ++i) {
        n += seen[k].BeyondRange(i) && !all[k].BeyondRange(i) ? 1 : 0;
      }
    }
    return n;
  }();
  // The window after inserting frames [0, n), newest first, applied independently.
  const auto window = [&](int n) {
    std::vector<int> held;
    for (int i = n - 1; i >= 0; --i) {
      if (static_cast<int>(held.size()) < o.max_frames &&
          all[n - 1].stamp_ns - all[i].stamp_ns < FromSeconds(o.history_s)) {
        held.push_back(i);
      }
    }
    return held;
  };
  std::vector<RefFrame> ref;  // newest first
  int refuted = 0;
  for (const int i : window(static_cast<int>(all.size()))) {
    RefFrame rf{seen[i], {}};
    if (o.confirm_frames > 0) {
      std::vector<const DepthFrame*> before;  // held when frame i was inserted, newest first
      for (const int j : window(i)) {
        if (static_cast<int>(before.size()) < o.confirm_frames) before.push_back(&seen[j]);
      }
      rf.refuted = RefRefuted(seen[i], before, o);
      refuted += static_cast<int>(std::count(rf.refuted.begin(), rf.refuted.end(), true));
    }
    ref.push_back(std::move(rf));
  }
  *refuted_total += refuted;
  if (o.confirm_frames == 0) {
    ASSERT_EQ(history.refuted_returns(), 0);
  }
  ASSERT_EQ(history.size(), static_cast<int>(ref.size()));
  for (int i = 0; i < history.size(); ++i) ASSERT_EQ(history.stamp_ns(i), ref[i].f.stamp_ns);

  std::uniform_real_distribution<double> radius(0.05, 1.5);
  for (const Eigen::Vector3d& p : QueryPoints(all, queries, rng)) {
    const double r = radius(rng);
    const RefResult want = RefQuery(ref, all.front(), o, p, r);
    const QueryResult got = history.Query(p, r);
    SCOPED_TRACE(::testing::Message() << "seed " << seed << " p " << p.transpose() << " r " << r);
    ASSERT_EQ(got.frame_index, want.index);
    if (want.index >= 0) {
      ASSERT_EQ(got.frame_stamp_ns, ref[want.index].f.stamp_ns);
      if (std::isinf(want.distance)) {
        ASSERT_TRUE(std::isinf(got.nearest_distance_m));
      } else {
        ASSERT_NEAR(got.nearest_distance_m, want.distance, kTolM);
      }
      if (o.answer_rule == AnswerRule::kNanoMap) {
        for (int i = 0; i < want.index; ++i) {
          ASSERT_NE(history.Visibility(p, i), QueryStatus::kFree);
        }
      }
      ASSERT_EQ(history.Visibility(p, want.index), QueryStatus::kFree);
    }
    // The cut-off search (NanoMap's rule, whatever the answer rule): exact below the cutoff
    // (here r, drawn per point), +inf beyond it; the callback sees the answering frame and the
    // point in its camera.
    DepthHistoryOptions nanomap = o;
    nanomap.answer_rule = AnswerRule::kNanoMap;
    const RefResult want0 = RefQuery(ref, all.front(), nanomap, p, 0.0);
    int cutoff_calls = 0;
    const QueryResult cut = history.Query(p, [&](int i, const Eigen::Vector3d& p_C) {
      ++cutoff_calls;
      EXPECT_EQ(i, want0.index);
      EXPECT_LT((history.X_WC(i) * p_C - p).norm(), 1e-9);
      return r;
    });
    ASSERT_EQ(cut.frame_index, want0.index);
    ASSERT_EQ(cutoff_calls, want0.index >= 0 ? 1 : 0);
    if (want0.index >= 0 && want0.distance < r - kTolM) {
      ASSERT_NEAR(cut.nearest_distance_m, want0.distance, kTolM);
    } else if (want0.index >= 0 && want0.distance > r + kTolM) {
      ASSERT_TRUE(std::isinf(cut.nearest_distance_m));
    }
    const QueryStatus fast = history.IsFree(p, r);
    if (std::abs(want.distance - r) > kTolM) {
      ASSERT_EQ(got.status, want.status);
      ASSERT_EQ(fast, want.status);
    }
    // The conservative guarantee, stated on its own: never free when brute force finds an
    // obstacle point within r - tolerance.
    if (want.index >= 0 && want.distance < r - kTolM) {
      ASSERT_NE(fast, QueryStatus::kFree);
    }
    (*histogram)[want.status]++;
    (*answering)[want.index]++;
    // Queries about p, as a trajectory's samples and the library's shared first metres make
    // them: IsFree answers them from its memo (free balls, returns found) whenever it can, and
    // must give the search's answer.
    std::uniform_real_distribution<double> offset(-0.25, 0.25);
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d q = p + Eigen::Vector3d(offset(rng), offset(rng), offset(rng));
      const double rq = k % 2 == 0 ? r : radius(rng);
      const RefResult want_q = RefQuery(ref, all.front(), o, q, rq);
      const QueryStatus fast_q = history.IsFree(q, rq);
      if (std::abs(want_q.distance - rq) > kTolM) {
        ASSERT_EQ(fast_q, want_q.status) << "near p";
      }
      if (want_q.index >= 0 && want_q.distance < rq - kTolM) {
        ASSERT_NE(fast_q, QueryStatus::kFree);
      }
    }
  }
  *memo_answers += static_cast<int>(history.memo_answers());
}

TEST(DepthHistory, MatchesBruteForceOnSmallRandomScenes) {
  std::map<QueryStatus, int> histogram;
  std::map<int, int> answering;
  int memo_answers = 0, refuted = 0, spread = 0;
  // Sizes that are and are not multiples of the 4x4 leaf tiles, down to a single pixel.
  const int sizes[4][2] = {{48, 28}, {37, 23}, {13, 6}, {1, 1}};
  for (std::uint64_t seed = 1; seed <= 80; ++seed) {
    const int* wh = sizes[seed % 4];
    CompareOnRandomScene(seed, SmallCamera(wh[0], wh[1]), 10, 300, &histogram, &answering,
                         &memo_answers, &refuted, &spread);
  }
  EXPECT_GE(refuted, 200);  // returns the multi-view check refuted in the held frames
  EXPECT_GE(spread, 200);   // pixels beyond_range_fill_px flagged in the inserted frames
  // The scenes must exercise every status and older answering frames, or the test is weak.
  for (QueryStatus s :
       {QueryStatus::kFree, QueryStatus::kNearObstacle, QueryStatus::kOccluded,
        QueryStatus::kOutsideView, QueryStatus::kBeyondRange, QueryStatus::kBehind}) {
    EXPECT_GE(histogram[s], 50) << ToString(s);
  }
  int older = 0;
  for (const auto& [index, n] : answering) older += index >= 1 ? n : 0;
  EXPECT_GE(older, 500);
  EXPECT_GE(answering[-1], 500);
  EXPECT_GE(memo_answers, 2000);  // of the 96 000 queries about the random points
}

TEST(DepthHistory, MatchesBruteForceOnFullSizeFrames) {
  std::map<QueryStatus, int> histogram;
  std::map<int, int> answering;
  int memo_answers = 0, refuted = 0, spread = 0;
  for (std::uint64_t seed = 100; seed < 104; ++seed) {
    CompareOnRandomScene(seed, CameraIntrinsics{}, 3, 150, &histogram, &answering, &memo_answers,
                         &refuted, &spread);
  }
  EXPECT_GE(histogram[QueryStatus::kNearObstacle], 20);
  EXPECT_GE(histogram[QueryStatus::kFree], 20);
}

// The pyramid prunes by the boxes of its tiles' returns (rounded outwards to float), never
// the tile that holds the nearest return. Beside a wall seen at a grazing angle (a sewer's,
// a corridor's: tiles that span metres of depth and millimetres of x), on a floor and among
// trunks, the nearest distance equals brute force's to the bit, computed as the history does
// (in the camera's frame, each return (a d, b d, d)), and IsFree turns at it.
TEST(DepthHistory, ThePyramidNeverPrunesTheNearestReturn) {
  AnalyticScene scene;
  scene.ground_z_m = 0.0;
  scene.boxes.push_back({Eigen::Vector3d(-5, 0.55, -1), Eigen::Vector3d(30, 1.0, 4)});  // wall
  scene.cylinders.push_back({6.0, -1.5, 0.3, 8.0});
  scene.cylinders.push_back({3.0, -0.9, 0.15, 8.0});
  const CameraIntrinsics K;
  const DepthFrame f = scene.Render(K, CameraPose({0, 0, 1.2}, 0.05, 0.0), 0);
  DepthHistory history;
  history.Insert(f);
  const Eigen::Isometry3d X_CW = f.X_WC.inverse(Eigen::Isometry);
  const Eigen::Matrix3d R_CW = X_CW.linear();
  const Eigen::Vector3d p_CW = X_CW.translation();
  const auto brute_force = [&](const Eigen::Vector3d& p_W) {
    const Eigen::Vector3d q = R_CW * p_W + p_CW;
    double best2 = kInf;
    for (int v = 0; v < K.height_px; ++v) {
      const double b = (v - K.cy_px) / K.fy_px;
      for (int u = 0; u < K.width_px; ++u) {
        const double d = f.depth_m[static_cast<std::size_t>(v) * K.width_px + u];
        if (!(d > 0.0)) continue;
        const double a = (u - K.cx_px) / K.fx_px;
        const double dx = a * d - q.x(), dy = b * d - q.y(), dz = d - q.z();
        best2 = std::min(best2, dx * dx + dy * dy + dz * dz);
      }
    }
    return std::sqrt(best2);
  };
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int> pu(0, K.width_px - 1), pv(0, K.height_px - 1);
  std::uniform_real_distribution<double> along(0.3, 0.97), jitter(-0.05, 0.05);
  const auto nearest_of = [&](const Eigen::Vector3d& p) {
    return history.Query(p, [](int, const Eigen::Vector3d&) { return kInf; });
  };
  int compared = 0, beside_the_wall = 0;
  while (compared < 400) {
    const int u = pu(rng), v = pv(rng);
    const double d = f.depth_m[static_cast<std::size_t>(v) * K.width_px + u];
    if (!(d > 0.0)) continue;
    // A point on the pixel's ray in front of its return, moved a little.
    const Eigen::Vector3d ray((u - K.cx_px) / K.fx_px, (v - K.cy_px) / K.fy_px, 1.0);
    const Eigen::Vector3d p =
        f.X_WC * (along(rng) * d * ray) + Eigen::Vector3d(jitter(rng), jitter(rng), jitter(rng));
    const QueryResult got = nearest_of(p);
    if (got.frame_index != 0) continue;  // not seen free (behind the jitter's surface)
    const double want = brute_force(p);
    ASSERT_EQ(got.nearest_distance_m, want) << p.transpose();
    ++compared;
    if (p.y() > 0.3 && want < 0.6) ++beside_the_wall;
    // Within the held view, the ball reaching just past the nearest return is not free, and
    // the one just short of it is not an obstacle.
    EXPECT_NE(history.IsFree(p, want * (1.0 + 1e-7)), QueryStatus::kFree) << p.transpose();
    EXPECT_NE(history.IsFree(p, want * (1.0 - 1e-7)), QueryStatus::kNearObstacle) << p.transpose();
  }
  EXPECT_GE(beside_the_wall, 40);
}

// With kUnknown a camera sees nothing nearer than min_range_m, so a frame must not answer for
// a ball that reaches into that blind band: a sphere 1 m ahead of a camera whose minimum range
// is 1.25 m leaves no return in that camera, and only an older frame that saw it from 6 m may
// answer (the collisions of issue #18: the newest frame vouched for a ball it could not see).
// The ball about p, 1.6 m ahead, is inside the newest frame's view; the sphere is 0.98–1.22 m
// from it.
TEST(DepthHistory, UnknownNeverVouchesForItsBlindBand) {
  AnalyticScene scene;
  scene.spheres.push_back({Eigen::Vector3d(1.1, 0.3, 0.0), 0.12});
  scene.boxes.push_back({Eigen::Vector3d(8.0, -30.0, -30.0), Eigen::Vector3d(9.0, 30.0, 30.0)});
  CameraIntrinsics K;
  K.min_range_m = 1.25;
  const DepthFrame far = scene.Render(K, CameraPose(Eigen::Vector3d(-5, 0, 0), 0, 0), kNsPerSecond);
  const DepthFrame near =
      scene.Render(K, CameraPose(Eigen::Vector3d::Zero(), 0, 0), kNsPerSecond + 33'000'000);
  ASSERT_GT(far.CountValid(), 0);
  const Eigen::Vector3d p(1.6, 0.0, 0.0);  // 0.46 m from the sphere
  for (const NoReturnPolicy policy : {NoReturnPolicy::kUnknown, NoReturnPolicy::kFreePastBlindBand,
                                      NoReturnPolicy::kFreeToRange}) {
    SCOPED_TRACE(static_cast<int>(policy));
    DepthHistoryOptions o;
    o.answer_rule = AnswerRule::kHeldView;
    o.no_return_policy = policy;
    DepthHistory h(o);
    h.Insert(far);
    h.Insert(near);
    ASSERT_EQ(h.Visibility(p, 0), QueryStatus::kFree);  // the newest frame sees the wall past p
    const QueryResult q = h.Query(p, 0.6);
    if (policy != NoReturnPolicy::kFreeToRange) {
      EXPECT_EQ(q.status, QueryStatus::kNearObstacle);
      EXPECT_EQ(q.frame_index, 1);  // the frame 6 m back
      // The nearest return of the sphere's side facing that frame: within r, no nearer than
      // the sphere itself.
      EXPECT_LT(q.nearest_distance_m, 0.6);
      EXPECT_GE(q.nearest_distance_m, std::hypot(0.5, 0.3) - 0.12 - 1e-3);
      EXPECT_EQ(h.IsFree(p, 0.6), QueryStatus::kNearObstacle);
    } else {
      // The paper's policy: the sphere's pixels have no return, so they are free to the range
      // and the newest frame answers without the sphere. This is why a D455 needs kUnknown or
      // kFreePastBlindBand.
      EXPECT_EQ(q.status, QueryStatus::kFree);
      EXPECT_EQ(q.frame_index, 0);
    }
  }
}

// With kUnknown (and kFreePastBlindBand) the take-off camera's blind band is assumed clear
// (nothing could ever see it), and only the take-off camera's: the same point in front of a
// camera that arrived there is not verified by that camera alone.
TEST(DepthHistory, UnknownTakeOffZoneIsTheFirstCamerasOnly) {
  AnalyticScene scene;
  scene.boxes.push_back({Eigen::Vector3d(8.0, -30.0, -30.0), Eigen::Vector3d(9.0, 30.0, 30.0)});
  CameraIntrinsics K;
  K.min_range_m = 1.25;
  for (const NoReturnPolicy policy :
       {NoReturnPolicy::kUnknown, NoReturnPolicy::kFreePastBlindBand}) {
    SCOPED_TRACE(static_cast<int>(policy));
    DepthHistoryOptions o;
    o.answer_rule = AnswerRule::kHeldView;
    o.no_return_policy = policy;
    const Eigen::Vector3d p(1.5, 0.0, 0.0);  // beyond the 1.22 m near field, inside 1.25 + 0.6
    const DepthFrame here =
        scene.Render(K, CameraPose(Eigen::Vector3d::Zero(), 0, 0), 2 * kNsPerSecond);
    DepthHistory takeoff(o);
    takeoff.Insert(here);
    EXPECT_EQ(takeoff.IsFree(p, 0.6), QueryStatus::kFree);
    // The first frame far away (looking the other way): the same frame no longer answers for p.
    DepthHistory arrived(o);
    arrived.Insert(
        scene.Render(K, CameraPose(Eigen::Vector3d(-20, 0, 0), 3.14159, 0), kNsPerSecond));
    arrived.Insert(here);
    EXPECT_NE(arrived.IsFree(p, 0.6), QueryStatus::kFree);
    // After Clear the next frame is the take-off camera again.
    arrived.Clear();
    arrived.Insert(here);
    EXPECT_EQ(arrived.IsFree(p, 0.6), QueryStatus::kFree);
  }
}

// A pixel without a return whose surface lies beyond the range (DepthFrame::beyond_range) is
// free to the range under either policy; without the flag kUnknown does not see through it.
TEST(DepthHistory, BeyondRangeReturnsAreFreeToTheRange) {
  AnalyticScene scene;
  scene.boxes.push_back({Eigen::Vector3d(13.0, -60.0, -60.0), Eigen::Vector3d(14.0, 60.0, 60.0)});
  const CameraIntrinsics K;
  DepthFrame f = scene.Render(K, CameraPose(Eigen::Vector3d::Zero(), 0, 0), kNsPerSecond);
  ASSERT_EQ(f.CountValid(), 0);  // the wall is 13 m away, beyond the 10 m range
  ASSERT_EQ(f.beyond_range.size(), f.depth_m.size());
  const Eigen::Vector3d p(5.0, 0.5, 0.2);
  DepthHistoryOptions o;
  o.answer_rule = AnswerRule::kHeldView;
  o.no_return_policy = NoReturnPolicy::kUnknown;
  DepthHistory h(o);
  h.Insert(f);
  EXPECT_EQ(h.IsFree(p, 0.6), QueryStatus::kFree);
  f.beyond_range.clear();
  DepthHistory plain(o);
  plain.Insert(f);
  EXPECT_EQ(plain.IsFree(p, 0.6), QueryStatus::kOccluded);
  // kFreePastBlindBand: past the blind band a pixel without a return is free to the range,
  // flagged or not, as under kFreeToRange.
  o.no_return_policy = NoReturnPolicy::kFreePastBlindBand;
  DepthHistory past(o);
  past.Insert(f);
  EXPECT_EQ(past.IsFree(p, 0.6), QueryStatus::kFree);
}

// beyond_range_fill_px: the horizon of an open hall. A camera 1.6 m above a floor that returns
// within the range up to 10 m and beyond it up to 20 m (a D455's far returns; nothing past
// 20 m) sees no return at its own height: under kUnknown a point there is not seen free.
// The floor's far returns are 17 px below the horizon at fy = 212.5 and its returns within
// range 34 px, so a fill of 24 px frees the horizon, 16 px does not reach it, 40 px reaches
// the returns within range and leaves it unknown; so does a return within range beside it
// and a frame without any flag (an all-zero frame: nothing says the hole is far).
TEST(DepthHistory, TheHorizonPastAFarFloorIsFreedOnlyNextToFarReturns) {
  const CameraIntrinsics K;
  const Eigen::Isometry3d X_WC = CameraPose(Eigen::Vector3d(0, 0, 1.6), 0, 0);
  std::vector<float> depth(static_cast<std::size_t>(K.width_px) * K.height_px, 0.0f);
  std::vector<std::uint8_t> far(depth.size(), 0);
  for (int v = 0; v < K.height_px; ++v) {
    if (v <= K.cy_px) continue;
    const double z = 1.6 * K.fy_px / (v - K.cy_px);  // where the floor meets the pixel's ray
    for (int u = 0; u < K.width_px; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * K.width_px + u;
      if (z <= K.max_range_m)
        depth[i] = static_cast<float>(z);
      else if (z <= 20.0)
        far[i] = 1;
    }
  }
  DepthFrame hall;
  hall.intrinsics = K;
  hall.X_WC = X_WC;
  hall.stamp_ns = kNsPerSecond;
  hall.depth_m = depth;
  hall.beyond_range = far;
  hall.Validate();
  const Eigen::Vector3d horizon(5.0, 0.0, 1.6);  // at the camera's height, 5 m ahead
  const Eigen::Vector3d sky(5.0, 0.0, 1.6 + 5.0 * 30.0 / K.fy_px);  // 30 px above it
  const auto status = [](const DepthFrame& f, int fill, const Eigen::Vector3d& p) {
    DepthHistoryOptions o;
    o.answer_rule = AnswerRule::kHeldView;
    o.no_return_policy = NoReturnPolicy::kUnknown;
    o.beyond_range_fill_px = fill;
    DepthHistory h(o);
    h.Insert(f);
    return h.IsFree(p, 0.6);
  };
  EXPECT_EQ(status(hall, 0, horizon), QueryStatus::kOccluded);
  EXPECT_EQ(status(hall, 16, horizon), QueryStatus::kOccluded);
  EXPECT_EQ(status(hall, 24, horizon), QueryStatus::kFree);
  EXPECT_EQ(status(hall, 40, horizon), QueryStatus::kOccluded);
  EXPECT_EQ(status(hall, 24, sky), QueryStatus::kOccluded);  // 47 px from the far returns
  // A return within range 10 px above the horizon pixel, 2 m beyond the point: unknown again.
  DepthFrame beside = hall;
  const int u0 = static_cast<int>(K.cx_px), v0 = static_cast<int>(K.cy_px);
  beside.depth_m[static_cast<std::size_t>(v0 - 10) * K.width_px + u0] = 7.0f;
  EXPECT_EQ(status(beside, 24, horizon), QueryStatus::kOccluded);
  DepthFrame blank = hall;
  std::fill(blank.depth_m.begin(), blank.depth_m.end(), 0.0f);
  blank.beyond_range.clear();
  EXPECT_EQ(status(blank, 24, horizon), QueryStatus::kOccluded);
  // Under kFreeToRange the fill changes nothing: no return is free already.
  DepthHistoryOptions o;
  o.answer_rule = AnswerRule::kHeldView;
  o.beyond_range_fill_px = 24;
  DepthHistory paper(o);
  paper.Insert(blank);
  EXPECT_EQ(paper.IsFree(horizon, 0.6), QueryStatus::kFree);
}

TEST(DepthHistory, EmptyHistoryIsNoData) {
  DepthHistory h;
  const Eigen::Vector3d p(1, 2, 3);
  const QueryResult q = h.Query(p, 0.5);
  EXPECT_EQ(q.status, QueryStatus::kNoData);
  EXPECT_EQ(q.frame_index, -1);
  EXPECT_EQ(h.IsFree(p, 0.5), QueryStatus::kNoData);
  const std::vector<Eigen::Vector3d> pts{p, p};
  const BatchResult b = h.IsFreeBatch(pts, 0.5);
  EXPECT_EQ(b.first_failure, 0);
  EXPECT_EQ(b.status, QueryStatus::kNoData);
  EXPECT_EQ(b.samples_checked, 1);
  const BatchResult e = h.IsFreeBatch({}, 0.5);
  EXPECT_EQ(e.first_failure, -1);
  EXPECT_EQ(e.status, QueryStatus::kFree);
  EXPECT_THROW(h.stamp_ns(0), InputError);
  EXPECT_THROW(h.Visibility(p, 0), InputError);
  EXPECT_EQ(h.query_count(), 3);
}

DepthFrame FlatFrame(const CameraIntrinsics& K, float depth, TimeNs t,
                     const Eigen::Isometry3d& X_WC = Eigen::Isometry3d::Identity()) {
  return DepthFrame::FromMetres(
      std::vector<float>(static_cast<std::size_t>(K.width_px) * K.height_px, depth), K, X_WC, t);
}

TEST(DepthHistory, FrameWithOneValidPoint) {
  const CameraIntrinsics K = SmallCamera(40, 24);
  std::vector<float> depth(40 * 24, 0.0f);
  depth[7 * 40 + 31] = 3.0f;
  const Eigen::Isometry3d X_WC = CameraPose(Eigen::Vector3d(1, 2, 3), 0.3, 0.1);
  DepthHistory h;
  h.Insert(DepthFrame::FromMetres(depth, K, X_WC, 10));
  const Eigen::Vector3d q_W = X_WC * K.BackProject(31, 7, 3.0);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> off(-1.0, 1.0);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d p = X_WC * Eigen::Vector3d(off(rng) * 2, off(rng) * 2, 2.0 + off(rng));
    const QueryResult q = h.Query(p, 0.0);
    if (q.frame_index != 0) continue;  // occluded by the point itself or outside: no answer
    const double d = (p - q_W).norm();
    EXPECT_NEAR(q.nearest_distance_m, d, kTolM);
    EXPECT_EQ(h.IsFree(p, d + 1e-6), QueryStatus::kNearObstacle);
    EXPECT_EQ(h.IsFree(p, d - 1e-6), QueryStatus::kFree);
  }
  // Every other pixel has no return: free to range by default, occluded when unknown.
  const Eigen::Vector3d p_far = X_WC * Eigen::Vector3d(0, 0, 9.0);
  EXPECT_EQ(h.IsFree(p_far, 0.5), QueryStatus::kFree);
  DepthHistoryOptions o;
  o.no_return_policy = NoReturnPolicy::kUnknown;
  DepthHistory u(o);
  u.Insert(DepthFrame::FromMetres(depth, K, X_WC, 10));
  EXPECT_EQ(u.IsFree(p_far, 0.5), QueryStatus::kOccluded);
  // A frame without any return: nearest distance is +inf, never NaN.
  DepthHistory none;
  none.Insert(FlatFrame(K, 0.0f, 1, X_WC));
  const QueryResult qn = none.Query(p_far, 0.5);
  EXPECT_EQ(qn.status, QueryStatus::kFree);
  EXPECT_TRUE(std::isinf(qn.nearest_distance_m));
}

TEST(DepthHistory, TimestampsAcrossASecondBoundary) {
  const CameraIntrinsics K = SmallCamera(8, 6);
  DepthHistory h;
  h.Insert(FlatFrame(K, 5.0f, 999'999'999));
  h.Insert(FlatFrame(K, 5.0f, 1'000'000'001));
  ASSERT_EQ(h.size(), 2);
  EXPECT_EQ(h.stamp_ns(0), 1'000'000'001);
  EXPECT_EQ(h.stamp_ns(1), 999'999'999);
  // 1.999999998 s: the oldest is 0.999999999 s old, inside the window.
  h.Insert(FlatFrame(K, 5.0f, 1'999'999'998));
  EXPECT_EQ(h.size(), 3);
  // 1.999999999 s: the oldest is exactly 1 s old, at the window edge: dropped.
  h.Insert(FlatFrame(K, 5.0f, 1'999'999'999));
  ASSERT_EQ(h.size(), 3);
  EXPECT_EQ(h.stamp_ns(2), 1'000'000'001);
  // Going backwards across the boundary throws and leaves the history as it was.
  EXPECT_THROW(h.Insert(FlatFrame(K, 5.0f, 1'000'000'000)), InputError);
  EXPECT_EQ(h.size(), 3);
  // An equal stamp is accepted.
  h.Insert(FlatFrame(K, 5.0f, 1'999'999'999));
  EXPECT_EQ(h.size(), 4);
}

TEST(DepthHistory, WindowEdgeAndFrameCap) {
  const CameraIntrinsics K = SmallCamera(8, 6);
  DepthHistoryOptions o;
  o.history_s = 0.5;
  o.max_frames = 1000;
  DepthHistory h(o);
  h.Insert(FlatFrame(K, 5.0f, 0));
  h.Insert(FlatFrame(K, 5.0f, 500'000'000 - 1));
  EXPECT_EQ(h.size(), 2);
  h.Insert(FlatFrame(K, 5.0f, 500'000'000));  // frame 0 is exactly 0.5 s old
  EXPECT_EQ(h.size(), 2);
  EXPECT_EQ(h.stamp_ns(1), 500'000'000 - 1);
  h.Insert(FlatFrame(K, 5.0f, 10 * kNsPerSecond));  // a gap empties the rest
  EXPECT_EQ(h.size(), 1);

  // 30 Hz for 2 s with the defaults: 30 frames, the oldest 29/30 s old.
  DepthHistory d;
  for (int i = 0; i <= 60; ++i) d.Insert(FlatFrame(K, 5.0f, i * kNsPerSecond / 30));
  EXPECT_EQ(d.size(), 30);
  EXPECT_EQ(d.stamp_ns(29), 31 * kNsPerSecond / 30);
  o.max_frames = 3;
  DepthHistory c(o);
  for (int i = 0; i < 10; ++i) c.Insert(FlatFrame(K, 5.0f, i));
  EXPECT_EQ(c.size(), 3);
  EXPECT_EQ(c.stamp_ns(2), 7);
  c.Clear();
  EXPECT_TRUE(c.empty());
  EXPECT_EQ(c.IsFree(Eigen::Vector3d(0, 0, 1), 0.1), QueryStatus::kNoData);
}

TEST(DepthHistory, RejectsMalformedFrames) {
  const CameraIntrinsics K = SmallCamera(8, 6);
  DepthHistory h;
  h.Insert(FlatFrame(K, 5.0f, 100));
  DepthFrame bad = FlatFrame(K, 5.0f, 200);
  bad.depth_m.pop_back();
  EXPECT_THROW(h.Insert(bad), InputError);
  DepthFrame nan_pose = FlatFrame(K, 5.0f, 200);
  nan_pose.X_WC.translation().y() = std::nan("");
  EXPECT_THROW(h.Insert(nan_pose), InputError);
  DepthFrame nan_depth = FlatFrame(K, 5.0f, 200);
  nan_depth.depth_m[3] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(h.Insert(nan_depth), InputError);
  DepthFrame bad_k = FlatFrame(K, 5.0f, 200);
  bad_k.intrinsics.fy_px = -1.0;
  EXPECT_THROW(h.Insert(bad_k), InputError);
  try {
    h.Insert(FlatFrame(K, 5.0f, 50));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("older than the newest"));
  }
  EXPECT_EQ(h.size(), 1);
  EXPECT_THROW(h.Query(Eigen::Vector3d(0, std::nan(""), 1)), InputError);
  EXPECT_THROW(h.IsFree(Eigen::Vector3d(0, 0, 1), -0.1), InputError);
  EXPECT_THROW(h.IsFree(Eigen::Vector3d(0, 0, 1), kInf), InputError);
}

TEST(DepthHistory, SelfNeighbourhoodRule) {
  const CameraIntrinsics K = SmallCamera(16, 10);
  const Eigen::Isometry3d X_WC = CameraPose(Eigen::Vector3d(0, 0, 1), 0.0, 0.0);
  DepthHistory h;  // self_radius_m = 0.3
  h.Insert(FlatFrame(K, 4.0f, 0, X_WC));
  const Eigen::Vector3d under(0.05, 0, 0.8);  // 0.2 m below the camera: outside the view
  EXPECT_EQ(h.Query(under).frame_index, 0);
  EXPECT_EQ(h.IsFree(under, 0.5), QueryStatus::kFree);
  const Eigen::Vector3d behind(-0.35, 0, 1);  // beyond the self radius
  EXPECT_EQ(h.IsFree(behind, 0.5), QueryStatus::kBehind);
  DepthHistoryOptions o;
  o.self_radius_m = 0.0;
  DepthHistory strict(o);
  strict.Insert(FlatFrame(K, 4.0f, 0, X_WC));
  EXPECT_EQ(strict.IsFree(under, 0.5), QueryStatus::kOutsideView);
}

// An odometry jump re-registers the frames taken before it: their poses (and so their answers
// and distances) move by the offset, the later frames' stay, and the memo of the old answers
// is forgotten.
TEST(DepthHistory, ReregisterMovesTheFramesTakenBeforeAJump) {
  const CameraIntrinsics K = SmallCamera(40, 24);
  const Eigen::Isometry3d X_WC = CameraPose(Eigen::Vector3d(0, 0, 1), 0.0, 0.0);
  DepthHistory h;
  h.Insert(FlatFrame(K, 5.0f, 1'000'000, X_WC));  // a wall at x = 5 m
  const Eigen::Vector3d p(4.8, 0, 1), beyond(5.3, 0, 1);
  EXPECT_EQ(h.IsFree(p, 0.5), QueryStatus::kNearObstacle);
  EXPECT_NEAR(h.Query(p).nearest_distance_m, 0.2, 0.01);
  EXPECT_EQ(h.Visibility(beyond, 0), QueryStatus::kOccluded);

  // The estimate jumps 0.5 m along x while the camera stays: the next frame is registered
  // 0.5 m further on and sees the same wall 5 m ahead.
  const Eigen::Vector3d jump(0.5, 0.0, 0.0);
  const Eigen::Isometry3d X_WC_after = Eigen::Translation3d(jump) * X_WC;
  h.Insert(FlatFrame(K, 5.0f, 2'000'000, X_WC_after));
  h.Reregister(jump, 1'000'000);
  ASSERT_EQ(h.size(), 2);
  EXPECT_LT((h.X_WC(1).translation() - X_WC_after.translation()).norm(), 1e-12);
  EXPECT_LT((h.X_WC(0).translation() - X_WC_after.translation()).norm(), 1e-12);
  EXPECT_TRUE(h.X_WC(1).linear().isApprox(X_WC.linear(), 1e-12));
  // Both frames now put the wall at x = 5.5 m, and the old answer is not reused.
  EXPECT_EQ(h.IsFree(p, 0.5), QueryStatus::kFree);
  for (int i : {0, 1}) EXPECT_EQ(h.Visibility(beyond, i), QueryStatus::kFree) << i;
  EXPECT_NEAR(h.Query(p).nearest_distance_m, 0.7, 0.01);
  EXPECT_TRUE(h.X_CiCj(0, 1).isApprox(Eigen::Isometry3d::Identity(), 1e-12));
  // Through a time before every frame: nothing moves.
  h.Reregister(Eigen::Vector3d(0, 0, 3.0), 999'999);
  for (int i : {0, 1}) {
    EXPECT_LT((h.X_WC(i).translation() - X_WC_after.translation()).norm(), 1e-12) << i;
  }
  EXPECT_THROW(h.Reregister(Eigen::Vector3d(0, NAN, 0), 2'000'000), InputError);
}

TEST(DepthHistory, OcclusionMarginAndRelativeTransforms) {
  const CameraIntrinsics K = SmallCamera(16, 10);
  const Eigen::Isometry3d X_WC0 = CameraPose(Eigen::Vector3d(0, 0, 1), 0.0, 0.0);
  const Eigen::Isometry3d X_WC1 = CameraPose(Eigen::Vector3d(0.5, 0.1, 1), 0.2, 0.0);
  DepthHistory h;  // margin 0.1 m
  h.Insert(FlatFrame(K, 4.0f, 0, X_WC0));
  h.Insert(FlatFrame(K, 4.0f, 1, X_WC1));
  EXPECT_TRUE(h.X_CiCj(0, 1).isApprox(X_WC1.inverse() * X_WC0, 1e-12));
  EXPECT_TRUE((h.X_CiCj(0, 1) * h.X_CiCj(1, 0)).isApprox(Eigen::Isometry3d::Identity(), 1e-12));
  const Eigen::Vector3d in_margin = X_WC1 * Eigen::Vector3d(0, 0, 3.95);
  const Eigen::Vector3d clear = X_WC1 * Eigen::Vector3d(0, 0, 3.85);
  EXPECT_EQ(h.Visibility(in_margin, 0), QueryStatus::kOccluded);
  EXPECT_EQ(h.Visibility(clear, 0), QueryStatus::kFree);
}

TEST(DepthHistory, BatchStopsAtFirstFailureAndCounts) {
  std::mt19937_64 rng(42);
  const AnalyticScene scene = RandomScene(rng);
  const std::vector<DepthFrame> frames = RandomFrames(scene, SmallCamera(48, 28), 6, rng);
  DepthHistory h;
  for (const DepthFrame& f : frames) h.Insert(f);
  int failures = 0;
  for (int trial = 0; trial < 200; ++trial) {
    // A straight segment from near the camera forward.
    const Eigen::Vector3d a = h.X_WC(0) * Eigen::Vector3d(0, 0, 0.1);
    std::uniform_real_distribution<double> unit(-1.0, 1.0);
    const Eigen::Vector3d b =
        h.X_WC(0) * Eigen::Vector3d(4 * unit(rng), 2 * unit(rng), 6 + 3 * unit(rng));
    std::vector<Eigen::Vector3d> samples;
    for (int k = 0; k < 30; ++k) samples.push_back(a + (b - a) * (k / 29.0));
    const double r = 0.3;
    h.ResetQueryCount();
    const BatchResult got = h.IsFreeBatch(samples, r);
    EXPECT_EQ(h.query_count(), got.samples_checked);
    int want = -1;
    QueryStatus want_status = QueryStatus::kFree;
    for (int k = 0; k < 30; ++k) {
      const QueryStatus s = h.IsFree(samples[k], r);
      if (s != QueryStatus::kFree) {
        want = k;
        want_status = s;
        break;
      }
    }
    EXPECT_EQ(got.first_failure, want);
    EXPECT_EQ(got.status, want_status);
    EXPECT_EQ(got.samples_checked, want < 0 ? 30 : want + 1);
    failures += want >= 0 ? 1 : 0;
  }
  EXPECT_GT(failures, 20);
  EXPECT_LT(failures, 190);
}

// held_view_sees_inside: a 0.2 m sphere 2 m ahead hides a 0.3 m one 6 m ahead whole; a point
// 0.7 m beside the far sphere's centre is seen free past the near one's edge, its 0.6 m ball is
// held, and the far sphere's surface is 0.4 m from it. The held view answers from the frame's
// returns, among which the hidden sphere is not: free. Seeing inside the ball, the frame does
// not answer (a return nearer than the ball hides part of it); a frame from the side, which
// sees the far sphere, answers, and finds it. A ball beside nothing is answered as before.
TEST(DepthHistory, HeldViewSeesInsideTheBallOnlyWhenAsked) {
  test::AnalyticScene scene;
  scene.spheres.push_back({Eigen::Vector3d(2.0, 0.0, 1.5), 0.2});
  scene.spheres.push_back({Eigen::Vector3d(6.0, 0.0, 1.5), 0.3});
  const CameraIntrinsics K;
  const DepthFrame ahead = scene.Render(K, test::CameraPose({0, 0, 1.5}, 0.0, 0.0), 0);
  const Eigen::Vector3d p(6.0, 0.7, 1.5);
  const Eigen::Vector3d clear(6.0, -2.0, 1.5);
  const double r_coll = 0.6;
  for (const bool sees_inside : {false, true}) {
    SCOPED_TRACE(sees_inside ? "sees inside" : "held view");
    DepthHistoryOptions o;
    o.answer_rule = AnswerRule::kHeldView;
    o.held_view_sees_inside = sees_inside;
    DepthHistory h(o);
    h.Insert(ahead);
    ASSERT_EQ(h.Visibility(p, 0), QueryStatus::kFree);
    ASSERT_EQ(h.Visibility(Eigen::Vector3d(5.7, 0.0, 1.5), 0), QueryStatus::kOccluded);
    EXPECT_EQ(h.IsFree(p, r_coll), sees_inside ? QueryStatus::kOutsideView : QueryStatus::kFree);
    EXPECT_EQ(h.IsFree(clear, r_coll), QueryStatus::kFree);
    // From beside the two, 6 m out: the far sphere in view, 0.4 m from p.
    h.Insert(scene.Render(K, test::CameraPose({6.0, 6.0, 1.5}, -M_PI / 2, 0.0), 100'000'000));
    h.Insert(scene.Render(K, test::CameraPose({0, 0, 1.5}, 0.0, 0.0), 200'000'000));
    EXPECT_EQ(h.IsFree(p, r_coll), sees_inside ? QueryStatus::kNearObstacle : QueryStatus::kFree);
    if (sees_inside) {
      EXPECT_NEAR(h.Query(p, r_coll).nearest_distance_m, 0.4, 0.03);
    }
  }
}

// NanoMap's rule answers from the newest frame that sees a point free, even when the obstacle
// within r_coll lies just beside that frame's view. The held-view rule makes an older frame that
// holds the whole r_coll-ball answer instead (DESIGN §5: do better than the original).
TEST(DepthHistory, HeldViewCatchesAnObstacleBesideTheNewestView) {
  test::AnalyticScene scene;
  scene.spheres.push_back({Eigen::Vector3d(4.0, -1.3, 1.5), 0.2});
  const CameraIntrinsics K;
  const DepthFrame older = scene.Render(K, test::CameraPose({0, 0, 1.5}, 0.0, 0.0), 0);
  const DepthFrame newest = scene.Render(K, test::CameraPose({3, 0, 1.5}, 0.0, 0.0), 100'000'000);
  ASSERT_EQ(newest.CountValid(), 0) << "the sphere must be outside the newest view";
  ASSERT_GT(older.CountValid(), 0);
  const Eigen::Vector3d p(4.0, -0.6, 1.5);  // 0.5 m from the sphere's surface
  const double r_coll = 0.6;
  for (AnswerRule rule : {AnswerRule::kNanoMap, AnswerRule::kHeldView}) {
    DepthHistoryOptions o;
    o.answer_rule = rule;
    DepthHistory h(o);
    h.Insert(older);
    h.Insert(newest);
    const QueryResult q = h.Query(p, r_coll);
    if (rule == AnswerRule::kNanoMap) {
      EXPECT_EQ(q.frame_index, 0);
      EXPECT_EQ(h.IsFree(p, r_coll), QueryStatus::kFree);  // NanoMap misses it
    } else {
      EXPECT_EQ(q.frame_index, 1);
      EXPECT_NEAR(q.nearest_distance_m, 0.5, 0.03);
      EXPECT_EQ(h.IsFree(p, r_coll), QueryStatus::kNearObstacle);
      // The ball is the query's: a radius the newest frame holds there is answered by it.
      EXPECT_EQ(h.Query(p, 0.1).frame_index, 0);
      // And radius 0 is NanoMap's rule.
      EXPECT_EQ(h.Query(p).frame_index, 0);
    }
  }
  // Held view with only the newest frame: a point 2 m ahead and 0.7 m above the camera is in
  // its view, but its 0.6 m ball reaches above the ±29.5° vertical view, and it is beyond the
  // 1.22 m near field: not seen free. A frame from farther back holds it.
  DepthHistoryOptions o;
  o.answer_rule = AnswerRule::kHeldView;
  DepthHistory strict(o);
  strict.Insert(newest);
  const Eigen::Vector3d beside(5.0, 0.0, 2.2);
  ASSERT_EQ(strict.Visibility(beside, 0), QueryStatus::kFree);
  EXPECT_EQ(strict.Query(beside, r_coll).frame_index, -1);
  EXPECT_EQ(strict.IsFree(beside, r_coll), QueryStatus::kOutsideView);
  strict.Insert(scene.Render(K, test::CameraPose({0, 0, 1.5}, 0.0, 0.0), 200'000'000));
  EXPECT_EQ(strict.IsFree(beside, r_coll), QueryStatus::kFree);  // the farther view holds it
  EXPECT_EQ(strict.IsFree(p, r_coll), QueryStatus::kNearObstacle);
}

// newer_returns_count: a thin bar the older frame lost (rendered without it, as a matcher loses
// a branch at a distance) and the newer frame shows. Just behind the bar the newer frame sees p
// occluded and the older one answers: free by NanoMap's rule, near the bar with the option on.
// Away from the bar both say free.
TEST(DepthHistory, NewerReturnsCountWhereAnOlderFrameAnswers) {
  test::AnalyticScene far;
  far.boxes.push_back({Eigen::Vector3d(12, -20, 0), Eigen::Vector3d(13, 20, 5)});
  test::AnalyticScene near = far;
  near.boxes.push_back({Eigen::Vector3d(3.5, -2, 1.48), Eigen::Vector3d(3.54, 2, 1.52)});  // 4 cm
  const CameraIntrinsics K;
  const DepthFrame older = far.Render(K, test::CameraPose({0, 0, 1.5}, 0.0, 0.0), 0);
  const DepthFrame newer = near.Render(K, test::CameraPose({2, 0, 1.5}, 0.0, 0.0), 100'000'000);
  const Eigen::Vector3d behind(3.8, 0.0, 1.5), beside(6.0, 2.5, 1.5);
  const double r_coll = 0.6;
  for (const bool on : {false, true}) {
    DepthHistoryOptions o;
    o.answer_rule = AnswerRule::kHeldView;
    o.newer_returns_count = on;
    DepthHistory h(o);
    h.Insert(older);
    h.Insert(newer);
    ASSERT_EQ(h.Visibility(behind, 0), QueryStatus::kOccluded);
    const QueryResult q = h.Query(behind, r_coll);
    EXPECT_EQ(q.frame_index, 1) << on;  // the older frame answers either way
    EXPECT_EQ(h.IsFree(behind, r_coll), on ? QueryStatus::kNearObstacle : QueryStatus::kFree);
    EXPECT_EQ(q.status, on ? QueryStatus::kNearObstacle : QueryStatus::kFree);
    if (on) {
      EXPECT_NEAR(q.nearest_distance_m, 0.3, 0.02);  // the face the newer frame sees
    }
    EXPECT_EQ(h.IsFree(beside, r_coll), QueryStatus::kFree) << on;
  }
}

// The near field is r / sin θ, θ the narrowest half-angle of the answering frame's own
// frustum: a point no frame holds is answered within it and not beyond, for every radius and
// camera (424x240 at fx = 212.5: θ = 29.35°, 1.22 m at r = 0.6 m).
TEST(DepthHistory, TheNearFieldFollowsTheRadiusAndTheIntrinsics) {
  const test::AnalyticScene empty;  // no returns: every point in view is seen free
  DepthHistoryOptions o;
  o.answer_rule = AnswerRule::kHeldView;
  o.self_radius_m = 0.0;
  for (const CameraIntrinsics& K : {CameraIntrinsics{}, SmallCamera(64, 64)}) {
    const Eigen::Isometry3d X_WC = test::CameraPose({0, 0, 1.5}, 0.0, 0.0);
    const DepthFrame frame = empty.Render(K, X_WC, 0);
    const Eigen::Vector3d c = X_WC.translation();
    const Eigen::Vector3d axis = X_WC.linear().col(2), right = X_WC.linear().col(0);
    const double a1 = (K.width_px - 0.5 - K.cx_px) / K.fx_px;  // right side plane x = a1 z
    for (double r : {0.3, 0.45, 0.6, 0.8}) {
      SCOPED_TRACE(::testing::Message() << K.width_px << "x" << K.height_px << ", r " << r);
      DepthHistory h(o);
      h.Insert(frame);
      const double near = RefNearField(K, r);
      // On the axis just inside the near field the frame does not hold the ball: answered by
      // the near-field rule. Just beyond it the frame holds the ball itself.
      const Eigen::Vector3d in = c + 0.99 * near * axis, out = c + 1.01 * near * axis;
      EXPECT_FALSE(RefHolds(frame, DepthHistoryOptions{}, in, r));
      EXPECT_EQ(h.IsFree(in, r), QueryStatus::kFree);
      EXPECT_TRUE(RefHolds(frame, DepthHistoryOptions{}, out, r));
      EXPECT_EQ(h.IsFree(out, r), QueryStatus::kFree);
      // In view beyond the near field, half a radius from the right side plane: not held, and
      // so not seen free.
      const double z = 1.2 * near;
      const Eigen::Vector3d edge =
          c + z * axis + (a1 * z - 0.5 * r * std::sqrt(1 + a1 * a1)) * right;
      ASSERT_EQ(h.Visibility(edge, 0), QueryStatus::kFree);
      EXPECT_FALSE(RefHolds(frame, DepthHistoryOptions{}, edge, r));
      EXPECT_EQ(h.IsFree(edge, r), QueryStatus::kOutsideView);
    }
  }
  EXPECT_NEAR(RefNearField(CameraIntrinsics{}, 0.6), 1.224, 0.001);
  EXPECT_NEAR(RefNearField(CameraIntrinsics{}, 0.45), 0.918, 0.001);
}

// A vehicle that turned in place beside a wall: the frame that saw the wall (facing it) no
// longer holds a point just ahead of the camera, and the newest frame (facing away) answers by
// the near-field rule with no wall in its image. The held-view rule checks such a point
// against every kept frame's points; NanoMap's checks the answering frame's alone.
TEST(DepthHistory, TheNearFieldIsCheckedAgainstEveryKeptFrame) {
  test::AnalyticScene scene;
  scene.boxes.push_back({Eigen::Vector3d(-0.6, 0.5, 0.0), Eigen::Vector3d(0.3, 0.7, 3.0)});
  const CameraIntrinsics K;
  const Eigen::Vector3d c(0.0, 0.0, 1.5);
  const DepthFrame facing = scene.Render(K, test::CameraPose(c, M_PI / 2, 0.0), 0);
  const DepthFrame away = scene.Render(K, test::CameraPose(c, 0.0, 0.0), 100'000'000);
  ASSERT_GT(facing.CountValid(), 0);
  ASSERT_EQ(away.CountValid(), 0) << "the wall must be outside the newest view";
  const Eigen::Vector3d p(0.4, -0.05, 1.5);  // 0.56 m from the wall, 0.4 m ahead of the camera
  const double r_coll = 0.6;
  DepthHistoryOptions o;
  DepthHistory one(o);  // NanoMap's rule
  one.Insert(facing);
  one.Insert(away);
  EXPECT_EQ(one.Visibility(p, 1), QueryStatus::kBehind);  // behind the facing frame
  EXPECT_EQ(one.IsFree(p, r_coll), QueryStatus::kFree);   // answered by `away` alone
  EXPECT_EQ(one.Query(p, r_coll).frame_index, 0);
  o.answer_rule = AnswerRule::kHeldView;
  DepthHistory all(o);
  all.Insert(facing);
  all.Insert(away);
  EXPECT_EQ(all.IsFree(p, r_coll), QueryStatus::kNearObstacle);
  const QueryResult q = all.Query(p, r_coll);
  EXPECT_EQ(q.status, QueryStatus::kNearObstacle);
  EXPECT_NEAR(q.nearest_distance_m, std::hypot(0.1, 0.55), 0.02);
  // Beyond r_coll of the wall the point stays free, and a point the held-view rule holds is
  // still answered by its frame alone.
  EXPECT_EQ(all.IsFree(Eigen::Vector3d(0.4, -0.3, 1.5), r_coll), QueryStatus::kFree);
  const Eigen::Vector3d far(4.0, -0.2, 1.5);
  EXPECT_EQ(all.IsFree(far, r_coll), one.IsFree(far, r_coll));
}

// IsFree's memo outlives insertions: a ball known free of every frame, known before a frame
// that sees a wall inside it came, must not answer for that wall.
TEST(DepthHistory, TheMemoHoldsNoReturnOfAFrameInsertedAfterIt) {
  test::AnalyticScene scene;
  scene.boxes.push_back({Eigen::Vector3d(-0.6, 0.5, 0.0), Eigen::Vector3d(0.3, 0.7, 3.0)});
  const CameraIntrinsics K;
  const Eigen::Vector3d c(0.0, 0.0, 1.5);
  const DepthFrame away = scene.Render(K, test::CameraPose(c, 0.0, 0.0), 0);
  const DepthFrame facing = scene.Render(K, test::CameraPose(c, M_PI / 2, 0.0), 100'000'000);
  ASSERT_EQ(away.CountValid(), 0);
  ASSERT_GT(facing.CountValid(), 0);
  DepthHistoryOptions o;
  o.answer_rule = AnswerRule::kHeldView;
  DepthHistory history(o);
  history.Insert(away);
  const Eigen::Vector3d p(0.4, -0.05, 1.5);  // 0.56 m from the wall, in the near field
  const double r_coll = 0.6;
  ASSERT_EQ(history.IsFree(p, r_coll), QueryStatus::kFree);
  ASSERT_EQ(history.IsFree(p + Eigen::Vector3d(0.0, 0.0, 0.01), r_coll), QueryStatus::kFree);
  ASSERT_GE(history.memo_answers(), 1) << "the second query must come from the memo";
  history.Insert(facing);
  EXPECT_EQ(history.IsFree(p, r_coll), QueryStatus::kNearObstacle);
  EXPECT_EQ(history.IsFree(p + Eigen::Vector3d(0.0, 0.0, 0.01), r_coll),
            QueryStatus::kNearObstacle);
  // Where the wall is beyond r_coll, the shrunk ball still answers free.
  EXPECT_EQ(history.IsFree(Eigen::Vector3d(0.4, -0.3, 1.5), r_coll), QueryStatus::kFree);
}

// The memo kept across insertions and evictions (a window of 4 frames, 2 keyframes) gives the
// answers of a history that starts afresh with the same frames, query for query, among boxes
// and trunks, with the camera flying on and turning; the carried memo must answer queries a
// fresh one cannot.
TEST(DepthHistory, TheMemoAcrossInsertionsGivesTheFreshAnswers) {
  std::mt19937_64 rng(20261225);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  test::AnalyticScene scene;
  scene.ground_z_m = 0.0;
  for (int k = 0; k < 25; ++k) {
    scene.cylinders.push_back({3.0 + 5.0 * U(rng) + 3.0, 2.5 * U(rng), 0.15 + 0.1 * U(rng), 4.0});
  }
  for (int k = 0; k < 6; ++k) {
    const Eigen::Vector3d lo(2.0 + 4.0 * (U(rng) + 1.0), 2.0 * U(rng), 0.0);
    scene.boxes.push_back({lo, lo + Eigen::Vector3d(0.3, 0.3 + 0.5 * (U(rng) + 1.0), 2.5)});
  }
  DepthHistoryOptions o;
  o.answer_rule = AnswerRule::kHeldView;
  o.max_frames = 4;
  o.max_keyframes = 2;
  o.keyframe_spacing_m = 0.3;
  const CameraIntrinsics K = SmallCamera(96, 54);
  DepthHistory carried(o);
  std::vector<DepthFrame> frames;
  std::int64_t fresh_memo = 0;
  int compared = 0, obstacles = 0;
  for (int i = 0; i < 14; ++i) {
    const Eigen::Vector3d c(0.15 * i, 0.3 * std::sin(0.4 * i), 1.2);
    // Trunks appear near the path ahead (the world may change): the new frames see returns
    // where the frames before saw free space, inside the balls the memo holds.
    for (int k = 0; k < 2; ++k) {
      scene.cylinders.push_back(
          {c.x() + 0.5 + 0.6 * U(rng), c.y() + 0.8 * U(rng), 0.03 + 0.02 * U(rng), 4.0});
    }
    frames.push_back(
        scene.Render(K, test::CameraPose(c, 0.9 * std::sin(0.7 * i), 0.05), i * 33'333'333));
    carried.Insert(frames.back());
    DepthHistory fresh(o);
    for (const DepthFrame& f : frames) fresh.Insert(f);
    ASSERT_EQ(fresh.size(), carried.size());
    // Samples along arcs ahead of the camera, near field and beyond, as a round asks them,
    // and about the camera (the near field, answered by every kept frame).
    std::vector<Eigen::Vector3d> samples;
    for (int a = -3; a <= 3; ++a) {
      for (int k = 0; k < 16; ++k) {
        const double s = 0.15 * k, yaw = 0.12 * a * s;
        samples.push_back(c + Eigen::Vector3d(s * std::cos(yaw), s * std::sin(yaw), 0.0));
      }
    }
    for (int k = 0; k < 60; ++k) {
      samples.push_back(c + 0.9 * Eigen::Vector3d(U(rng), U(rng), 0.3 * U(rng)));
    }
    for (std::size_t k = 0; k < samples.size(); ++k) {
      const Eigen::Vector3d& q = samples[k];
      const double r = k % 3 == 0 ? 0.45 : 0.6;
      const QueryResult want = fresh.Query(q, r);
      const QueryStatus got = carried.IsFree(q, r);
      const QueryStatus fresh_fast = fresh.IsFree(q, r);
      SCOPED_TRACE(::testing::Message() << "frame " << i << " q " << q.transpose() << " r " << r);
      if (std::abs(want.nearest_distance_m - r) > 1e-9) {
        ASSERT_EQ(got, want.status);
        ASSERT_EQ(fresh_fast, want.status);
        ++compared;
        obstacles += got == QueryStatus::kNearObstacle ? 1 : 0;
      }
    }
    fresh_memo += fresh.memo_answers();
  }
  EXPECT_GE(compared, 2000);
  EXPECT_GE(obstacles, 100);  // the scene must put returns near the samples
  EXPECT_GT(carried.memo_answers(), fresh_memo);
}

// Beyond the near field the held-view rule is sound for the ball: whenever a query says kFree,
// some frame holds the whole r_coll-ball inside its view and range, and no obstacle point of
// that frame is within r_coll (checked against a brute-force frame-by-frame rule).
TEST(DepthHistory, HeldViewAnswersOnlyForBallsInsideAViewBeyondTheNearField) {
  test::AnalyticScene scene;
  std::mt19937_64 rng(20261214);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int k = 0; k < 12; ++k) {
    scene.spheres.push_back(
        {Eigen::Vector3d(3.0 + 4.0 * (U(rng) + 1.0), 3.0 * U(rng), 1.5 + 1.0 * U(rng)),
         0.3 + 0.2 * (U(rng) + 1.0)});
  }
  const CameraIntrinsics K;
  DepthHistoryOptions o;
  o.answer_rule = AnswerRule::kHeldView;
  DepthHistory h(o);
  std::vector<DepthFrame> frames;
  for (int i = 0; i < 6; ++i) {
    frames.push_back(scene.Render(
        K, test::CameraPose({0.5 * i, 0.3 * U(rng), 1.5}, 0.4 * U(rng), 0.0), i * 33'000'000));
    h.Insert(frames.back());
  }
  const double r_coll = 0.6;
  int free_count = 0;
  for (int q = 0; q < 2000; ++q) {
    const Eigen::Vector3d p(1.0 + 5.0 * (U(rng) + 1.0), 3.0 * U(rng), 1.5 + 1.2 * U(rng));
    const QueryResult r = h.Query(p, r_coll);
    if (r.status != QueryStatus::kFree) continue;
    const DepthFrame& f = frames[frames.size() - 1 - r.frame_index];
    const Eigen::Vector3d p_C = f.X_WC.inverse() * p;
    if (p_C.norm() <= RefNearField(K, r_coll)) continue;  // the near field: every frame counts
    ++free_count;
    ASSERT_GT(p_C.z(), 0.0);
    // The ball lies inside the view and range: points on its surface all project into the image.
    for (int k = 0; k < 64; ++k) {
      const double th = std::acos(1.0 - 2.0 * (k + 0.5) / 64.0), ph = 2.39996323 * k;
      const Eigen::Vector3d q =
          p_C + r_coll * Eigen::Vector3d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph),
                                         std::cos(th));
      ASSERT_GT(q.z(), 0.0);
      const double u = K.fx_px * q.x() / q.z() + K.cx_px, v = K.fy_px * q.y() / q.z() + K.cy_px;
      EXPECT_TRUE(u >= -0.5 && u < K.width_px - 0.5 && v >= -0.5 && v < K.height_px - 0.5);
      EXPECT_LE(q.z(), K.max_range_m + 1e-9);
    }
    // And no obstacle point of that frame within r_coll (brute force over its pixels). The
    // true scene can still be nearer: a surface hidden behind an occluder that covers part of
    // the ball is not seen (NanoMap's occlusion semantics, docs/forward_arc.md).
    double nearest = std::numeric_limits<double>::infinity();
    for (int v = 0; v < K.height_px; ++v) {
      for (int u = 0; u < K.width_px; ++u) {
        const float d = f.depth_m[static_cast<std::size_t>(v) * K.width_px + u];
        if (d <= 0.0f) continue;
        nearest = std::min(nearest, (K.BackProject(u, v, d) - p_C).norm());
      }
    }
    EXPECT_GE(nearest, r_coll);
  }
  EXPECT_GT(free_count, 100);
}

// Keyframes: frames leaving the window stay when their camera moved or turned enough since the
// newest keyframe, within max_keyframes and keyframe_max_age_s; the window is unchanged.
// The multi-view check (confirm_frames): a cluster of flying pixels beside a pillar's edge,
// floating between the pillar (3 m) and the wall behind it (8 m), which the frame before saw
// through, is no obstacle point; the frame still sees nothing free behind it.
TEST(DepthHistory, ConfirmRefutesFlyingPixelsTheFrameBeforeSawThrough) {
  AnalyticScene scene;
  scene.boxes.push_back({Eigen::Vector3d(3.0, -0.2, -3.0), Eigen::Vector3d(3.3, 0.2, 3.0)});
  scene.boxes.push_back({Eigen::Vector3d(8.0, -30.0, -30.0), Eigen::Vector3d(9.0, 30.0, 30.0)});
  const CameraIntrinsics K;
  const DepthFrame before =
      scene.Render(K, CameraPose(Eigen::Vector3d(-0.1, 0, 0), 0, 0), kNsPerSecond);
  DepthFrame now =
      scene.Render(K, CameraPose(Eigen::Vector3d::Zero(), 0, 0), kNsPerSecond + 33'333'333);
  // The pillar's right edge (x_C = right = -y_W) on the middle row: the first wall pixel.
  const int v = K.height_px / 2;
  int u = 0;
  while (u + 1 < K.width_px && !(now.Depth(u, v) < 4.0f && now.Depth(u + 1, v) > 7.0f)) ++u;
  ASSERT_LT(u + 1, K.width_px);
  ++u;
  for (int dv = -1; dv <= 1; ++dv) {
    for (int du = 0; du <= 1; ++du) {
      now.depth_m[static_cast<std::size_t>(v + dv) * K.width_px + u + du] = 5.0f;
    }
  }
  const Eigen::Vector3d in_front = now.X_WC * K.BackProject(u, v, 4.8);
  const Eigen::Vector3d behind = now.X_WC * K.BackProject(u, v, 6.0);
  for (const int frames : {0, 1, 2}) {
    SCOPED_TRACE(frames);
    DepthHistoryOptions o;
    o.answer_rule = AnswerRule::kHeldView;
    o.confirm_frames = frames;
    DepthHistory h(o);
    h.Insert(before);
    h.Insert(now);
    ASSERT_EQ(h.Visibility(in_front, 0), QueryStatus::kFree);
    EXPECT_EQ(h.Visibility(behind, 0), QueryStatus::kOccluded);  // refuted or not
    const QueryResult q = h.Query(in_front, 0.3);
    EXPECT_EQ(q.frame_index, 0);
    if (frames == 0) {
      EXPECT_EQ(q.status, QueryStatus::kNearObstacle);
      EXPECT_NEAR(q.nearest_distance_m, 0.2, 1e-3);
      EXPECT_EQ(h.refuted_returns(), 0);
    } else {
      EXPECT_EQ(q.status, QueryStatus::kFree);
      EXPECT_GT(q.nearest_distance_m, 1.0);  // the pillar and the wall are far
      EXPECT_EQ(h.IsFree(in_front, 0.3), QueryStatus::kFree);
      EXPECT_EQ(h.refuted_returns(), 6);   // the six flying pixels, and only them
      EXPECT_GT(h.compared_returns(), 6);  // the pillar's edges were compared and kept
    }
  }
}

// What the multi-view check keeps: a 4 cm bar 3 m ahead (3 px tall) that the frames before saw
// a pixel lower or higher (the estimate's jitter) is supported and stays an obstacle. A bar the
// frames before did not show (a branch coming into the matcher's reach) keeps its interior
// (only returns at a depth edge are compared); a bar one pixel tall is all edge and counts one
// frame later per refuting frame: the price of the check.
TEST(DepthHistory, ConfirmKeepsAThinBarTheFrameBeforeSawAndDelaysANewOne) {
  AnalyticScene wall;
  wall.boxes.push_back({Eigen::Vector3d(8.0, -30.0, -30.0), Eigen::Vector3d(9.0, 30.0, 30.0)});
  const auto with_bar = [&wall](double half_height_m) {
    AnalyticScene s = wall;
    s.boxes.push_back(
        {Eigen::Vector3d(3.0, -1.0, -half_height_m), Eigen::Vector3d(3.05, 1.0, half_height_m)});
    return s;
  };
  const AnalyticScene bar = with_bar(0.02);    // rows cy - 1 .. cy + 1 at 3 m
  const AnalyticScene slat = with_bar(0.007);  // row cy alone
  const CameraIntrinsics K;
  const auto pose = [](double x, double dz, double yaw) {
    return CameraPose(Eigen::Vector3d(x, 0.0, dz), yaw, 0.0);
  };
  const TimeNs t0 = kNsPerSecond, dt = 33'333'333;
  const Eigen::Vector3d near_bar(2.8, 0.0, 0.0);  // 0.2 m in front of the bar
  DepthHistoryOptions o;
  o.answer_rule = AnswerRule::kHeldView;
  o.confirm_frames = 2;
  {
    DepthHistory h(o);
    h.Insert(bar.Render(K, pose(-0.2, 0.014, 0.001), t0));
    h.Insert(bar.Render(K, pose(-0.1, -0.01, -0.001), t0 + dt));
    h.Insert(bar.Render(K, pose(0.0, 0.0, 0.0), t0 + 2 * dt));
    EXPECT_EQ(h.refuted_returns(), 0);
    EXPECT_EQ(h.IsFree(near_bar, 0.3), QueryStatus::kNearObstacle);
  }
  {
    DepthHistory h(o);
    h.Insert(wall.Render(K, pose(-0.1, 0.0, 0.0), t0));
    h.Insert(bar.Render(K, pose(0.0, 0.0, 0.0), t0 + dt));
    EXPECT_GT(h.refuted_returns(), 0);                               // its top and bottom rows
    EXPECT_EQ(h.IsFree(near_bar, 0.3), QueryStatus::kNearObstacle);  // its middle row
  }
  {
    DepthHistory h(o);
    h.Insert(wall.Render(K, pose(-0.3, 0.0, 0.0), t0));
    h.Insert(slat.Render(K, pose(-0.2, 0.0, 0.0), t0 + dt));  // refuted by the first
    EXPECT_GT(h.refuted_returns(), 0);
    EXPECT_EQ(h.IsFree(near_bar, 0.3), QueryStatus::kFree);
    const std::int64_t first = h.refuted_returns();
    h.Insert(slat.Render(K, pose(-0.1, 0.0, 0.0), t0 + 2 * dt));  // by the first, again
    EXPECT_GT(h.refuted_returns(), first);
    EXPECT_EQ(h.IsFree(near_bar, 0.3), QueryStatus::kFree);
    const std::int64_t second = h.refuted_returns();
    h.Insert(slat.Render(K, pose(0.0, 0.0, 0.0), t0 + 3 * dt));  // both before show it
    EXPECT_EQ(h.refuted_returns(), second);
    EXPECT_EQ(h.IsFree(near_bar, 0.3), QueryStatus::kNearObstacle);
  }
}

TEST(DepthHistory, KeyframesKeepFramesThatMovedOrTurned) {
  test::AnalyticScene scene;
  scene.spheres.push_back({Eigen::Vector3d(20.0, 0.0, 1.5), 1.0});
  const CameraIntrinsics K;
  DepthHistoryOptions o;
  o.max_keyframes = 4;
  o.keyframe_spacing_m = 1.0;
  o.keyframe_max_age_s = 5.0;
  DepthHistory h(o), plain;
  std::vector<Eigen::Vector3d> kept;
  for (int i = 0; i < 150; ++i) {  // 5 s at 30 Hz, 0.1 m per frame
    const TimeNs t = static_cast<TimeNs>(i) * 33'333'333;
    const DepthFrame f = scene.Render(K, test::CameraPose({0.1 * i, 0, 1.5}, 0.0, 0.0), t);
    h.Insert(f);
    plain.Insert(f);
    ASSERT_EQ(h.size() - h.keyframe_count(), plain.size());
    ASSERT_LE(h.keyframe_count(), 4);
    for (int k = 0; k < plain.size(); ++k) ASSERT_EQ(h.stamp_ns(k), plain.stamp_ns(k));
    for (int k = plain.size() + 1; k < h.size(); ++k) {
      // Keyframes: newest first, at least the spacing apart, younger than the maximum age.
      ASSERT_LT(h.stamp_ns(k), h.stamp_ns(k - 1));
      ASSERT_GE((h.X_WC(k).translation() - h.X_WC(k - 1).translation()).norm(), 1.0 - 1e-9);
      ASSERT_LT(t - h.stamp_ns(k), FromSeconds(5.0));
    }
  }
  EXPECT_EQ(h.keyframe_count(), 4);
  // A point seen only by a keyframe (behind the window's cameras) is answered by it.
  const Eigen::Vector3d p(10.0, 0.0, 1.5);  // the window's cameras are at x >= 11.9
  const QueryResult q = h.Query(p, 0.6);
  EXPECT_EQ(q.status, QueryStatus::kFree);
  EXPECT_GE(q.frame_index, plain.size());
  EXPECT_EQ(plain.Query(p, 0.6).status, QueryStatus::kBehind);
  // Turning in place: keyframes by angle.
  DepthHistoryOptions turn = o;
  turn.keyframe_angle_rad = 0.5;
  DepthHistory ht(turn);
  for (int i = 0; i < 120; ++i) {
    ht.Insert(scene.Render(K, test::CameraPose({0, 0, 1.5}, 0.05 * i, 0.0),
                           static_cast<TimeNs>(i) * 33'333'333));
  }
  EXPECT_GE(ht.keyframe_count(), 3);
  h.Clear();
  EXPECT_EQ(h.size(), 0);
  EXPECT_EQ(h.keyframe_count(), 0);
}

TEST(DepthHistoryOptions, DefaultsYamlAndValidation) {
  DepthHistoryOptions d;
  d.Validate();
  const DepthHistoryOptions f = LoadOptions<DepthHistoryOptions>(
      LoadYamlFile(ARCNAV_SOURCE_DIR "/config/depth_history.yaml"), "depth_history");
  EXPECT_EQ(f.history_s, d.history_s);
  EXPECT_EQ(f.max_frames, d.max_frames);
  EXPECT_EQ(f.no_return_policy, d.no_return_policy);
  EXPECT_EQ(f.occlusion_margin_m, d.occlusion_margin_m);
  EXPECT_EQ(f.self_radius_m, d.self_radius_m);
  const auto load = [](const std::string& text) {
    return LoadOptions<DepthHistoryOptions>(ParseYaml(text, "test"), "depth_history");
  };
  EXPECT_EQ(load("no_return_policy: unknown").no_return_policy, NoReturnPolicy::kUnknown);
  EXPECT_EQ(load("no_return_policy: free_past_blind_band").no_return_policy,
            NoReturnPolicy::kFreePastBlindBand);
  const DepthHistoryOptions round = load(CanonicalYaml(SaveOptions(load("history_s: 0.5"))));
  EXPECT_EQ(round.history_s, 0.5);
  for (const char* bad :
       {"history_s: 0", "history_s: -1", "max_frames: 0", "occlusion_margin_m: -0.1",
        "self_radius_m: .nan", "no_return_policy: maybe", "colour: red", "confirm_frames: -1",
        "confirm_frames: 11", "confirm_window_px: 9", "confirm_tolerance_m: -0.1",
        "confirm_tolerance_per_m2: .nan", "beyond_range_fill_px: -1",
        "beyond_range_fill_px: 101"}) {
    try {
      load(bad);
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      const std::string key = std::string(bad).substr(0, std::string(bad).find(':'));
      EXPECT_THAT(e.what(), HasSubstr(key)) << bad;
    }
  }
  DepthHistoryOptions bad;
  bad.max_frames = 0;
  EXPECT_THROW(DepthHistory{bad}, InputError);
}

}  // namespace
}  // namespace arcnav
