// Thin obstacles: capsules (branches) in the scene's distance query, in ray casting and in the
// depth camera, each against an independent brute-force reference; and the forest's branches.

#include <cmath>
#include <limits>
#include <random>

#include <embree3/rtcore.h>
#include <gtest/gtest.h>

#include "arcnav/common/check.h"
#include "arcnav/scene/depth_camera.h"
#include "arcnav/scene/forest.h"
#include "arcnav/scene/scene.h"
#include "arcnav/scene/scene_registry.h"

namespace arcnav {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double U(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * UniformFromBits(rng());
}

Capsule RandomCapsule(std::mt19937_64& rng, double extent) {
  Capsule c;
  c.a_W = Eigen::Vector3d(U(rng, -extent, extent), U(rng, -extent, extent), U(rng, 0.2, 4));
  const Eigen::Vector3d dir(U(rng, -1, 1), U(rng, -1, 1), U(rng, -0.6, 0.6));
  c.b_W = c.a_W + U(rng, 0.0, 2.0) * dir.normalized();
  c.radius_m = U(rng, 0.005, 0.1);
  return c;
}

// Distance to the capsule by sampling its axis densely (independent of DistanceToCapsule's
// projection): within length / 20000 of the truth.
double SampledDistance(const Capsule& c, const Eigen::Vector3d& p) {
  double best = kInf;
  for (int k = 0; k <= 20000; ++k) {
    const Eigen::Vector3d q = c.a_W + (k / 20000.0) * (c.b_W - c.a_W);
    best = std::min(best, (p - q).norm());
  }
  return std::max(best - c.radius_m, 0.0);
}

// The first hit of o + t·d by sphere tracing the distance function `distance`; NaN when the
// march neither hits nor clearly misses (a grazing ray: ambiguous).
template <typename Distance>
double SphereTrace(const Distance& distance, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                   double t_max) {
  const double speed = d.norm();
  double t = 0.0;
  for (int it = 0; it < 20000; ++it) {
    const double r = distance(o + t * d);
    if (r < 1e-10) return t;
    t += r / speed;
    if (t > t_max) return kInf;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

TEST(Capsule, DistanceMatchesDenseSamplingOfTheAxis) {
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 300; ++trial) {
    const Capsule c = RandomCapsule(rng, 2);
    const Eigen::Vector3d p(U(rng, -4, 4), U(rng, -4, 4), U(rng, -1, 6));
    const double length = (c.b_W - c.a_W).norm();
    ASSERT_NEAR(DistanceToCapsule(c, p), SampledDistance(c, p), length / 20000 + 1e-12);
  }
  // Inside, on the axis and at an end.
  const Capsule c{Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(2, 0, 1), 0.05};
  EXPECT_EQ(DistanceToCapsule(c, Eigen::Vector3d(1, 0.01, 1)), 0.0);
  EXPECT_NEAR(DistanceToCapsule(c, Eigen::Vector3d(1, 1, 1)), 0.95, 1e-12);
  EXPECT_NEAR(DistanceToCapsule(c, Eigen::Vector3d(3, 0, 1)), 0.95, 1e-12);
}

TEST(Capsule, RayHitMatchesSphereTracing) {
  std::mt19937_64 rng(5);
  int checked = 0, hits = 0, grazing = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const Capsule c = RandomCapsule(rng, 1);
    const Eigen::Vector3d o(U(rng, -3, 3), U(rng, -3, 3), U(rng, 0, 5));
    // Aim near the capsule (often a hit), with a direction of any length.
    const Eigen::Vector3d target =
        c.a_W + U(rng, -0.2, 1.2) * (c.b_W - c.a_W) +
        Eigen::Vector3d(U(rng, -1, 1), U(rng, -1, 1), U(rng, -1, 1)) * 2.0 * c.radius_m;
    const Eigen::Vector3d d = (target - o) * U(rng, 0.1, 3.0);
    const double got = RayCapsuleHit(c, o, d);
    const double ref = SphereTrace(
        [&](const Eigen::Vector3d& p) { return DistanceToCapsule(c, p); }, o, d, 50.0 / d.norm());
    if (std::isnan(ref)) {
      ++grazing;
      continue;
    }
    ++checked;
    if (std::isinf(ref)) {
      // A miss, or a ray that grazes within the tracer's step: the exact hit, if any, lies
      // where the ray passes within 1e-9 m of the surface.
      if (!std::isinf(got)) {
        ASSERT_LT(DistanceToCapsule(c, o + got * d), 1e-9);
      }
      continue;
    }
    ++hits;
    ASSERT_NEAR(got, ref, 1e-7 / d.norm() + 1e-9) << "trial " << trial;
  }
  EXPECT_GT(hits, 1000);
  EXPECT_LT(grazing, 40);
  EXPECT_GT(checked, 3900);
  // From inside: 0. Along the axis from beyond an end: the end's sphere.
  const Capsule c{Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(2, 0, 1), 0.05};
  EXPECT_EQ(RayCapsuleHit(c, Eigen::Vector3d(1, 0, 1), Eigen::Vector3d(0, 0, 1)), 0.0);
  EXPECT_NEAR(RayCapsuleHit(c, Eigen::Vector3d(-1, 0, 1), Eigen::Vector3d(2, 0, 0)), 0.475, 1e-12);
  EXPECT_TRUE(std::isinf(RayCapsuleHit(c, Eigen::Vector3d(-1, 0, 1), Eigen::Vector3d(-1, 0, 0))));
}

struct CapsuleWorld {
  std::vector<Cylinder> cylinders;
  std::vector<Capsule> capsules;
  Scene scene;
};

CapsuleWorld MakeWorld(std::uint64_t seed, int cylinders, int capsules) {
  std::mt19937_64 rng(seed);
  CapsuleWorld w;
  for (int i = 0; i < cylinders; ++i) {
    w.cylinders.push_back({U(rng, 2, 12), U(rng, -6, 6), U(rng, 0.1, 0.4), 0.0, U(rng, 2, 6)});
    w.scene.AddCylinder(w.cylinders.back());
  }
  for (int i = 0; i < capsules; ++i) {
    Capsule c = RandomCapsule(rng, 5);
    c.a_W.x() += 6.0;
    c.b_W.x() += 6.0;
    w.capsules.push_back(c);
    w.scene.AddCapsule(c);
  }
  w.scene.Commit();
  return w;
}

TEST(Capsule, SceneDistanceMatchesBruteForceWithCylinders) {
  const CapsuleWorld w = MakeWorld(11, 40, 200);
  ASSERT_EQ(w.scene.capsules().size(), 200u);
  std::mt19937_64 rng(12);
  for (int trial = 0; trial < 3000; ++trial) {
    const Eigen::Vector3d p(U(rng, -1, 13), U(rng, -7, 7), U(rng, -0.5, 5));
    double brute = std::max(p.z(), 0.0);
    for (const auto& c : w.cylinders) brute = std::min(brute, DistanceToCylinder(c, p));
    for (const auto& c : w.capsules) brute = std::min(brute, DistanceToCapsule(c, p));
    ASSERT_NEAR(w.scene.DistanceToSurface(p), brute, 1e-12) << p.transpose();
  }
  // The scene's bounds hold every capsule.
  for (const auto& c : w.capsules) {
    EXPECT_TRUE(w.scene.Bounds().contains(c.a_W));
    EXPECT_TRUE(w.scene.Bounds().contains(c.b_W));
  }
}

TEST(Capsule, EmbreeIntersectCallbackMatchesRayCapsuleHit) {
  const CapsuleWorld w = MakeWorld(21, 0, 50);
  auto* rtc = static_cast<RTCScene>(w.scene.embree_scene());
  std::mt19937_64 rng(22);
  int hits = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const Eigen::Vector3d o(U(rng, -1, 0), U(rng, -1, 1), U(rng, 1, 2));
    const Capsule& aim = w.capsules[trial % w.capsules.size()];
    const Eigen::Vector3d d = (aim.a_W + U(rng, 0, 1) * (aim.b_W - aim.a_W) - o).normalized();
    double ref = kInf;
    for (const auto& c : w.capsules) ref = std::min(ref, RayCapsuleHit(c, o, d));
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit rh{};
    rh.ray.org_x = static_cast<float>(o.x());
    rh.ray.org_y = static_cast<float>(o.y());
    rh.ray.org_z = static_cast<float>(o.z());
    rh.ray.dir_x = static_cast<float>(d.x());
    rh.ray.dir_y = static_cast<float>(d.y());
    rh.ray.dir_z = static_cast<float>(d.z());
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = 100.0f;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(rtc, &context, &rh);
    if (std::isinf(ref)) {
      EXPECT_EQ(rh.hit.geomID, RTC_INVALID_GEOMETRY_ID);
      continue;
    }
    ++hits;
    ASSERT_NE(rh.hit.geomID, RTC_INVALID_GEOMETRY_ID) << trial;
    // The ray was built from floats: compare at float precision of a few metres.
    ASSERT_NEAR(rh.ray.tfar, ref, 1e-4) << trial;
  }
  EXPECT_GT(hits, 1500);
}

