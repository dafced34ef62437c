// sensing_measure: the numbers of docs/sensing.md, from the fast stereo model (sim/sensing.h).
//
//   sensing_measure planar [--frames 20]     RMS depth error and invalid fraction of a wall
//                                            facing the camera at 1, 2, 4, 6, 8 m, against
//                                            Intel's z² s / (f B); then the invalid fraction
//                                            of forest frames, near depth edges and elsewhere
//   sensing_measure thin [--frames 4]        survival of branches (capsules) of 1–5 cm at
//                                            1–8 m before a wall
//   sensing_measure sgm [--frames 4]         the fast model against the high-fidelity SGM
//                                            mode (sim/sgm_depth.h) on the same frames: walls
//                                            at 1–8 m (RMS, invalid, against Intel's formula),
//                                            then forest frames (invalid, and the share of
//                                            pixels within 10 cm of the truth at depth edges
//                                            and on thin structure: the fast model must not
//                                            exceed SGM's by more than 0.05), and what each
//                                            makes of the far side of depth edges (fattened
//                                            foreground, points floating behind the edge)
// Options: --config FILE (a sensing: section for the model's parameters), --seed S,
// --ranges a,b,c. Prints markdown tables; single-threaded.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/scene/depth_camera.h"
#include "arcnav/scene/scene_registry.h"
#include "arcnav/sim/sensing.h"
#include "arcnav/sim/sgm_depth.h"

