#include "arcnav/baselines/rappids_pyramid.h"

#include <cmath>
#include <cstdio>
#include <random>
#include <unordered_map>

#include <gtest/gtest.h>

#include "arcnav/baselines/test/rappids_test_scene.h"
#include "arcnav/common/check.h"

namespace arcnav {
namespace {

using test::CameraPose;
using test::RandomScene;
using test::Render;
using test::SmallCamera;

double U(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
}

const Eigen::Vector3d kStart_W(0.0, 0.0, 1.5);

// Back-projected depth points in W, hashed in cells of size r for "any point within r".
class CloudIndex {
 public:
  CloudIndex(const DepthFrame& f, double r) : r_(r) {
    const CameraIntrinsics& k = f.intrinsics;
    for (int v = 0; v < k.height_px; ++v) {
      for (int u = 0; u < k.width_px; ++u) {
        const double d = f.Depth(u, v);
        if (d <= 0.0) continue;
        const Eigen::Vector3d p_C(d * (u - k.cx_px) / k.fx_px, d * (v - k.cy_px) / k.fy_px, d);
        const Eigen::Vector3d p_W = f.X_WC * p_C;
        cells_[Key(p_W)].push_back(p_W);
      }
    }
  }
  double Clearance(const Eigen::Vector3d& p) const {
    double best = 1e300;
    const Eigen::Vector3i c = Cell(p);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          auto it = cells_.find(Hash(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == cells_.end()) continue;
          for (const Eigen::Vector3d& q : it->second) best = std::min(best, (q - p).norm());
        }
    return best;  // exact whenever < r_
  }