TEST(DepthCamera, CapsulesRenderAsTheSceneDistanceSees) {
  // Random thin capsules (0.5–20 cm thick) and trunks in front of a camera; every 4th pixel's
  // depth against sphere tracing of the scene's own distance query (an independent path: the
  // BVH point query), so the renderer and the collision check see the same branches.
  const CapsuleWorld w = MakeWorld(31, 8, 120);
  const DepthCamera camera;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  X_WB.translation() = Eigen::Vector3d(0, 0, 1.5);
  const DepthFrame f = camera.Render(w.scene, X_WB, 0);
  const CameraIntrinsics& k = f.intrinsics;
  const Eigen::Vector3d o = f.X_WC.translation();
  int checked = 0, on_capsules = 0, ambiguous = 0;
  for (int v = 0; v < k.height_px; v += 4) {
    for (int u = 0; u < k.width_px; u += 4) {
      const Eigen::Vector3d d_C((u - k.cx_px) / k.fx_px, (v - k.cy_px) / k.fy_px, 1.0);
      const Eigen::Vector3d d = f.X_WC.linear() * d_C;  // depth-parameterised: z_C = 1
      const double t = SphereTrace(
          [&](const Eigen::Vector3d& p) { return w.scene.DistanceToSurface(p); }, o, d, 12.0);
      if (std::isnan(t)) {
        ++ambiguous;
        continue;
      }
      // Silhouettes: a ray within 1e-5 of another surface's edge may go either way (float).
      double near_capsule = kInf;
      int id = -1;
      for (std::size_t i = 0; i < w.capsules.size(); ++i) {
        const double ti = RayCapsuleHit(w.capsules[i], o, d);
        if (ti < near_capsule) near_capsule = ti, id = static_cast<int>(i);
      }
      // Within a quantization step of a range limit may go either way too.
      bool edge = std::abs(t - k.min_range_m) < 1e-3 || std::abs(t - k.max_range_m) < 1e-3;
      for (const Eigen::Vector3d& e : {Eigen::Vector3d(2e-5, 0, 0), Eigen::Vector3d(-2e-5, 0, 0),
                                       Eigen::Vector3d(0, 2e-5, 0), Eigen::Vector3d(0, -2e-5, 0)}) {
        const double te = SphereTrace(
            [&](const Eigen::Vector3d& p) { return w.scene.DistanceToSurface(p); }, o, d + e, 12.0);
        edge = edge || !(te == t || std::abs(te - t) < 1e-2);
      }
      if (edge) {
        ++ambiguous;
        continue;
      }
      ++checked;
      on_capsules += std::abs(near_capsule - t) < 1e-6 && id >= 0;
      const double expect = (t >= k.min_range_m && t <= k.max_range_m) ? t : 0.0;
      ASSERT_NEAR(f.Depth(u, v), expect, 0.5e-3 + 1e-4) << "pixel " << u << "," << v;
    }
  }
  EXPECT_GT(on_capsules, 200);
  EXPECT_LT(ambiguous, checked / 10);
}