namespace arcnav {
namespace {

struct Args {
  std::string mode;
  int frames = 20;
  std::string config;
  std::uint64_t seed = 1;
  std::vector<double> ranges{1.0, 2.0, 4.0, 6.0, 8.0};
};

// The body pose looking along +x from (0, y, 1.5) (the camera's default mounting).
Eigen::Isometry3d BodyAt(double y) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(0.0, y, 1.5);
  return X;
}

// A wall facing the camera, its face at x = distance, filling the view; no ground.
Scene Wall(double distance_m) {
  Scene s;
  s.SetGroundPlane(false);
  Box wall;
  wall.X_WO.translation() = Eigen::Vector3d(distance_m + 1.0, 0.0, 1.5);
  wall.half_extents_m = Eigen::Vector3d(1.0, 100.0, 100.0);
  s.AddBox(wall);
  s.Commit();
  return s;
}

// Depth error statistics over the valid pixels of a region, and in disparity (f B / z) the
// fraction of gross errors (|Δd| > 1 px: a mismatch, not subpixel noise) and the RMS of the
// rest.
struct ErrorStats {
  double fB = 0.0;
  double sum_sq = 0.0, inlier_sum_sq_px = 0.0;
  long valid = 0, total = 0, gross = 0, gross_near = 0;
  void Add(const DepthFrame& sensed, const DepthFrame& ideal, int u_min) {
    const CameraIntrinsics& k = ideal.intrinsics;
    for (int v = 10; v < k.height_px - 10; ++v) {
      for (int u = u_min; u < k.width_px - 10; ++u) {
        const float z0 = ideal.Depth(u, v), z = sensed.Depth(u, v);
        if (z0 <= 0.0f) continue;
        ++total;
        if (z <= 0.0f) continue;
        ++valid;
        sum_sq += (z - z0) * (z - z0);
        const double dd = fB / z - fB / z0;
        if (std::abs(dd) > 1.0) {
          ++gross;
          gross_near += dd > 0.0;
        } else {
          inlier_sum_sq_px += dd * dd;
        }
      }
    }
  }
  double rms() const { return valid > 0 ? std::sqrt(sum_sq / valid) : NAN; }
  double invalid() const { return total > 0 ? 1.0 - static_cast<double>(valid) / total : NAN; }
  double gross_fraction() const { return valid > 0 ? static_cast<double>(gross) / valid : NAN; }
  double inlier_rms_px() const {
    return valid > gross ? std::sqrt(inlier_sum_sq_px / (valid - gross)) : NAN;
  }
};

SensingOptions LoadSensing(const Args& a) {
  YAML::Node node;
  if (!a.config.empty()) node = SectionOf(LoadYamlFile(a.config), "sensing");
  return LoadOptions<SensingOptions>(node, "sensing");
}

void Planar(const Args& a) {
  const SensingOptions sensing = LoadSensing(a);
  const DepthCameraOptions camera;
  const double f = camera.intrinsics.fx_px, B = sensing.depth.baseline_m;
  const double s = sensing.depth.subpixel_rms_px;
  const int u_min = 10;
  std::printf(
      "Planar wall facing the camera, region u in [%d, %d), v in [10, %d); %d frames "
      "per range, seed %llu.\n\n",
      u_min, camera.intrinsics.width_px - 10, camera.intrinsics.height_px - 10, a.frames,
      static_cast<unsigned long long>(a.seed));
  std::printf(
      "| range [m] | Intel z²s/(fB) [m] | model RMS [m] | invalid | gross (>1 px) |\n"
      "|---|---|---|---|---|\n");
  for (const double z : a.ranges) {
    const Scene wall = Wall(z);
    const DepthCamera cam(camera);
    StereoDepthModel fast(sensing.depth, sensing.thin_structure, a.seed);
    ErrorStats fs;
    fs.fB = f * B;
    for (int i = 0; i < a.frames; ++i) {
      DepthFrame ideal = cam.Render(wall, BodyAt(0.37 * i), 0);
      DepthFrame sensed = ideal;
      fast.Apply(i, &sensed);
      fs.Add(sensed, ideal, u_min);
    }
    const double intel = z * z * s / (f * B);
    std::printf("| %.0f | %.4f | %.4f | %.4f | %.4f |\n", z, intel, fs.rms(), fs.invalid(),
                fs.gross_fraction());
  }

  // Forest frames (ρ = 0.1, 2 branches per trunk) along the first pairs: invalid fraction of
  // the pixels with an ideal return, at depth edges (a 4-neighbour whose depth differs by more
  // than 0.5 m, or lies within 3 px of one) and away from them.
  SceneOptions options;
  options.forest.density_per_m2 = 0.1;
  options.forest.branches.per_trunk = 2.0;
  const SceneInstance forest = MakeScene("forest", options, a.seed);
  const DepthCamera cam(camera);
  StereoDepthModel fast(sensing.depth, sensing.thin_structure, a.seed);
  long edge = 0, edge_invalid = 0, flat = 0, flat_invalid = 0, all = 0, all_invalid = 0;
  int frames = 0;
  for (const StartGoalPair& p : forest.pairs) {
    const Eigen::Vector3d to_goal = p.goal_W - p.start_W;
    for (double x = 0.0; x < 60.0 && frames < 8 * a.frames; x += 2.0) {
      Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
      X_WB.translation() = p.start_W + x * to_goal.normalized();
      X_WB.linear() =
          Eigen::AngleAxisd(std::atan2(to_goal.y(), to_goal.x()), Eigen::Vector3d::UnitZ())
              .toRotationMatrix();
      if (forest.scene.DistanceToSurface(X_WB.translation()) < 0.5) continue;
      const DepthFrame ideal = cam.Render(forest.scene, X_WB, 0);
      DepthFrame sensed = ideal;
      fast.Apply(frames++, &sensed);
      const CameraIntrinsics& k = ideal.intrinsics;
      std::vector<int> near_edge(ideal.depth_m.size(), 0);
      for (int v = 0; v < k.height_px; ++v) {
        for (int u = 0; u + 1 < k.width_px; ++u) {
          const float z0 = ideal.Depth(u, v), z1 = ideal.Depth(u + 1, v);
          const float z2 = v + 1 < k.height_px ? ideal.Depth(u, v + 1) : z0;
          if (std::abs(z0 - z1) <= 0.5f && std::abs(z0 - z2) <= 0.5f) continue;
          for (int dv = -3; dv <= 3; ++dv) {
            for (int du = -3; du <= 3; ++du) {
              const int uu = u + du, vv = v + dv;
              if (uu >= 0 && uu < k.width_px && vv >= 0 && vv < k.height_px) {
                near_edge[static_cast<std::size_t>(vv) * k.width_px + uu] = 1;
              }
            }
          }
        }
      }
      for (std::size_t i = 0; i < ideal.depth_m.size(); ++i) {
        if (ideal.depth_m[i] <= 0.0f) continue;
        const bool bad = sensed.depth_m[i] <= 0.0f;
        ++all, all_invalid += bad;
        if (near_edge[i])
          ++edge, edge_invalid += bad;
        else
          ++flat, flat_invalid += bad;
      }
    }
  }
  std::printf(
      "\nForest (density 0.1, 2 branches per trunk, seed %llu), %d frames: invalid "
      "fraction of the pixels with an ideal return: all %.4f, within 3 px of a depth "
      "edge (> 0.5 m) %.4f (%.1f %% of the pixels), elsewhere %.4f.\n",
      static_cast<unsigned long long>(a.seed), frames, static_cast<double>(all_invalid) / all,
      static_cast<double>(edge_invalid) / edge, 100.0 * edge / all,
      static_cast<double>(flat_invalid) / flat);
}

// A branch (capsule) of `diameter` across the view at `range`, vertical or horizontal, before
// a wall 3 m behind it; the fraction of its pixels (ideal depth on the branch) whose sensed
// depth is within max(0.1 m, 5 % of the range) of the ideal.
struct Survival {
  long on = 0, kept = 0, background = 0, invalid = 0;
};

Survival Count(const DepthFrame& sensed, const DepthFrame& ideal, double range) {
  Survival s;
  const double tol = std::max(0.1, 0.05 * range);
  for (std::size_t i = 0; i < ideal.depth_m.size(); ++i) {
    const float z0 = ideal.depth_m[i];
    if (!(z0 > 0.0f && std::abs(z0 - range) < 0.3)) continue;  // a branch pixel
    ++s.on;
    const float z = sensed.depth_m[i];
    if (z > 0.0f && std::abs(z - z0) <= tol) ++s.kept;
    if (z > range + 1.0) ++s.background;
    if (z <= 0.0f) ++s.invalid;
  }
  return s;
}

void Thin(const Args& a) {
  const SensingOptions sensing = LoadSensing(a);
  const DepthCameraOptions camera;
  std::printf(
      "Branch survival: a capsule across the view (vertical and horizontal, 4 m long) "
      "at the range, a wall 1.5 m behind; kept = sensed within max(0.1 m, 5 %%) of the "
      "branch; background = reported at the wall's depth; invalid = 0. Shares of the pixels "
      "the ideal render puts on the branch, %d frames each.\n\n",
      a.frames);
  std::printf(
      "| diameter [cm] | range [m] | width [px] | kept | background | invalid |\n"
      "|---|---|---|---|---|---|\n");
  for (const double d : {0.01, 0.02, 0.03, 0.05}) {
    for (const double z : {1.0, 2.0, 4.0, 6.0, 8.0}) {
      Survival fs;
      for (int i = 0; i < a.frames; ++i) {
        const bool vertical = i % 2 == 0;
        Scene scene;
        scene.SetGroundPlane(false);
        Box wall;
        wall.X_WO.translation() = Eigen::Vector3d(z + 1.5 + 1.0, 0.0, 1.5);
        wall.half_extents_m = Eigen::Vector3d(1.0, 100.0, 100.0);
        scene.AddBox(wall);
        Capsule c;
        const double offset = 0.013 * i;  // sub-pixel placements
        c.a_W = vertical ? Eigen::Vector3d(z, 0.3 * z + offset, -0.5)
                         : Eigen::Vector3d(z, -2.0, 1.5 + 0.1 * z + offset);
        c.b_W = vertical ? Eigen::Vector3d(z, 0.3 * z + offset, 3.5)
                         : Eigen::Vector3d(z, 2.0, 1.5 + 0.1 * z + offset);
        c.radius_m = 0.5 * d;
        scene.AddCapsule(c);
        scene.Commit();
        const DepthFrame ideal = DepthCamera(camera).Render(scene, BodyAt(0.0), 0);
        DepthFrame sensed = ideal;
        StereoDepthModel fast(sensing.depth, sensing.thin_structure, a.seed + i);
        fast.Apply(i, &sensed);
        const Survival f1 = Count(sensed, ideal, z);
        fs.on += f1.on, fs.kept += f1.kept, fs.background += f1.background;
        fs.invalid += f1.invalid;
      }
      if (fs.on == 0) {
        std::printf("| %.0f | %.0f | %.1f | not rendered (between pixel centres) | | |\n", d * 100,
                    z, camera.intrinsics.fx_px * d / z);
        continue;
      }
      const auto pct = [&](long x) { return 100.0 * x / fs.on; };
      std::printf("| %.0f | %.0f | %.1f | %.0f %% | %.0f %% | %.0f %% |\n", d * 100, z,
                  camera.intrinsics.fx_px * d / z, pct(fs.kept), pct(fs.background),
                  pct(fs.invalid));
    }
  }
}

// ---- The fast model against the SGM mode ----------------------------------------------------

// Per-pixel classes of an ideal frame: near a depth edge (a 4-neighbour more than 0.5 m away,
// or within 3 px of one) and on thin structure (a foreground at most kThinPx wide in its row or
// its column: the nearest pixels on both sides that are 0.5 m farther, or without a return,
// lie within kThinPx + 1 of each other).
constexpr int kThinPx = 5;

struct PixelClasses {
  std::vector<std::uint8_t> edge, thin;
};

PixelClasses Classify(const DepthFrame& ideal) {
  const CameraIntrinsics& k = ideal.intrinsics;
  const int W = k.width_px, H = k.height_px;
  PixelClasses c;
  c.edge.assign(ideal.depth_m.size(), 0);
  c.thin.assign(ideal.depth_m.size(), 0);
  const auto far_from = [&](float z0, int u, int v) {
    if (u < 0 || u >= W || v < 0 || v >= H) return false;  // outside: unknown, not background
    const float z = ideal.Depth(u, v);
    return z <= 0.0f || z > z0 + 0.5f;
  };
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const float z0 = ideal.Depth(u, v);
      const float z1 = u + 1 < W ? ideal.Depth(u + 1, v) : z0;
      const float z2 = v + 1 < H ? ideal.Depth(u, v + 1) : z0;
      if (std::abs(z0 - z1) > 0.5f || std::abs(z0 - z2) > 0.5f) {
        for (int dv = -3; dv <= 3; ++dv) {
          for (int du = -3; du <= 3; ++du) {
            const int uu = u + du, vv = v + dv;
            if (uu >= 0 && uu < W && vv >= 0 && vv < H) c.edge[std::size_t(vv) * W + uu] = 1;
          }
        }
      }
      if (z0 <= 0.0f) continue;
      const auto thin_along = [&](int du, int dv) {
        int a = 1, b = 1;
        while (a <= kThinPx && !far_from(z0, u - a * du, v - a * dv)) ++a;
        while (b <= kThinPx && !far_from(z0, u + b * du, v + b * dv)) ++b;
        return a <= kThinPx && b <= kThinPx && a + b - 1 <= kThinPx;
      };
      c.thin[std::size_t(v) * W + u] = thin_along(1, 0) || thin_along(0, 1);
    }
  }
  return c;
}

