#pragma once
// The parts of arcnav_node and arcnav_sim_bridge that need arcnav's C++20 headers (YAML option
// loading, the Forward-Arc planner's round details, the simulator), behind a header that also
// compiles as C++17: ROS 1's generated message headers use std::allocator<void>::rebind, which
// C++20 removed, so the ROS translation units are C++17 (docs/ros.md).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>
#include <Eigen/Geometry>

#include "arcnav/common/flat_state.h"
#include "arcnav/common/time.h"
#include "arcnav/perception/depth_frame.h"
#include "arcnav/planning/planner.h"
#include "arcnav_ros/node_logic.h"

namespace arcnav::ros_logic {

/// What arcnav_node reads from its configuration document (the format of `arcnav fly
/// --config`, plus a `ros` section with `watchdog`).
struct NodeConfig {
  Eigen::Vector3d p_BC_m = Eigen::Vector3d::Zero();      ///< camera.p_BC_m
  Eigen::Vector3d rpy_BM_rad = Eigen::Vector3d::Zero();  ///< camera.rpy_BM_rad
  double min_range_m = 0.4;                              ///< camera.intrinsics.min_range_m
  double max_range_m = 10.0;                             ///< camera.intrinsics.max_range_m
  double controller_rate_hz = 100.0;                     ///< vehicle.controller.outer_rate_hz
  WatchdogOptions watchdog;                              ///< ros.watchdog
  YAML::Node planner_section;                            ///< the planner's section (may be null)
};

/// Loads `path` ("" = built-in defaults) for planner `planner`. Throws InputError naming the key.
NodeConfig LoadNodeConfig(const std::string& path, const std::string& planner);

/// X_BC from the simulator's mount convention (DepthCameraOptions::X_BC).
Eigen::Isometry3d CameraExtrinsics(const Eigen::Vector3d& p_BC_m,
                                   const Eigen::Vector3d& rpy_BM_rad);

/// Builds the planner (MakePlanner). For forward_arc with `keep_details`, per-primitive round
/// records are kept so that LibraryStrips can draw them.
std::unique_ptr<Planner> BuildPlanner(const std::string& name, const YAML::Node& section,
                                      double speed_mps, std::uint64_t seed, bool keep_details);

/// One primitive of the last planning round, for markers (the paper's colours).
struct LibraryStrip {
  enum Kind { kInfeasible, kFeasible, kChosen, kChosenStop } kind = kInfeasible;
  std::vector<Eigen::Vector3d> points_W;
};

/// The last round's primitives of a Forward-Arc planner (empty for other planners), each
/// sampled at `samples` + 1 points.
std::vector<LibraryStrip> LibraryStrips(const Planner& planner, int samples);

/// arcnav's simulator for the bridge: scene, depth camera, quadrotor and cascaded controller of
/// the trial runner (sim/trial.h), stepped one control period at a time.
struct SimRequest {
  std::string config_path;  ///< "" = defaults; the `ros` section is ignored
  std::string scene = "forest";
  double density_per_m2 = 0.05;
  int pair = 0;
  std::uint64_t seed = 1;
  double speed_mps = 3.0;
};

class SimCore {
 public:
  /// Throws InputError on a bad request or configuration.
  explicit SimCore(const SimRequest& request);
  ~SimCore();

  TimeNs t_ns() const;
  TimeNs control_period_ns() const;
  double camera_rate_hz() const;
  double time_limit_s() const;  ///< the trial's time limit for this pair
  Eigen::Vector3d start_W() const;
  double start_yaw_rad() const;
  Eigen::Vector3d goal_W() const;
  std::string description() const;

  Odometry CurrentOdometry() const;  ///< exact state, stamped t_ns()
  DepthFrame Render() const;         ///< the camera's frame at t_ns()
  /// Runs the outer loop on `reference`, then physics for one control period. Returns "" while
  /// flying, else "success", "collision" or "diverged".
  std::string Step(const FlatState& reference);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace arcnav::ros_logic
