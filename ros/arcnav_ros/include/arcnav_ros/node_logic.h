#pragma once
// The ROS-independent logic of arcnav_node (docs/ros.md): turning a depth image into a
// DepthFrame with every encoding and size check, the data watchdog, the monotonic planner
// clock that absorbs time jumps, the odometry buffer that poses the camera, and the guard that
// keeps every published reference finite. No ROS types here, so GoogleTest covers it without
// a roscore.
//
// Safety policy (README "Flying arcnav on a vehicle"): whenever the watchdog reports anything
// but kOk the node stops calling Plan(), so the planner's committed schedule — which always
// ends at rest in space verified free (DESIGN §4) — runs out: that is "the committed stop".

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "arcnav/common/flat_state.h"
#include "arcnav/common/time.h"
#include "arcnav/perception/depth_frame.h"
#include "arcnav/planning/planner.h"

namespace arcnav::ros_logic {

/// Why the node is (or is not) planning. Published as the reference's `status` string.
enum class NodeStatus {
  kOk,               ///< all inputs fresh: planning
  kWaitingOdometry,  ///< no odometry yet: hover reference not yet defined, nothing published
  kWaitingGoal,      ///< no goal yet: the hover stands
  kWaitingDepth,     ///< no depth frame yet: the hover stands
  kStaleOdometry,    ///< odometry older than its limit: committed stop
  kStaleDepth,       ///< depth older than its limit: committed stop
  kTimeJump,         ///< the clock jumped: committed stop for the hold time
  kBadInput,         ///< a malformed message was rejected recently: committed stop
  kPlannerError,     ///< the planner threw (malformed input it detected): committed stop
};
const char* ToString(NodeStatus status);

/// Raw image fields, as in sensor_msgs/Image.
struct ImageView {
  std::string encoding;
  int width = 0;
  int height = 0;
  std::uint32_t step_bytes = 0;
  bool is_bigendian = false;
  const std::uint8_t* data = nullptr;
  std::size_t data_bytes = 0;
};

/// Raw calibration fields, as in sensor_msgs/CameraInfo (K row-major).
struct CameraInfoView {
  int width = 0;
  int height = 0;
  double K[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
};

/// Result of a conversion: a frame, or why the image was rejected.
struct ConvertedFrame {
  std::optional<DepthFrame> frame;
  std::string error;  ///< empty on success
};

/// Converts a depth image: "16UC1"/"mono16" in millimetres or "32FC1" in metres (the
/// RealSense and simulator encodings). Checks: known encoding; positive size equal to the
/// CameraInfo's; step >= width · pixel size; data holds step · height bytes; finite positive
/// focal lengths and principal point; finite rigid X_WC. Byte order is swapped when the
/// image's differs from the host's. Depths outside [min_range_m, max_range_m] become "no
/// return". Never throws: a rejected image gives `error`.
ConvertedFrame ConvertDepthImage(const ImageView& image, const CameraInfoView& info,
                                 double min_range_m, double max_range_m,
                                 const Eigen::Isometry3d& X_WC, TimeNs stamp_ns);

/// Limits of the watchdog. Defaults suit a 30 Hz camera and 100+ Hz odometry.
struct WatchdogOptions {
  double odometry_timeout_s = 0.1;  ///< newest odometry older than this -> stale
  double depth_timeout_s = 0.5;     ///< newest depth frame older than this -> stale
  double bad_input_hold_s = 0.5;    ///< after a rejected message, no planning for this long
  double time_jump_hold_s = 1.0;    ///< after a clock jump, no planning for this long

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("odometry_timeout_s", &odometry_timeout_s);
    a->Visit("depth_timeout_s", &depth_timeout_s);
    a->Visit("bad_input_hold_s", &bad_input_hold_s);
    a->Visit("time_jump_hold_s", &time_jump_hold_s);
  }
  /// Throws InputError naming the key (non-positive values).
  void Validate(const std::string& path = "ros.watchdog") const;
};

/// Decides, from the stamps of the newest inputs on the planner clock, whether planning may
/// run. Stamps are compared with `now`; a stamp in the future counts as fresh.
class Watchdog {
 public:
  explicit Watchdog(const WatchdogOptions& options = {});
  void OdometryReceived(TimeNs stamp_ns) { last_odometry_ns_ = stamp_ns; }
  void DepthReceived(TimeNs stamp_ns) { last_depth_ns_ = stamp_ns; }
  void GoalReceived() { have_goal_ = true; }
  /// A message was rejected at `now`: hold for bad_input_hold_s.
  void BadInput(TimeNs now_ns) {
    bad_input_until_ns_ = now_ns + FromSeconds(options_.bad_input_hold_s);
  }
  /// The planner threw at `now`: hold like BadInput.
  void PlannerError(TimeNs now_ns) {
    planner_error_until_ns_ = now_ns + FromSeconds(options_.bad_input_hold_s);
  }
  /// The clock jumped at `now` (planner clock): hold for time_jump_hold_s.
  void TimeJump(TimeNs now_ns) {
    time_jump_until_ns_ = now_ns + FromSeconds(options_.time_jump_hold_s);
  }
  /// The status at `now`, in priority order: waiting for odometry, time jump, stale odometry,
  /// planner error, bad input, waiting for goal, waiting for depth, stale depth, ok.
  NodeStatus Check(TimeNs now_ns) const;
  const WatchdogOptions& options() const { return options_; }