// Over the pixels of one class with an ideal return: invalid, within 10 cm of the truth
// ("good"), reported 10 cm or more in front of it ("nearer": conservative, e.g. a matcher's
// window fattening a foreground), and 0.5 m or more behind it ("beyond": the background seen
// through a foreground, which hides an obstacle).
struct ClassStats {
  long n = 0, invalid = 0, good = 0, nearer = 0, beyond = 0;
  void Add(float z0, float z) {
    ++n;
    invalid += z <= 0.0f;
    good += z > 0.0f && std::abs(z - z0) <= 0.1f;
    nearer += z > 0.0f && z <= z0 - 0.1f;
    beyond += z > 0.0f && z >= z0 + 0.5f;
  }
  double share(long x) const { return n > 0 ? static_cast<double>(x) / n : NAN; }
};

// The forest statistics cover the near field, ideal depth up to this [m]: at 4 m/s one second
// of flight, and 10 cm is 1.6 σ of Intel's error there (6.3 cm).
constexpr float kForestMaxDepth_m = 4.0f;

struct ForestStats {
  ClassStats all, edge, thin;
};

// The far side of a depth edge: pixels whose ideal depth z0 (0: nothing in range, counted as
// infinitely far) lies more than 1 m behind the nearest foreground z_fg within 3 px, with
// z_fg up to kForestMaxDepth_m. What the sensed depth z makes of them: invalid; right (within
// 0.1 m of z0, or no return where there is none); fattened (within 0.1 m of z_fg or nearer: the
// foreground widened, as a window matcher does); floating (between: a point in the free space
// behind the foreground's edge, where a flying pixel puts one).
struct BackgroundEdgeStats {
  long n = 0, invalid = 0, right = 0, fattened = 0, floating = 0;
  double share(long x) const { return n > 0 ? static_cast<double>(x) / n : NAN; }
};

