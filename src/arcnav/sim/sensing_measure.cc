// sensing_measure: the numbers of docs/sensing.md, from the fast stereo model (sim/sensing.h).
//
//   sensing_measure planar [--frames 20]     RMS depth error and invalid fraction of a wall
//                                            facing the camera at 1, 2, 4, 6, 8 m, against
//                                            Intel's z² s / (f B); then the invalid fraction
//                                            of forest frames, near depth edges and elsewhere
//   sensing_measure thin [--frames 4]        survival of branches (capsules) of 1–5 cm at
//                                            1–8 m before a wall
// Options: --config FILE (a sensing: section for the model's parameters), --seed S,
// --ranges a,b,c. Prints markdown tables; single-threaded.

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "arcnav/common/check.h"
#include "arcnav/common/yaml_archive.h"
#include "arcnav/scene/depth_camera.h"
#include "arcnav/scene/scene_registry.h"
#include "arcnav/sim/sensing.h"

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

int Main(int argc, char** argv) {
  Args a;
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: sensing_measure planar|thin [--frames N] [--config FILE] "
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