TEST(ForestBranches, OnTheTrunksClearOfStartsAndGoalsSeededApart) {
  ForestOptions o;
  o.density_per_m2 = 0.075;
  const Forest bare = GenerateForest(o, 4);
  EXPECT_TRUE(bare.branches.empty());
  o.branches.per_trunk = 2.5;
  const Forest f = GenerateForest(o, 4);
  // The trunks do not move when branches are added (their own random stream).
  ASSERT_EQ(f.trunks.size(), bare.trunks.size());
  for (std::size_t i = 0; i < f.trunks.size(); ++i) {
    EXPECT_EQ(f.trunks[i].x_m, bare.trunks[i].x_m);
    EXPECT_EQ(f.trunks[i].y_m, bare.trunks[i].y_m);
  }
  // About 2.5 per trunk, less those too near a start or goal.
  const double expected = 2.5 * f.trunks.size();
  EXPECT_GT(f.branches.size(), 0.9 * expected);
  EXPECT_LT(f.branches.size(), 1.05 * expected);
  int oblique = 0, at_altitude = 0;
  for (const Capsule& c : f.branches) {
    EXPECT_GE(2 * c.radius_m, o.branches.diameter_min_m);
    EXPECT_LE(2 * c.radius_m, o.branches.diameter_max_m);
    EXPECT_GE(c.a_W.z(), o.branches.z_min_m);
    EXPECT_LE(c.a_W.z(), o.branches.z_max_m);
    // Rooted on a trunk's axis, reaching 0.5–1.5 m beyond its surface.
    bool on_axis = false;
    for (const Obstacle2d& t : f.trunks) {
      if (c.a_W.x() == t.x_m && c.a_W.y() == t.y_m) {
        on_axis = true;
        const double beyond = (c.b_W - c.a_W).norm() - t.radius_m;
        EXPECT_GE(beyond, o.branches.length_min_m - 1e-12);
        EXPECT_LE(beyond, o.branches.length_max_m + 1e-12);
      }
    }
    EXPECT_TRUE(on_axis);
    const Eigen::Vector3d dir = (c.b_W - c.a_W).normalized();
    EXPECT_LE(std::abs(std::asin(dir.z())), o.branches.max_elevation_rad + 1e-12);
    oblique += std::abs(dir.z()) > 0.2;
    at_altitude += std::abs(c.a_W.z() - o.altitude_m) < 0.5;
    for (const StartGoalPair& p : f.pairs) {
      EXPECT_GE(DistanceToCapsule(c, p.start_W), o.clear_radius_m);
      EXPECT_GE(DistanceToCapsule(c, p.goal_W), o.clear_radius_m);
    }
  }
  EXPECT_GT(oblique, f.branches.size() / 4);
  EXPECT_GT(at_altitude, f.branches.size() / 8);
  // Deterministic by seed; another seed, other branches.
  const Forest again = GenerateForest(o, 4);
  ASSERT_EQ(again.branches.size(), f.branches.size());
  for (std::size_t i = 0; i < f.branches.size(); ++i) {
    EXPECT_EQ(again.branches[i].b_W, f.branches[i].b_W);
  }
  EXPECT_NE(GenerateForest(o, 5).branches.front().b_W, f.branches.front().b_W);
  // The scene holds them; validation names the keys.
  const SceneInstance s = MakeForestScene(o, 4);
  EXPECT_EQ(s.scene.capsules().size(), f.branches.size());
  ForestOptions bad = o;
  bad.branches.diameter_max_m = 0.001;
  EXPECT_THROW(bad.Validate(), InputError);
  bad = o;
  bad.branches.z_max_m = 20.0;
  try {
    bad.Validate("scene.forest");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("scene.forest.branches.z_max_m"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace arcnav