void AddBackgroundEdges(const DepthFrame& ideal, const DepthFrame& sensed, BackgroundEdgeStats* s) {
  const int W = ideal.intrinsics.width_px, H = ideal.intrinsics.height_px;
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * W + u;
      const float z0 = ideal.depth_m[i];
      float fg = std::numeric_limits<float>::infinity();
      for (int vv = std::max(0, v - 3); vv <= std::min(H - 1, v + 3); ++vv) {
        for (int uu = std::max(0, u - 3); uu <= std::min(W - 1, u + 3); ++uu) {
          const float z = ideal.Depth(uu, vv);
          if (z > 0.0f) fg = std::min(fg, z);
        }
      }
      if (!(fg <= kForestMaxDepth_m) || (z0 > 0.0f && z0 <= fg + 1.0f)) continue;
      const float z = sensed.depth_m[i];
      ++s->n;
      if (z <= 0.0f) {
        (z0 > 0.0f ? s->invalid : s->right) += 1;
      } else if (z0 > 0.0f && std::abs(z - z0) <= 0.1f) {
        ++s->right;
      } else if (z <= fg + 0.1f) {
        ++s->fattened;
      } else if (z0 <= 0.0f || z < z0 - 0.1f) {
        ++s->floating;
      } else {
        ++s->right;  // beyond z0 + 0.1: noise on the background, not in free space
      }
    }
  }
}

