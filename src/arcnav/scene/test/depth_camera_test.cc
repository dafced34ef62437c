#include "arcnav/scene/depth_camera.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <thread>

#include <gtest/gtest.h>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/scene/forest.h"
#include "arcnav/scene/scene_registry.h"

namespace arcnav {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double U(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * UniformFromBits(rng());
}

// ---- Independent analytic references (double precision). Each returns the ray parameter
// of the first hit with t >= 0, or +inf. ----
double RayPlane(const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  if (d.z() == 0.0) return kInf;
  const double t = -o.z() / d.z();
  return t >= 0.0 ? t : kInf;
}

double RayCylinder(const Cylinder& c, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  double best = kInf;
  const Eigen::Vector2d oc(o.x() - c.x_m, o.y() - c.y_m);
  const Eigen::Vector2d dxy = d.head<2>();
  const double a = dxy.squaredNorm(), b = 2 * oc.dot(dxy),
               cc = oc.squaredNorm() - c.radius_m * c.radius_m;
  const double disc = b * b - 4 * a * cc;
  if (a > 0 && disc >= 0) {
    for (double t : {(-b - std::sqrt(disc)) / (2 * a), (-b + std::sqrt(disc)) / (2 * a)}) {
      const double z = o.z() + t * d.z();
      if (t >= 0 && z >= c.z_min_m && z <= c.z_max_m) best = std::min(best, t);
    }
  }
  for (double zc : {c.z_min_m, c.z_max_m}) {
    if (d.z() == 0) continue;
    const double t = (zc - o.z()) / d.z();
    if (t >= 0 && (oc + t * dxy).squaredNorm() <= c.radius_m * c.radius_m) best = std::min(best, t);
  }
  return best;
}

double RayBox(const Box& box, const Eigen::Vector3d& o_W, const Eigen::Vector3d& d_W) {
  const Eigen::Isometry3d X_OW = box.X_WO.inverse();
  const Eigen::Vector3d o = X_OW * o_W, d = X_OW.linear() * d_W;
  double t0 = -kInf, t1 = kInf;  // slab method
  for (int i = 0; i < 3; ++i) {
    const double h = box.half_extents_m[i];
    if (d[i] == 0) {
      if (std::abs(o[i]) > h) return kInf;
      continue;
    }
    double a = (-h - o[i]) / d[i], b = (h - o[i]) / d[i];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  if (t0 > t1 || t1 < 0) return kInf;
  return t0 >= 0 ? t0 : t1;
}

struct TestWorld {
  std::vector<Cylinder> cylinders;
  std::vector<Box> boxes;
  Scene scene;
};

// Nearest hit and the index of the surface it is on (-1 ground, -2 none).
std::pair<double, int> Reference(const TestWorld& w, const Eigen::Vector3d& o,
                                 const Eigen::Vector3d& d) {
  double best = RayPlane(o, d);
  int id = std::isinf(best) ? -2 : -1;
  for (std::size_t i = 0; i < w.cylinders.size(); ++i) {
    const double t = RayCylinder(w.cylinders[i], o, d);
    if (t < best) best = t, id = static_cast<int>(i);
  }
  for (std::size_t i = 0; i < w.boxes.size(); ++i) {
    const double t = RayBox(w.boxes[i], o, d);
    if (t < best) best = t, id = 1000 + static_cast<int>(i);
  }
  return {best, id};
}

void ExpectMatchesReference(const TestWorld& w, const DepthCamera& camera,
                            const Eigen::Isometry3d& X_WB, int* checked, int* ambiguous) {
  const DepthFrame f = camera.Render(w.scene, X_WB, 7);
  ASSERT_NO_THROW(f.Validate());
  EXPECT_EQ(f.stamp_ns, 7);
  ASSERT_TRUE(f.X_WC.isApprox(X_WB * camera.X_BC()));
  const CameraIntrinsics& k = f.intrinsics;
  const double q = camera.options().quantization_m;
  const Eigen::Vector3d o = f.X_WC.translation();
  for (int v = 0; v < k.height_px; ++v) {
    for (int u = 0; u < k.width_px; ++u) {
      const Eigen::Vector3d d_C =
          Eigen::Vector3d((u - k.cx_px) / k.fx_px, (v - k.cy_px) / k.fy_px, 1.0).normalized();
      const Eigen::Vector3d d = f.X_WC.linear() * d_C;
      const auto [t, id] = Reference(w, o, d);
      const double depth = t * d_C.z();
      // A ray within float precision of a silhouette or a range limit may go either way.
      const double far = camera.options().far_returns_m;
      bool edge = std::abs(depth - k.min_range_m) < 1e-3 ||
                  std::abs(depth - k.max_range_m) < 1e-3 || std::abs(depth - far) < 1e-3;
      for (const Eigen::Vector3d& e : {Eigen::Vector3d(1e-5, 0, 0), Eigen::Vector3d(-1e-5, 0, 0),
                                       Eigen::Vector3d(0, 1e-5, 0), Eigen::Vector3d(0, -1e-5, 0),
                                       Eigen::Vector3d(0, 0, 1e-5), Eigen::Vector3d(0, 0, -1e-5)}) {
        edge = edge || Reference(w, o, (d + e).normalized()).second != id;
      }
      if (edge) {
        ++*ambiguous;
        continue;
      }
      ++*checked;
      const float got = f.Depth(u, v);
      // A surface between the range and far_returns_m: no return, flagged beyond range.
      const bool beyond = depth > k.max_range_m && depth <= far;
      ASSERT_EQ(f.BeyondRange(static_cast<std::size_t>(v) * k.width_px + u), beyond)
          << "pixel " << u << "," << v << " reference " << depth;
      if (!(depth >= k.min_range_m && depth <= k.max_range_m)) {
        ASSERT_EQ(got, 0.0f) << "pixel " << u << "," << v << " reference " << depth;
      } else {
        ASSERT_NEAR(got, depth, 0.5 * q + 1e-4) << "pixel " << u << "," << v << " id " << id;
        // Quantised: a whole number of millimetres.
        ASSERT_NEAR(got / q, std::round(got / q), 1e-3);
      }
    }
  }
}

TEST(DepthCamera, EveryPixelMatchesAnalyticIntersections) {
  std::mt19937_64 rng(21);
  TestWorld w;
  for (int i = 0; i < 12; ++i) {
    const Cylinder c{U(rng, -6, 6), U(rng, -6, 6), U(rng, 0.2, 0.8), 0.0, U(rng, 1.0, 4.0)};
    w.cylinders.push_back(c);
    w.scene.AddCylinder(c);
  }
  for (int i = 0; i < 4; ++i) {
    Box b;
    b.X_WO.linear() =
        Eigen::AngleAxisd(U(rng, -3, 3),
                          Eigen::Vector3d(U(rng, -1, 1), U(rng, -1, 1), 1).normalized())
            .toRotationMatrix();
    b.X_WO.translation() = Eigen::Vector3d(U(rng, -6, 6), U(rng, -6, 6), U(rng, 0.5, 2.0));
    b.half_extents_m = Eigen::Vector3d(U(rng, 0.2, 1.0), U(rng, 0.2, 1.0), U(rng, 0.2, 1.0));
    w.boxes.push_back(b);
    w.scene.AddBox(b);
  }
  w.scene.Commit();
  DepthCameraOptions options;
  options.p_BC_m = Eigen::Vector3d(0.1, 0.0, 0.05);
  options.rpy_BM_rad = Eigen::Vector3d(0.0, 0.2, 0.0);
  const DepthCamera camera(options);
  int checked = 0, ambiguous = 0;
  for (int trial = 0; trial < 6; ++trial) {
    Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
    // Keep the body outside every solid: sample until the body is clear.
    do {
      X_WB.translation() = Eigen::Vector3d(U(rng, -9, 9), U(rng, -9, 9), U(rng, 0.7, 3.5));
    } while (w.scene.DistanceToSurface(X_WB.translation()) < 0.3);
    X_WB.linear() = (Eigen::AngleAxisd(U(rng, -3.14, 3.14), Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(U(rng, -0.4, 0.4), Eigen::Vector3d::UnitY()) *
                     Eigen::AngleAxisd(U(rng, -0.4, 0.4), Eigen::Vector3d::UnitX()))
                        .toRotationMatrix();
    ExpectMatchesReference(w, camera, X_WB, &checked, &ambiguous);
    if (HasFatalFailure()) return;
    // A short range, so that much of the world lies beyond it, with and without far returns.
    for (const double far : {0.0, 12.0}) {
      DepthCameraOptions short_range = options;
      short_range.intrinsics.max_range_m = 5.0;
      short_range.far_returns_m = far;
      ExpectMatchesReference(w, DepthCamera(short_range), X_WB, &checked, &ambiguous);
      if (HasFatalFailure()) return;
    }
  }
  EXPECT_LT(ambiguous, checked / 1000);  // the excluded pixels are rare edge cases
}

// The renderer tests each cylinder over the projection of its bounding box, clipped at the
// camera plane: cylinders beside, behind and straddling the camera, short ones whose caps are
// seen from above and steep views must all still match the analytic reference, as must the
// view from inside a cylinder (its wall, from within).
TEST(DepthCamera, CylindersAroundTheCameraAndCapsFromAboveMatchAnalytic) {
  std::mt19937_64 rng(33);
  TestWorld w;
  for (int i = 0; i < 40; ++i) {
    const double bearing = U(rng, -3.2, 3.2), range = U(rng, 0.9, 4.0);
    const Cylinder c{range * std::cos(bearing), range * std::sin(bearing), U(rng, 0.1, 0.5),
                     U(rng, 0.0, 0.5), U(rng, 0.6, 3.0)};
    w.cylinders.push_back(c);
    w.scene.AddCylinder(c);
  }
  const Cylinder hollow{20.0, 0.0, 1.5, 0.0, 6.0};  // the camera will sit inside this one
  w.cylinders.push_back(hollow);
  w.scene.AddCylinder(hollow);
  w.scene.Commit();
  const DepthCamera camera;
  int checked = 0, ambiguous = 0;
  for (int trial = 0; trial < 8; ++trial) {
    Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
    if (trial == 7) {
      X_WB.translation() = Eigen::Vector3d(20.2, 0.1, 2.0);
    } else {
      do {
        X_WB.translation() =
            Eigen::Vector3d(U(rng, -0.5, 0.5), U(rng, -0.5, 0.5), U(rng, 1.0, 4.0));
      } while (w.scene.DistanceToSurface(X_WB.translation()) < 0.2);
    }
    X_WB.linear() = (Eigen::AngleAxisd(U(rng, -3.14, 3.14), Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(U(rng, -0.9, 0.9), Eigen::Vector3d::UnitY()) *
                     Eigen::AngleAxisd(U(rng, -0.5, 0.5), Eigen::Vector3d::UnitX()))
                        .toRotationMatrix();
    ExpectMatchesReference(w, camera, X_WB, &checked, &ambiguous);
    if (HasFatalFailure()) return;
  }
  EXPECT_GT(checked, 8 * 424 * 240 * 9 / 10);
  EXPECT_LT(ambiguous, checked / 500);
}

TEST(DepthCamera, DefaultExtrinsicsLookAlongBodyX) {
  Scene scene;
  scene.SetGroundPlane(false);
  Box wall;  // a wall 5 m ahead of the body at x = 5
  wall.X_WO.translation() = Eigen::Vector3d(5.5, 0, 0);
  wall.half_extents_m = Eigen::Vector3d(0.5, 20, 20);
  scene.AddBox(wall);
  scene.Commit();
  const DepthCamera camera;
  const Eigen::Matrix3d R_BC = camera.X_BC().linear();
  EXPECT_TRUE(R_BC.col(2).isApprox(Eigen::Vector3d::UnitX()));   // optical z = body x
  EXPECT_TRUE(R_BC.col(0).isApprox(-Eigen::Vector3d::UnitY()));  // optical x = -body y
  EXPECT_TRUE(R_BC.col(1).isApprox(-Eigen::Vector3d::UnitZ()));  // optical y = -body z
  const DepthFrame f = camera.Render(scene, Eigen::Isometry3d::Identity(), 0);
  // A fronto-parallel wall has the same depth (z_C, not range) in every pixel.
  for (float d : f.depth_m) ASSERT_FLOAT_EQ(d, 5.0f);
  // Yawed by 180°, the body looks along -x_W: nothing there.
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  X_WB.linear() = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_EQ(camera.Render(scene, X_WB, 0).CountValid(), 0);
  // Pitching the mount down (+pitch) makes the lower half of the image see the ground.
  DepthCameraOptions tilted;
  tilted.rpy_BM_rad = Eigen::Vector3d(0, 0.3, 0);
  const Eigen::Vector3d z_C_B = DepthCamera(tilted).X_BC().linear().col(2);
  EXPECT_LT(z_C_B.z(), 0.0);
}

TEST(DepthCamera, ForestFrameBackProjectsOntoSurfaces) {
  const SceneInstance forest = MakeScene("forest", SceneOptions{}, 3);
  const DepthCamera camera;
  std::mt19937_64 rng(9);
  for (int trial = 0; trial < 5; ++trial) {
    const StartGoalPair& p = forest.pairs[static_cast<std::size_t>(trial) * 2];
    Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
    X_WB.translation() = p.start_W + Eigen::Vector3d(U(rng, 0, 30), 0, 0);
    X_WB.linear() = Eigen::AngleAxisd(U(rng, -1, 1), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    if (forest.scene.DistanceToSurface(X_WB.translation()) < 0.5) continue;
    const DepthFrame f = camera.Render(forest.scene, X_WB, 0);
    ASSERT_NO_THROW(f.Validate());
    EXPECT_GT(f.CountValid(), f.intrinsics.width_px * f.intrinsics.height_px / 4);
    const CameraIntrinsics& k = f.intrinsics;
    for (int v = 0; v < k.height_px; v += 3) {
      for (int u = 0; u < k.width_px; u += 3) {
        const double z = f.Depth(u, v);
        if (z == 0.0) continue;
        const Eigen::Vector3d p_C(z * (u - k.cx_px) / k.fx_px, z * (v - k.cy_px) / k.fy_px, z);
        // 0.5 mm of depth quantisation, stretched by the ray's obliquity (< 1.6 here).
        ASSERT_LT(forest.scene.DistanceToSurface(f.X_WC * p_C), 1e-3) << u << "," << v;
      }
    }
  }
}

TEST(DepthCamera, RendersFromSeveralThreadsIdentically) {
  const SceneInstance forest = MakeScene("forest", SceneOptions{}, 4);
  const DepthCamera camera;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  X_WB.translation() = forest.pairs[0].start_W;
  const DepthFrame reference = camera.Render(forest.scene, X_WB, 0);
  std::vector<DepthFrame> frames(3);
  std::vector<std::thread> threads;
  for (int t = 0; t < 3; ++t) {
    threads.emplace_back([&, t] { frames[t] = camera.Render(forest.scene, X_WB, 0); });
  }
  for (auto& th : threads) th.join();
  for (const auto& f : frames) EXPECT_EQ(f.depth_m, reference.depth_m);
}

TEST(DepthCamera, The848x480FileKeepsTheFieldOfViewWithTwiceTheFocalLength) {
  // config/d455_848x480.yaml (docs/ros.md): the default camera's field of view and range with
  // f doubled, so a thin structure is twice as many pixels wide.
  const YAML::Node file = LoadYamlFile(ARCNAV_SOURCE_DIR "/config/d455_848x480.yaml");
  const DepthCameraOptions hi = LoadOptions<DepthCameraOptions>(file["camera"], "camera");
  const CameraIntrinsics& k = DepthCameraOptions{}.intrinsics;
  const CameraIntrinsics& h = hi.intrinsics;
  EXPECT_EQ(h.width_px, 2 * k.width_px);
  EXPECT_EQ(h.height_px, 2 * k.height_px);
  EXPECT_DOUBLE_EQ(h.fx_px, 2 * k.fx_px);
  EXPECT_DOUBLE_EQ(h.fy_px, 2 * k.fy_px);
  EXPECT_DOUBLE_EQ(h.cx_px / h.fx_px, k.cx_px / k.fx_px);  // the same angles to the edges
  EXPECT_DOUBLE_EQ(h.cy_px / h.fy_px, k.cy_px / k.fy_px);
  EXPECT_EQ(h.min_range_m, k.min_range_m);
  EXPECT_EQ(h.max_range_m, k.max_range_m);
  EXPECT_NO_THROW(DepthCamera{hi});
}

TEST(DepthCamera, OptionsValidateAndMisuseThrows) {
  DepthCameraOptions o;
  o.quantization_m = -1;
  EXPECT_THROW(DepthCamera{o}, InputError);
  o = DepthCameraOptions{};
  o.intrinsics.max_range_m = 0.1;
  EXPECT_THROW(DepthCamera{o}, InputError);
  for (const double far : {-1.0, std::numeric_limits<double>::quiet_NaN()}) {
    o = DepthCameraOptions{};
    o.far_returns_m = far;
    try {
      DepthCamera{o};
      ADD_FAILURE() << "far_returns_m " << far << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("camera.far_returns_m"), std::string::npos) << e.what();
    }
  }
  const auto loaded = LoadOptions<DepthCameraOptions>(
      ParseYaml("rate_hz: 15\np_BC_m: [0.1, 0, 0]\nintrinsics: {width_px: 64}", "t"), "cam");
  EXPECT_EQ(loaded.intrinsics.width_px, 64);
  EXPECT_EQ(loaded.rate_hz, 15);
  Scene uncommitted;
  const DepthCamera camera;
  EXPECT_THROW(camera.Render(uncommitted, Eigen::Isometry3d::Identity(), 0), InputError);
  Scene s;
  s.Commit();
  Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
  bad.linear() *= 2.0;
  EXPECT_THROW(camera.Render(s, bad, 0), InputError);
  // Odd sizes (not a multiple of the 4x4 tile) render every pixel.
  DepthCameraOptions odd;
  odd.intrinsics.width_px = 37;
  odd.intrinsics.height_px = 23;
  odd.intrinsics.cx_px = 18;
  odd.intrinsics.cy_px = 11;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  X_WB.translation().z() = 1.0;
  X_WB.linear() = Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()).toRotationMatrix();  // down
  const DepthFrame f = DepthCamera(odd).Render(s, X_WB, 0);
  EXPECT_EQ(f.depth_m.size(), 37u * 23u);
  EXPECT_EQ(f.CountValid(), 37 * 23);  // all ground within range
}

}  // namespace
}  // namespace arcnav
