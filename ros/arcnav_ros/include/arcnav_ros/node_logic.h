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

#include <algorithm>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "arcnav/common/flat_state.h"
#include "arcnav/common/odometry.h"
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
  /// How far a step of the ROS clock between two reference ticks may differ from the time
  /// that really passed before it counts as a jump [s]. In real time the step is compared with
  /// the steady clock (an NTP step, a clock set by hand); in sim time, where no independent
  /// clock exists, with the nominal tick (a step longer than tick + this is a jump). Below 1 s
  /// on purpose: a forward jump of 0.5 s at 3 m/s would move the reference 1.5 m along the
  /// path in one tick. Undetected, a jump moves it at most this times the speed (0.15 m).
  double time_jump_tolerance_s = 0.05;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("odometry_timeout_s", &odometry_timeout_s);
    a->Visit("depth_timeout_s", &depth_timeout_s);
    a->Visit("bad_input_hold_s", &bad_input_hold_s);
    a->Visit("time_jump_hold_s", &time_jump_hold_s);
    a->Visit("time_jump_tolerance_s", &time_jump_tolerance_s);
  }
  /// Throws InputError naming the key (non-positive values).
  void Validate(const std::string& path = "ros.watchdog") const;
};

/// Decides, from the stamps of the newest inputs on the planner clock, whether planning may
/// run. A message's freshness is its stamp, but never later than the time it arrived: a stamp
/// in the future (a sender whose clock is ahead) counts as received now, so staleness is still
/// detected once messages stop.
class Watchdog {
 public:
  explicit Watchdog(const WatchdogOptions& options = {});
  /// Odometry stamped `stamp_ns` arrived at `now_ns`.
  void OdometryReceived(TimeNs stamp_ns, TimeNs now_ns) {
    last_odometry_ns_ = std::min(stamp_ns, now_ns);
  }
  /// A depth frame stamped `stamp_ns` arrived at `now_ns`.
  void DepthReceived(TimeNs stamp_ns, TimeNs now_ns) {
    last_depth_ns_ = std::min(stamp_ns, now_ns);
  }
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
/// a monotonic planner clock. Within normal steps planner = ros + offset; a jump changes the
/// offset so that the planner clock advances by nominal_step_s only, and is reported. A jump
/// is a step backwards, a step forwards by more than max_forward_step_s (a stall that long is a
/// fault whatever its cause), and a step that disagrees with the time that really passed by
/// more than jump_tolerance_s: with a steady clock (real time), |ROS step - steady step|;
/// without one (sim time), a step longer than nominal_step_s + jump_tolerance_s. So a late
/// tick in real time (both clocks agree) is no jump, and a 0.5 s step of the ROS clock is.
class MonotonicClock {
 public:
  MonotonicClock(double nominal_step_s, double max_forward_step_s, double jump_tolerance_s);
  struct Tick {
    TimeNs planner_ns = 0;
    bool jumped = false;
    double jump_s = 0.0;         ///< ros step that was absorbed (negative: backwards)
    double steady_step_s = 0.0;  ///< the steady clock's step (0 without one)
  };
  /// Advances to ROS time `ros_ns`; `steady_ns` is a steady (never stepped) clock read at the
  /// same moment, or nullopt when the ROS clock is simulated.
  Tick Advance(TimeNs ros_ns, std::optional<TimeNs> steady_ns = std::nullopt);
  /// A message stamp on the planner clock (same offset as the last Advance).
  TimeNs ToPlanner(TimeNs ros_ns) const { return ros_ns + offset_ns_; }
  TimeNs ToRos(TimeNs planner_ns) const { return planner_ns - offset_ns_; }
  bool started() const { return last_ros_ns_.has_value(); }