void AddForest(const DepthFrame& ideal, const PixelClasses& c, const DepthFrame& sensed,
               ForestStats* s) {
  for (std::size_t i = 0; i < ideal.depth_m.size(); ++i) {
    const float z0 = ideal.depth_m[i];
    if (z0 <= 0.0f || z0 > kForestMaxDepth_m) continue;
    s->all.Add(z0, sensed.depth_m[i]);
    if (c.edge[i]) s->edge.Add(z0, sensed.depth_m[i]);
    if (c.thin[i]) s->thin.Add(z0, sensed.depth_m[i]);
  }
}

void Sgm(const Args& a) {
  const SensingOptions sensing = LoadSensing(a);
  const DepthCameraOptions camera;
  const double f = camera.intrinsics.fx_px, B = sensing.depth.baseline_m;
  const double s = sensing.depth.subpixel_rms_px;
  const int u_min = 10;
  SgmOptions textured = sensing.sgm;
  textured.texture_contrast = 0.5;
  std::printf(
      "Walls facing the camera, region u in [%d, %d), v in [10, %d), %d frames per range, "
      "seed %llu: the fast model and the SGM mode on the same frames (SGM: the projector on a "
      "plain wall, and on a wall with texture_contrast 0.5). RMS over the valid pixels; gross = "
      "|disparity error| > 1 px, a share of the valid.\n\n",
      u_min, camera.intrinsics.width_px - 10, camera.intrinsics.height_px - 10, a.frames,
      static_cast<unsigned long long>(a.seed));
  std::printf(
      "| range [m] | Intel z²s/(fB) [m] | fast RMS [m] | fast invalid | SGM plain RMS [m] | "
      "SGM plain invalid | SGM plain gross | SGM textured RMS [m] | SGM textured invalid | "
      "SGM textured gross |\n|---|---|---|---|---|---|---|---|---|---|\n");
  for (const double z : a.ranges) {
    const Scene wall = Wall(z);
    const DepthCamera cam(camera);
    StereoDepthModel fast(sensing.depth, sensing.thin_structure, a.seed);
    SgmDepthModel plain(sensing.sgm, camera, B, a.seed);
    SgmDepthModel tex(textured, camera, B, a.seed);
    ErrorStats fs, ps, ts;
    fs.fB = ps.fB = ts.fB = f * B;
    for (int i = 0; i < a.frames; ++i) {
      const Eigen::Isometry3d X_WB = BodyAt(0.37 * i);
      const DepthFrame ideal = cam.Render(wall, X_WB, 0);
      DepthFrame sensed = ideal;
      fast.Apply(i, &sensed);
      fs.Add(sensed, ideal, u_min);
      ps.Add(plain.Sense(wall, X_WB, 0, i), ideal, u_min);
      ts.Add(tex.Sense(wall, X_WB, 0, i), ideal, u_min);
    }
    std::printf("| %.0f | %.4f | %.4f | %.4f | %.4f | %.4f | %.4f | %.4f | %.4f | %.4f |\n", z,
                z * z * s / (f * B), fs.rms(), fs.invalid(), ps.rms(), ps.invalid(),
                ps.gross_fraction(), ts.rms(), ts.invalid(), ts.gross_fraction());
  }

  // Forest frames (ρ = 0.1, 2 branches per trunk) along the pairs, as in `planar`.
  SceneOptions options;
  options.forest.density_per_m2 = 0.1;
  options.forest.branches.per_trunk = 2.0;
  const SceneInstance forest = MakeScene("forest", options, a.seed);
  const DepthCamera cam(camera);
  StereoDepthModel fast(sensing.depth, sensing.thin_structure, a.seed);
  SgmDepthModel sgm(sensing.sgm, camera, B, a.seed);
  SgmDepthModel sgm_tex(textured, camera, B, a.seed);
  ForestStats fs, ss, ts;
  BackgroundEdgeStats fb, sb, tb;
  int frames = 0;
  for (const StartGoalPair& p : forest.pairs) {
    const Eigen::Vector3d to_goal = p.goal_W - p.start_W;
    for (double x = 0.0; x < 60.0 && frames < 2 * a.frames; x += 7.0) {
      Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
      X_WB.translation() = p.start_W + x * to_goal.normalized();
      X_WB.linear() =
          Eigen::AngleAxisd(std::atan2(to_goal.y(), to_goal.x()), Eigen::Vector3d::UnitZ())
              .toRotationMatrix();
      if (forest.scene.DistanceToSurface(X_WB.translation()) < 0.5) continue;
      const DepthFrame ideal = cam.Render(forest.scene, X_WB, 0);
      const PixelClasses c = Classify(ideal);
      DepthFrame sensed = ideal;
      fast.Apply(frames, &sensed);
      const DepthFrame sensed_sgm = sgm.Sense(forest.scene, X_WB, 0, frames);
      const DepthFrame sensed_tex = sgm_tex.Sense(forest.scene, X_WB, 0, frames);
      AddForest(ideal, c, sensed, &fs);
      AddForest(ideal, c, sensed_sgm, &ss);
      AddForest(ideal, c, sensed_tex, &ts);
      AddBackgroundEdges(ideal, sensed, &fb);
      AddBackgroundEdges(ideal, sensed_sgm, &sb);
      AddBackgroundEdges(ideal, sensed_tex, &tb);
      ++frames;
    }
  }
  std::printf(
      "\nForest (density 0.1, 2 branches per trunk, seed %llu), %d frames, the pixels with an "
      "ideal return up to %.0f m; edge: within 3 px of a depth jump > 0.5 m; thin: a foreground "
      "at most %d px wide in its row or column. good = valid and within 0.1 m of the truth; "
      "nearer = 0.1 m or more in front of it; beyond = 0.5 m or more behind it.\n\n",
      static_cast<unsigned long long>(a.seed), frames, kForestMaxDepth_m, kThinPx);
  std::printf(
      "| pixels | count (share) | model | invalid | good | nearer | beyond |\n"
      "|---|---|---|---|---|---|---|\n");
  bool kinder_than_plain = false, kinder_than_textured = false;
  for (int cls = 0; cls < 3; ++cls) {
    const char* name = cls == 0 ? "all" : cls == 1 ? "edge" : "thin";
    const auto pick = [&](const ForestStats& x) -> const ClassStats& {
      return cls == 0 ? x.all : cls == 1 ? x.edge : x.thin;
    };
    const double share = static_cast<double>(pick(fs).n) / fs.all.n;
    for (int m = 0; m < 3; ++m) {
      const ClassStats& c = pick(m == 0 ? fs : m == 1 ? ss : ts);
      const char* model = m == 0 ? "fast" : m == 1 ? "SGM plain" : "SGM textured";
      std::printf("| %s | %ld (%.3f) | %s | %.3f | %.3f | %.3f | %.3f |\n", name, pick(fs).n, share,
                  model, c.share(c.invalid), c.share(c.good), c.share(c.nearer), c.share(c.beyond));
    }
    // The criterion: the fast model keeps no more thin structure than SGM (good share), and
    // hides no fewer obstacles behind edges and thin structure (beyond share), each within
    // 0.05. (At edges the good share is not compared: SGM's fattened foregrounds are reported
    // nearer, which loses good pixels on the conservative side.)
    if (cls > 0) {
      const ClassStats& f = pick(fs);
      for (int m = 1; m < 3; ++m) {
        const ClassStats& g = pick(m == 1 ? ss : ts);
        bool& kinder = m == 1 ? kinder_than_plain : kinder_than_textured;
        kinder = kinder || f.share(f.beyond) < g.share(g.beyond) - 0.05;
        if (cls == 2) kinder = kinder || f.share(f.good) > g.share(g.good) + 0.05;
      }
    }
  }
  std::printf(
      "\nThe far side of depth edges in the same frames: pixels whose ideal depth lies more "
      "than 1 m behind the nearest foreground within 3 px (that foreground up to %.0f m; no "
      "return counts as infinitely far). right = within 0.1 m of the truth (or no return where "
      "there is none); fattened = at the foreground's depth or nearer (within 0.1 m); floating "
      "= between the two, a point in the free space behind the edge (a flying pixel).\n\n"
      "| model | pixels | invalid | right | fattened | floating |\n|---|---|---|---|---|---|\n",
      kForestMaxDepth_m);
  for (int m = 0; m < 3; ++m) {
    const BackgroundEdgeStats& b = m == 0 ? fb : m == 1 ? sb : tb;
    std::printf("| %s | %ld | %.3f | %.3f | %.3f | %.3f |\n",
                m == 0   ? "fast"
                : m == 1 ? "SGM plain"
                         : "SGM textured",
                b.n, b.share(b.invalid), b.share(b.right), b.share(b.fattened),
                b.share(b.floating));
  }
  std::printf(
      "\nCriterion (docs/sensing.md): on thin pixels the fast model's good share exceeds SGM's "
      "by at most 0.05, and on edge and thin pixels its beyond share falls short of SGM's by "
      "at most 0.05: against SGM plain %s, against SGM textured %s.\n",
      kinder_than_plain ? "VIOLATED (the fast model is kinder)" : "met",
      kinder_than_textured ? "VIOLATED (the fast model is kinder)" : "met");
}

