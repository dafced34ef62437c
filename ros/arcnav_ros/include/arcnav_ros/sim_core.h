#pragma once
// arcnav's simulator for arcnav_sim_bridge: the Simulator of the trial runner (sim/simulator.h,
// built from the same FlightRequest as `arcnav fly` and campaigns), behind a header that also
// compiles as C++17 (ROS 1 message headers; see node_config.h). Stepped one physics tick at a
// time, like the trial runner; the bridge gets the reference from arcnav_node over ROS instead
// of from an in-process planner.

#include <cstdint>
#include <memory>
#include <string>

#include <Eigen/Geometry>

#include "arcnav/common/flat_state.h"
#include "arcnav/common/odometry.h"
#include "arcnav/common/time.h"
#include "arcnav/perception/depth_frame.h"
#include "arcnav/sim/flight_request.h"

namespace arcnav::ros_logic {

class SimCore {
 public:
  /// The flight `request` (the one request type of `arcnav fly` and campaigns) with its
  /// configuration document read from `config_path` ("" = defaults; the `ros` section is the
  /// node's and ignored). `density_given` false: the document's scene.forest.density_per_m2 if
  /// it sets one; `sensing_given` false: the document's sensing.mode if it sets one (else
  /// ideal). Throws InputError on a bad request or configuration (naming the key / parameter).
  SimCore(FlightRequest request, const std::string& config_path, bool density_given,
          bool sensing_given);
  ~SimCore();

  TimeNs t_ns() const;
  TimeNs control_period_ns() const;
  double time_limit_s() const;  ///< the trial's time limit for this pair
  Eigen::Vector3d start_W() const;
  double start_yaw_rad() const;
  Eigen::Vector3d goal_W() const;
  std::string description() const;

  bool FrameDue() const;
  DepthFrame RenderFrame();  ///< the camera's frame now (advances the camera clock)
  bool ControlDue() const;
  /// The odometry a planner gets now: the true state stamped t_ns() with ideal sensing, the
  /// estimate (drifting, latency_s old and stamped then) with realistic sensing.
  Odometry CurrentOdometry() const;
  Odometry TrueOdometry() const;  ///< the true state, stamped t_ns() (sim/ground_truth)
  /// One physics tick (at a control tick the controller tracks `reference`).
  void Step(const FlatState& reference);
  /// "" while flying, else "success", "collision" or "timeout".
  std::string outcome() const;
  /// One line of the flight's metrics (flight time, path, speeds, clearance, failure mode).
  std::string Summary() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace arcnav::ros_logic