 private:
  WatchdogOptions options_;
  std::optional<TimeNs> last_odometry_ns_, last_depth_ns_;
  bool have_goal_ = false;
  TimeNs bad_input_until_ns_ = INT64_MIN, planner_error_until_ns_ = INT64_MIN,
         time_jump_until_ns_ = INT64_MIN;
};

/// Maps the ROS clock (which may jump: sim time restarting, a bag looping, an NTP step) onto
/// a monotonic planner clock. Within normal steps planner = ros + offset; a step backwards, or
/// forwards by more than max_forward_step_s, changes the offset so that the planner clock
/// advances by nominal_step_s only, and reports the jump.
class MonotonicClock {
 public:
  MonotonicClock(double nominal_step_s, double max_forward_step_s);
  struct Tick {
    TimeNs planner_ns = 0;
    bool jumped = false;
    double jump_s = 0.0;  ///< ros step that was absorbed (negative: backwards)
  };
  /// Advances to ROS time `ros_ns`.
  Tick Advance(TimeNs ros_ns);
  /// A message stamp on the planner clock (same offset as the last Advance).
  TimeNs ToPlanner(TimeNs ros_ns) const { return ros_ns + offset_ns_; }
  TimeNs ToRos(TimeNs planner_ns) const { return planner_ns - offset_ns_; }
  bool started() const { return last_ros_ns_.has_value(); }

 private:
  TimeNs nominal_ns_, max_forward_ns_;
  TimeNs offset_ns_ = 0;
  std::optional<TimeNs> last_ros_ns_;
  TimeNs last_planner_ns_ = 0;
};

/// The last second of odometry, for posing depth frames at their own stamps.
class OdometryBuffer {
 public:
  explicit OdometryBuffer(double span_s = 1.0, double max_extrapolation_s = 0.05)
      : span_ns_(FromSeconds(span_s)), max_extrapolation_ns_(FromSeconds(max_extrapolation_s)) {}
  /// Adds a sample; samples older than the newest are ignored (returns false).
  bool Add(const Odometry& odometry);
  /// Pose of B in W at `t_ns`: interpolated (linear / slerp) between samples, or the nearest
  /// end sample when within max_extrapolation_s of it; nullopt otherwise.
  std::optional<Eigen::Isometry3d> PoseAt(TimeNs t_ns) const;
  const Odometry* newest() const { return samples_.empty() ? nullptr : &samples_.back(); }
  void Clear() { samples_.clear(); }

 private:
  TimeNs span_ns_, max_extrapolation_ns_;
  std::deque<Odometry> samples_;
};

/// Keeps every published reference finite: a non-finite reference is replaced by a hover at
/// the last finite one's position and yaw (and counted).
class ReferenceGuard {
 public:
  FlatState Filter(const FlatState& reference);
  int rejected() const { return rejected_; }
  const std::optional<FlatState>& last() const { return last_; }

 private:
  std::optional<FlatState> last_;
  int rejected_ = 0;
};

/// Yaw of a body quaternion (FLU in ENU) about W z [rad].
double YawOf(const Eigen::Quaterniond& q_WB);

/// Samples a committed reference for a nav_msgs/Path: from t0 over horizon_s every step_s,
/// stopping early once it is at rest (all non-finite samples dropped).
std::vector<FlatState> SampleSchedule(const Planner& planner, TimeNs t0_ns, double horizon_s,
                                      double step_s);

}  // namespace arcnav::ros_logic
