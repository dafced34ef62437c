#pragma once
// What arcnav_node needs from arcnav beyond node_logic.h: its configuration document, the
// planner built from it, and the last round's candidates for markers. Links the planners and
// the depth camera's description only: no simulator, scene, Embree or Assimp code (a test
// checks the node binary). Behind a header that also compiles as C++17: ROS 1's generated
// message headers use std::allocator<void>::rebind, which C++20 removed, so the ROS
// translation units are C++17 (docs/ros.md).

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>
#include <Eigen/Geometry>

#include "arcnav/planning/planner.h"
#include "arcnav_ros/node_logic.h"

namespace arcnav::ros_logic {

/// What arcnav_node reads from its configuration document: the format of `arcnav fly
/// --config` (sections camera, vehicle and the planners'; trial, scene and sensing are the
/// simulator's and ignored here, so that one file serves the bridge and the node), plus a `ros`
/// section with `watchdog` and `odometry`. Unknown sections and keys are errors naming the key.
struct NodeConfig {
  Eigen::Vector3d p_BC_m = Eigen::Vector3d::Zero();      ///< camera.p_BC_m
  Eigen::Vector3d rpy_BM_rad = Eigen::Vector3d::Zero();  ///< camera.rpy_BM_rad
  double min_range_m = 0.4;                              ///< camera.intrinsics.min_range_m
  double max_range_m = 10.0;                             ///< camera.intrinsics.max_range_m
  double controller_rate_hz = 100.0;                     ///< vehicle.controller.outer_rate_hz
  double vehicle_radius_m = 0.3;                         ///< vehicle.radius_m
  WatchdogOptions watchdog;                              ///< ros.watchdog
  /// ros.odometry (its two tolerances; the frames are the node's parameters).
  OdometryCheckOptions odometry;
  YAML::Node planner_section;  ///< the planner's section (may be null)
  std::string planner;         ///< its name
};

/// Loads `path` ("" = built-in defaults) for planner `planner`. Throws InputError naming the key.
NodeConfig LoadNodeConfig(const std::string& path, const std::string& planner);

/// X_BC from the mount convention of the `camera` section (DepthCameraOptions::X_BC).
Eigen::Isometry3d CameraExtrinsics(const Eigen::Vector3d& p_BC_m,
                                   const Eigen::Vector3d& rpy_BM_rad);

/// The cruise speed the node flies: `speed_param` (~speed_mps) when given, else the planner
/// section's speed key when it sets one, else 3 m/s. Both given and different: the planner
/// build reports the conflict.
double NodeSpeed(const NodeConfig& config, std::optional<double> speed_param);

/// Builds the configured planner at `speed_mps` with random streams seeded by `seed`; with
/// `keep_details` its rounds keep their candidates (for LibraryStrips).
std::unique_ptr<Planner> BuildPlanner(const NodeConfig& config, double speed_mps,
                                      std::uint64_t seed, bool keep_details);

/// The planner's section as BuildPlanner flies it: every key with its value, defaults
/// included (ResolvePlannerSection), for the node's start-up log and the tests.
YAML::Node ResolvedPlannerSection(const NodeConfig& config, double speed_mps, std::uint64_t seed);

/// One candidate of the last planning round, for markers (the paper's colours).
struct LibraryStrip {
  enum Kind { kInfeasible, kFeasible, kChosen, kChosenStop } kind = kInfeasible;
  std::vector<Eigen::Vector3d> points_W;
};

/// The last round's candidates (planner.last_round(); empty unless details are kept), each
/// sampled at `samples` + 1 points.
std::vector<LibraryStrip> LibraryStrips(const Planner& planner, int samples);

}  // namespace arcnav::ros_logic