int Main(int argc, char** argv) {
  Args a;
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: sensing_measure planar|thin|sgm [--frames N] [--config FILE] "
                 "[--seed S] [--ranges a,b,c]\n");
    return 2;
  }
  a.mode = argv[1];
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string key = argv[i], value = argv[i + 1];
    if (key == "--frames")
      a.frames = std::stoi(value);
    else if (key == "--config")
      a.config = value;
    else if (key == "--seed")
      a.seed = std::stoull(value);
    else if (key == "--ranges") {
      a.ranges.clear();
      for (std::size_t p = 0; p < value.size();) {
        const std::size_t c = value.find(',', p);
        a.ranges.push_back(std::stod(value.substr(p, c - p)));
        p = c == std::string::npos ? value.size() : c + 1;
      }
    } else
      throw InputError("sensing_measure: unknown option " + key);
  }
  if (a.mode == "planar")
    Planar(a);
  else if (a.mode == "thin")
    Thin(a);
  else if (a.mode == "sgm")
    Sgm(a);
  else
    throw InputError("sensing_measure: unknown mode " + a.mode);
  return 0;
}

}  // namespace
}  // namespace arcnav

int main(int argc, char** argv) {
  try {
    return arcnav::Main(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sensing_measure: %s\n", e.what());
    return 1;
  }
}