 private:
  Eigen::Vector3i Cell(const Eigen::Vector3d& p) const {
    return (p / r_).array().floor().cast<int>();
  }
  static long long Hash(const Eigen::Vector3i& c) {
    return (static_cast<long long>(c.x()) * 73856093LL) ^
           (static_cast<long long>(c.y()) * 19349663LL) ^
           (static_cast<long long>(c.z()) * 83492791LL);
  }
  long long Key(const Eigen::Vector3d& p) const { return Hash(Cell(p)); }
  double r_;
  std::unordered_map<long long, std::vector<Eigen::Vector3d>> cells_;
};

TEST(RappidsPyramid, PyramidsHoldNoPixelNearerThanTheirBase) {
  std::mt19937_64 rng(31);
  RappidsCollisionOptions options;
  int grown = 0, failed = 0;
  for (int frame_i = 0; frame_i < 60; ++frame_i) {
    const bool full = frame_i % 10 == 0;
    const CameraIntrinsics k = full ? CameraIntrinsics{} : SmallCamera();
    const test::SyntheticScene scene = RandomScene(&rng, 15, 8, frame_i % 2 == 0);
    const DepthFrame frame = Render(scene, k, CameraPose(kStart_W, 0.0));
    PyramidPartitioner partitioner(frame, options);
    for (int q = 0; q < 100; ++q) {
      const double u = U(rng, -0.5, k.width_px - 0.5), v = U(rng, -0.5, k.height_px - 0.5);
      const double d = U(rng, 1.0, 8.0);
      const Eigen::Vector3d p_C(d * (u - k.cx_px) / k.fx_px, d * (v - k.cy_px) / k.fy_px, d);
      const std::optional<Pyramid> pyr = partitioner.GrowPyramid(p_C);
      if (!pyr) {
        ++failed;
        continue;
      }
      ++grown;
      ASSERT_LE(pyr->u_min, pyr->u_max);
      ASSERT_LE(pyr->v_min, pyr->v_max);
      ASSERT_GE(pyr->u_min, 0);
      ASSERT_LT(pyr->u_max, k.width_px);
      EXPECT_NEAR(pyr->base_depth_m, d + options.r_plan_m, 1e-12);
      for (int pv = pyr->v_min; pv <= pyr->v_max; ++pv) {
        for (int pu = pyr->u_min; pu <= pyr->u_max; ++pu) {
          ASSERT_GE(partitioner.EffectiveDepth(pu, pv), static_cast<float>(pyr->base_depth_m))
              << "frame " << frame_i << " pixel " << pu << "," << pv;
        }
      }
      EXPECT_GE(pyr->SignedDistance(p_C), -1e-9);  // the query point is inside
      EXPECT_NEAR(pyr->base_depth_m - p_C.z(), options.r_plan_m, 1e-12);
    }
  }
  std::printf("pyramids grown %d, failed %d\n", grown, failed);
  EXPECT_GT(grown, 1000);
  EXPECT_GT(failed, 100);
}

// PointHoldable is a necessary condition (the planner's end-point test, run before building
// a trajectory): a point it rejects is held with margin r_plan by no pyramid of the frame —
// none of hundreds grown anywhere on it — and no trajectory ending there is called free. So
// the test never changes which candidate a round chooses, only how cheaply it rejects.
TEST(RappidsPyramid, PointHoldableIsNecessary) {
  std::mt19937_64 rng(33);
  RappidsCollisionOptions options;
  int rejected = 0, accepted = 0, held_after_accept = 0;
  for (int frame_i = 0; frame_i < 40; ++frame_i) {
    const CameraIntrinsics k = frame_i % 10 == 0 ? CameraIntrinsics{} : SmallCamera();
    const test::SyntheticScene scene = RandomScene(&rng, 15, 8, frame_i % 2 == 0);
    const DepthFrame frame = Render(scene, k, CameraPose(kStart_W, 0.0));
    PyramidPartitioner partitioner(frame, options);
    const auto random_point = [&](double d_lo, double d_hi) {
      const double u = U(rng, -0.5, k.width_px - 0.5), v = U(rng, -0.5, k.height_px - 0.5);
      const double d = U(rng, d_lo, d_hi);
      return Eigen::Vector3d(d * (u - k.cx_px) / k.fx_px, d * (v - k.cy_px) / k.fy_px, d);
    };
    std::vector<Pyramid> pyramids;
    for (int q = 0; q < 300; ++q) {
      if (std::optional<Pyramid> p = partitioner.GrowPyramid(random_point(1.0, 8.0))) {
        pyramids.push_back(*p);
      }
    }
    for (int q = 0; q < 100; ++q) {
      const Eigen::Vector3d p_C = random_point(options.min_collision_distance_m, 8.0);
      bool held = false;
      for (const Pyramid& p : pyramids) held |= p.SignedDistance(p_C) >= options.r_plan_m - 1e-9;
      if (partitioner.PointHoldable(p_C) == PyramidVerdict::kFree) {
        ++accepted;
        held_after_accept += held;
        continue;
      }
      ++rejected;
      EXPECT_FALSE(held) << "frame " << frame_i << ", point " << p_C.transpose();
      FlatState start = FlatState::Hover(kStart_W, 0.0);
      start.v_W = Eigen::Vector3d(U(rng, 0.0, 4.0), U(rng, -0.3, 0.3), U(rng, -0.3, 0.3));
      const MuellerTrajectory tr =
          MuellerTrajectory::ToRest(start, frame.X_WC * p_C, U(rng, 1.0, 3.0), {});
      EXPECT_NE(partitioner.Check(tr), PyramidVerdict::kFree)
          << "frame " << frame_i << ", point " << p_C.transpose();
    }
  }
  std::printf("end points: %d rejected, %d accepted (%d of them held by a grown pyramid)\n",
              rejected, accepted, held_after_accept);
  EXPECT_GT(rejected, 500);
  EXPECT_GT(accepted, 500);
}

struct TrialStats {
  int trajectories = 0, called_free = 0, truly_free = 0, falsely_blocked = 0;
  int truly_free_in_view = 0, falsely_blocked_in_view = 0;
};

// A trajectory the check calls free never comes within r_plan of a depth point (at depths
// the check covers, >= min_collision_distance_m), on many seeded frames; and how often truly
// free trajectories are blocked (conservativeness).
TEST(RappidsPyramid, FreeTrajectoriesKeepThePlanningRadius) {
  std::mt19937_64 rng(32);
  RappidsCollisionOptions options;
  TrialStats st;
  for (int frame_i = 0; frame_i < 60; ++frame_i) {
    const CameraIntrinsics k = frame_i % 15 == 0 ? CameraIntrinsics{} : SmallCamera();
    const test::SyntheticScene scene = RandomScene(&rng, 12, 6, frame_i % 3 == 0);
    const DepthFrame frame = Render(scene, k, CameraPose(kStart_W, 0.0));
    const CloudIndex cloud(frame, options.r_plan_m);
    PyramidPartitioner partitioner(frame, options);
    const Eigen::Isometry3d X_CW = frame.X_WC.inverse();
    for (int q = 0; q < 60; ++q) {
      FlatState start = FlatState::Hover(kStart_W, 0.0);
      // Planner-like: flying forward, end points anywhere in the image.
      start.v_W = Eigen::Vector3d(U(rng, 0.0, 4.0), U(rng, -0.3, 0.3), U(rng, -0.3, 0.3));
      start.a_W = Eigen::Vector3d(U(rng, -0.5, 0.5), U(rng, -0.5, 0.5), U(rng, -0.5, 0.5));
      // Half of the end points in the central half of the image, where pyramids are widest.
      const double spread = q % 2 == 0 ? 1.0 : 0.5;
      const double u = k.cx_px + spread * U(rng, -k.cx_px - 0.5, k.width_px - 0.5 - k.cx_px);
      const double v = k.cy_px + spread * U(rng, -k.cy_px - 0.5, k.height_px - 0.5 - k.cy_px);
      const double d = U(rng, 1.5, 6.0);
      const Eigen::Vector3d p_C(d * (u - k.cx_px) / k.fx_px, d * (v - k.cy_px) / k.fy_px, d);
      const MuellerTrajectory tr =
          MuellerTrajectory::ToRest(start, frame.X_WC * p_C, U(rng, 1.0, 3.0), {});
      const bool free = partitioner.IsCollisionFree(tr);
      double clearance = 1e300;
      bool in_view = true;
      for (int i = 0; i <= 600; ++i) {
        const Eigen::Vector3d p_W = tr.Derivative(0, tr.duration_s() * i / 600.0);
        const Eigen::Vector3d c = X_CW * p_W;
        if (c.z() < options.min_collision_distance_m) continue;
        clearance = std::min(clearance, cloud.Clearance(p_W));
        // Inside the field of view with the planning radius to its faces.
        const Pyramid fov = [&] {
          Pyramid p;
          p.base_depth_m = k.max_range_m;
          p.n_C[0] = Eigen::Vector3d(1, 0, (k.cx_px + 0.5) / k.fx_px).normalized();
          p.n_C[1] = Eigen::Vector3d(-1, 0, (k.width_px - 0.5 - k.cx_px) / k.fx_px).normalized();
          p.n_C[2] = Eigen::Vector3d(0, 1, (k.cy_px + 0.5) / k.fy_px).normalized();
          p.n_C[3] = Eigen::Vector3d(0, -1, (k.height_px - 0.5 - k.cy_px) / k.fy_px).normalized();
          return p;
        }();
        in_view &= fov.SignedDistance(c) >= options.r_plan_m;
      }
      ++st.trajectories;
      const bool truly_free = clearance >= options.r_plan_m;
      if (free) {
        ++st.called_free;
        EXPECT_GE(clearance, options.r_plan_m - 1e-9) << "frame " << frame_i << " traj " << q;
      }
      if (truly_free) {
        ++st.truly_free;
        st.falsely_blocked += !free;
        if (in_view) {
          ++st.truly_free_in_view;
          st.falsely_blocked_in_view += !free;
        }
      }
    }
  }
  std::printf(
      "trajectories %d, called free %d, truly free %d, falsely blocked %d (%.1f%%); "
      "truly free and in view %d, falsely blocked %d (%.1f%%)\n",
      st.trajectories, st.called_free, st.truly_free, st.falsely_blocked,
      100.0 * st.falsely_blocked / std::max(1, st.truly_free), st.truly_free_in_view,
      st.falsely_blocked_in_view,
      100.0 * st.falsely_blocked_in_view / std::max(1, st.truly_free_in_view));
  EXPECT_GT(st.called_free, 50);  // not vacuous
  EXPECT_GT(st.trajectories - st.truly_free, 100);
}

TEST(RappidsPyramid, EmptyFrameAndWall) {
  const CameraIntrinsics k;
  RappidsCollisionOptions options;
  const Eigen::Isometry3d X_WC = CameraPose(kStart_W, 0.0);
  const DepthFrame empty = Render(test::SyntheticScene{}, k, X_WC);
  ASSERT_EQ(empty.CountValid(), 0);
  FlatState start = FlatState::Hover(kStart_W, 0.0);
  start.v_W = Eigen::Vector3d(2, 0, 0);
  const MuellerTrajectory straight =
      MuellerTrajectory::ToRest(start, kStart_W + Eigen::Vector3d(3, 0.3, 0), 2.0, {});
  PyramidPartitioner free_space(empty, options);
  EXPECT_TRUE(free_space.IsCollisionFree(straight));
  // Pyramids are reused: the same trajectory again grows nothing new.
  const long long grown = free_space.pyramids_grown();
  EXPECT_TRUE(free_space.IsCollisionFree(straight));
  EXPECT_EQ(free_space.pyramids_grown(), grown);

  // With no-return pixels treated as obstacles, nothing is free.
  RappidsCollisionOptions strict = options;
  strict.no_return_is_free = false;
  PyramidPartitioner blind(empty, strict);
  EXPECT_FALSE(blind.IsCollisionFree(straight));

  test::SyntheticScene wall;
  wall.boxes.push_back({Eigen::Vector3d(2.5, -10, -10), Eigen::Vector3d(3.0, 10, 10)});
  const DepthFrame walled = Render(wall, k, X_WC);
  PyramidPartitioner blocked(walled, options);
  EXPECT_FALSE(blocked.IsCollisionFree(straight));
  const MuellerTrajectory short_hop = MuellerTrajectory::ToRest(
      FlatState::Hover(kStart_W, 0.0), kStart_W + Eigen::Vector3d(1.6, 0, 0), 2.0, {});
  EXPECT_TRUE(blocked.IsCollisionFree(short_hop));
}

TEST(RappidsPyramid, OptionsValidate) {
  RappidsCollisionOptions o;
  EXPECT_NO_THROW(o.Validate());
  o.buffer_px = -1;
  EXPECT_THROW(o.Validate(), InputError);
  o = {};
  o.min_collision_distance_m = 0.2;
  EXPECT_THROW(o.Validate(), InputError);
}

}  // namespace
}  // namespace arcnav