 private:
  TimeNs nominal_ns_, max_forward_ns_, tolerance_ns_;
  TimeNs offset_ns_ = 0;
  std::optional<TimeNs> last_ros_ns_, last_steady_ns_;
  TimeNs last_planner_ns_ = 0;
};

/// The fields of a nav_msgs/Odometry the node reads, as received (no ROS types here).
struct OdometryView {
  std::string frame_id;                            ///< header.frame_id
  std::string child_frame_id;                      ///< child_frame_id
  TimeNs stamp_ns = 0;                             ///< header.stamp, on the planner clock
  Eigen::Vector3d p_WB = Eigen::Vector3d::Zero();  ///< pose.pose.position
  /// pose.pose.orientation as received (not normalised).
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v = Eigen::Vector3d::Zero();    ///< twist.twist.linear
  Eigen::Vector3d w_B = Eigen::Vector3d::Zero();  ///< twist.twist.angular
};

/// What an odometry message must satisfy (docs/ros.md "Safety behaviour"). The two
/// tolerances are `ros.odometry` keys; the frames and the twist's frame are the node's
/// parameters (~world_frame, ~odometry_child_frame, ~velocity_in_body).
struct OdometryCheckOptions {
  /// Largest accepted |‖q‖ - 1| of the orientation quaternion. A publisher normalises its
  /// quaternion to ~1e-7 even through float32 (MAVROS), and "0.707, 0.707" typed by hand is
  /// 1.5e-4 off; 1e-3 rejects anything else (a zero quaternion of an unset message, a
  /// publisher that writes something other than a rotation) rather than guessing what it
  /// meant. Within the tolerance the quaternion is normalised.
  double quaternion_norm_tolerance = 1e-3;
  /// Largest accepted lead of a stamp over the node's clock [s]. More is a sender whose clock
  /// is not the node's (or a bad stamp): rejected, since it would stand in the odometry buffer
  /// ahead of every honest message. Within it, the watchdog takes the arrival time (Watchdog).
  /// 50 ms covers the order in which the sim clock and a message arrive (up to two 10 ms ticks)
  /// and chrony-synchronised computers (< 1 ms).
  double max_future_stamp_s = 0.05;
  /// header.frame_id must equal this (~world_frame).
  std::string world_frame = "world";
  /// child_frame_id must equal this (~odometry_child_frame, default ~body_frame). VINS-Fusion
  /// publishes "world" there, with its twist in the world frame.
  std::string child_frame = "base_link";
  /// The twist is in the child (body) frame (REP-105), else in the world frame.
  bool velocity_in_body = true;

  template <typename Archive>
  void Serialize(Archive* a) {
    a->Visit("quaternion_norm_tolerance", &quaternion_norm_tolerance);
    a->Visit("max_future_stamp_s", &max_future_stamp_s);
  }
  /// Throws InputError naming the key: tolerances in (0, 0.1] and [0, 1]; frames non-empty; a
  /// child frame equal to the world frame with velocity_in_body (the twist is in the child
  /// frame, REP-105, so it would be read in the wrong frame).
  void Validate(const std::string& path = "ros.odometry") const;
};

/// Why an odometry message was rejected.
enum class OdometryFault {
  kNone,
  kWrongFrame,       ///< header.frame_id is not the world frame
  kWrongChildFrame,  ///< child_frame_id is not the configured body frame
  kNonFinite,        ///< a NaN or inf in position, orientation or twist
  kQuaternionNorm,   ///< |‖q‖ - 1| beyond quaternion_norm_tolerance
  kFutureStamp,      ///< stamped more than max_future_stamp_s after the node's clock
  kStampBackwards,   ///< stamped before the newest accepted message
};
const char* ToString(OdometryFault fault);

/// An accepted sample, or why the message was rejected.
struct CheckedOdometry {
  std::optional<Odometry> odometry;  ///< q_WB normalised, v_WB in the world frame
  OdometryFault fault = OdometryFault::kNone;
  std::string error;  ///< names the field, its value and what was expected; empty if accepted
};

/// Checks an odometry message arriving at `now_ns` (planner clock) after `newest` (the newest
/// accepted sample, or null), in this order: frame, child frame, finite values, quaternion
/// norm, future stamp, stamp before the newest (equal stamps pass). Never throws.
CheckedOdometry CheckOdometry(const OdometryView& message, const OdometryCheckOptions& options,
                              TimeNs now_ns, const Odometry* newest);

/// Rate limit for warnings that differ by kind: each kind is let through at most once per
/// period, and counts what it held back, so one bad input does not hide another and the log
/// still says how often each happened. Times are a steady clock's (not the ROS clock's).
class LogThrottle {
 public:
  explicit LogThrottle(double period_s = 1.0) : period_ns_(FromSeconds(period_s)) {}
  /// True when `kind` may be logged at `now_ns`; then `*suppressed` (if given) is the number of
  /// messages of this kind held back since it was last let through.
  bool Allow(const std::string& kind, TimeNs now_ns, int* suppressed = nullptr);

 private:
  struct Entry {
    TimeNs last_ns;
    int suppressed;
  };
  TimeNs period_ns_;
  std::vector<std::pair<std::string, Entry>> kinds_;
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
