// arcnav_node: one arcnav planner on a vehicle (docs/ros.md, README "Flying arcnav on a
// vehicle (ROS 1)"). Depth image + camera info + odometry + goal in; the committed reference at
// the controller's rate, the committed schedule as a path and the primitive library as
// markers out. Whenever an input is missing, stale, malformed or the clock jumps, no new plan
// is committed, so the planner's committed schedule runs out into its verified stop.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include "arcnav/common/check.h"
#include "arcnav_ros/Reference.h"
#include "arcnav_ros/node_config.h"
#include "arcnav_ros/node_logic.h"

namespace arcnav {
namespace {

using ros_logic::NodeStatus;

TimeNs ToNs(const ros::Time& t) { return static_cast<TimeNs>(t.toNSec()); }

std::vector<double> GetVector(ros::NodeHandle& pnh, const std::string& key,
                              const Eigen::Vector3d& fallback) {
  std::vector<double> v;
  if (!pnh.getParam(key, v)) return {fallback.x(), fallback.y(), fallback.z()};
  if (v.size() != 3) throw InputError("~" + key + ": expected 3 numbers");
  return v;
}

class ArcnavNode {
 public:
  ArcnavNode(ros::NodeHandle nh, ros::NodeHandle pnh) : nh_(nh), pnh_(pnh) {
    std::string config_path;
    pnh_.param<std::string>("config", config_path, "");
    pnh_.param<std::string>("planner", planner_name_, "forward_arc");
    std::optional<double> speed_param;
    if (double v = 0.0; pnh_.getParam("speed_mps", v)) speed_param = v;
    int seed = 1;
    pnh_.param("seed", seed, 1);
    if (seed < 0) throw InputError("~seed: must be >= 0, got " + std::to_string(seed));
    pnh_.param<std::string>("world_frame", world_frame_, "world");
    pnh_.param<std::string>("body_frame", body_frame_, "base_link");
    pnh_.param("use_tf", use_tf_, false);
    pnh_.param("velocity_in_body", velocity_in_body_, true);
    pnh_.param("path_horizon_s", path_horizon_s_, 6.0);
    pnh_.param("publish_markers", publish_markers_, true);

    const ros_logic::NodeConfig config = ros_logic::LoadNodeConfig(config_path, planner_name_);
    ros_logic::WatchdogOptions wd = config.watchdog;
    pnh_.param("odometry_timeout_s", wd.odometry_timeout_s, wd.odometry_timeout_s);
    pnh_.param("depth_timeout_s", wd.depth_timeout_s, wd.depth_timeout_s);
    pnh_.param("bad_input_hold_s", wd.bad_input_hold_s, wd.bad_input_hold_s);
    pnh_.param("time_jump_hold_s", wd.time_jump_hold_s, wd.time_jump_hold_s);
    pnh_.param("time_jump_tolerance_s", wd.time_jump_tolerance_s, wd.time_jump_tolerance_s);
    wd.Validate();
    watchdog_ = ros_logic::Watchdog(wd);

    odometry_checks_ = config.odometry;
    pnh_.param("quaternion_norm_tolerance", odometry_checks_.quaternion_norm_tolerance,
               odometry_checks_.quaternion_norm_tolerance);
    pnh_.param("max_future_stamp_s", odometry_checks_.max_future_stamp_s,
               odometry_checks_.max_future_stamp_s);
    odometry_checks_.world_frame = world_frame_;
    pnh_.param<std::string>("odometry_child_frame", odometry_checks_.child_frame, body_frame_);
    odometry_checks_.velocity_in_body = velocity_in_body_;
    odometry_checks_.Validate();

    const std::vector<double> p = GetVector(pnh_, "p_BC_m", config.p_BC_m);
    const std::vector<double> r = GetVector(pnh_, "rpy_BM_rad", config.rpy_BM_rad);
    X_BC_ = ros_logic::CameraExtrinsics({p[0], p[1], p[2]}, {r[0], r[1], r[2]});
    pnh_.param("min_range_m", min_range_m_, config.min_range_m);
    pnh_.param("max_range_m", max_range_m_, config.max_range_m);

    const double speed_mps = ros_logic::NodeSpeed(config, speed_param);
    planner_ = ros_logic::BuildPlanner(config, speed_mps, static_cast<std::uint64_t>(seed),
                                       publish_markers_);
    period_ns_ = planner_->period_ns();

    double rate_hz = config.controller_rate_hz;
    pnh_.param("reference_rate_hz", rate_hz, rate_hz);
    if (!(rate_hz > 0 && rate_hz <= 1000))
      throw InputError("~reference_rate_hz: must be in (0, 1000]");
    tick_s_ = 1.0 / rate_hz;
    // A forward step beyond max(1 s, 20 ticks) is a jump whatever the steady clock says (a
    // stall that long is a fault); shorter ones are checked against the steady clock in real
    // time and against the tick in sim time (MonotonicClock).
    clock_ = std::make_unique<ros_logic::MonotonicClock>(tick_s_, std::max(1.0, 20 * tick_s_),
                                                         wd.time_jump_tolerance_s);

    // TCP_NODELAY: small messages must not wait for Nagle's algorithm (a late odometry
    // message reads as stale).
    const ros::TransportHints hints = ros::TransportHints().tcpNoDelay();
    depth_sub_ = nh_.subscribe("depth/image", 2, &ArcnavNode::OnDepth, this, hints);
    info_sub_ = nh_.subscribe("depth/camera_info", 2, &ArcnavNode::OnCameraInfo, this, hints);
    odom_sub_ = nh_.subscribe("odometry", 20, &ArcnavNode::OnOdometry, this, hints);
    goal_sub_ = nh_.subscribe("goal", 2, &ArcnavNode::OnGoal, this);
    // Advertised after subscribing: the bridge starts its clock once the reference publisher
    // exists, so the subscriptions are in place by then.
    reference_pub_ = nh_.advertise<arcnav_ros::Reference>("arcnav/reference", 10);
    path_pub_ = nh_.advertise<nav_msgs::Path>("arcnav/path", 1, true);
    marker_pub_ = nh_.advertise<visualization_msgs::MarkerArray>("arcnav/markers", 1);
    if (use_tf_) {
      tf_buffer_ = std::make_unique<tf2_ros::Buffer>();
      tf_listener_ = std::make_unique<tf2_ros::TransformListener>(*tf_buffer_);
    }
    timer_ = nh_.createTimer(ros::Duration(tick_s_), &ArcnavNode::OnTick, this);
    ROS_INFO("arcnav_node: planner %s at %.2f m/s, plans every %.1f ms, reference at %.0f Hz%s",
             planner_name_.c_str(), speed_mps, ToSeconds(period_ns_) * 1e3, rate_hz,
             config_path.empty() ? " (built-in defaults)" : (", config " + config_path).c_str());
    if (planner_name_ == "forward_arc") {
      const YAML::Node resolved =
          ros_logic::ResolvedPlannerSection(config, speed_mps, static_cast<std::uint64_t>(seed));
      ROS_INFO("arcnav_node: depth pixels without a return are %s (history.no_return_policy)",
               resolved["history"]["no_return_policy"].as<std::string>().c_str());
    }
    ROS_INFO("arcnav_node: odometry in '%s' with child '%s', twist in the %s frame",
             odometry_checks_.world_frame.c_str(), odometry_checks_.child_frame.c_str(),
             velocity_in_body_ ? "child" : "world");
  }

 private:
  TimeNs NowPlanner() const { return clock_->ToPlanner(ToNs(ros::Time::now())); }

  // Steady time for rate limits and, in real time, for the clock-jump check.
  static TimeNs SteadyNs() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }

  // A warning per kind of fault at most once a second, with the count of those held back.
  void Warn(const std::string& kind, const std::string& text) {
    int held_back = 0;
    if (!log_throttle_.Allow(kind, SteadyNs(), &held_back)) return;
    if (held_back > 0) {
      ROS_WARN("arcnav_node: %s (%d more since the last such warning)", text.c_str(), held_back);
    } else {
      ROS_WARN("arcnav_node: %s", text.c_str());
    }
  }

  void OnCameraInfo(const sensor_msgs::CameraInfo& msg) {
    info_.width = static_cast<int>(msg.width);
    info_.height = static_cast<int>(msg.height);
    for (int i = 0; i < 9; ++i) info_.K[i] = msg.K[i];
    have_info_ = true;
  }

  std::optional<Eigen::Isometry3d> CameraInBody(const std::string& frame_id,
                                                const ros::Time& stamp) {
    if (!use_tf_) return X_BC_;
    try {
      const auto T = tf_buffer_->lookupTransform(body_frame_, frame_id, stamp, ros::Duration(0.02));
      const auto& q = T.transform.rotation;
      const auto& t = T.transform.translation;
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.linear() = Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized().toRotationMatrix();
      X.translation() = Eigen::Vector3d(t.x, t.y, t.z);
      return X;
    } catch (const std::exception& e) {
      ROS_WARN_THROTTLE(1.0, "arcnav_node: no tf %s <- %s: %s", body_frame_.c_str(),
                        frame_id.c_str(), e.what());
      return std::nullopt;
    }
  }

  void OnDepth(const sensor_msgs::Image& msg) {
    const TimeNs now = NowPlanner();
    if (!have_info_) {
      ROS_WARN_THROTTLE(1.0, "arcnav_node: depth image without camera_info yet: ignored");
      return;
    }
    const TimeNs stamp = clock_->ToPlanner(ToNs(msg.header.stamp));
    const auto X_WB = odometry_.PoseAt(stamp);
    if (!X_WB) {
      ROS_WARN_THROTTLE(1.0, "arcnav_node: no odometry near the depth stamp %.3f: frame ignored",
                        msg.header.stamp.toSec());
      return;
    }
    const auto X_BC = CameraInBody(msg.header.frame_id, msg.header.stamp);
    if (!X_BC) return;
    ros_logic::ImageView image;
    image.encoding = msg.encoding;
    image.width = static_cast<int>(msg.width);
    image.height = static_cast<int>(msg.height);
    image.step_bytes = msg.step;
    image.is_bigendian = msg.is_bigendian != 0;
    image.data = msg.data.data();
    image.data_bytes = msg.data.size();
    const ros_logic::ConvertedFrame converted = ros_logic::ConvertDepthImage(
        image, info_, min_range_m_, max_range_m_, *X_WB * *X_BC, stamp);
    if (!converted.frame) {
      watchdog_.BadInput(now);
      ROS_WARN_THROTTLE(1.0, "arcnav_node: depth image rejected (committed stop): %s",
                        converted.error.c_str());
      return;
    }
    try {
      planner_->AddDepthFrame(*converted.frame);
      watchdog_.DepthReceived(stamp, now);
    } catch (const std::exception& e) {
      watchdog_.PlannerError(now);
      ROS_WARN_THROTTLE(1.0, "arcnav_node: planner rejected a depth frame (committed stop): %s",
                        e.what());
    }
  }

  void OnOdometry(const nav_msgs::Odometry& msg) {
    const TimeNs now = NowPlanner();
    ros_logic::OdometryView view;
    view.frame_id = msg.header.frame_id;
    view.child_frame_id = msg.child_frame_id;
    view.stamp_ns = clock_->ToPlanner(ToNs(msg.header.stamp));
    const auto& p = msg.pose.pose.position;
    const auto& q = msg.pose.pose.orientation;
    const auto& v = msg.twist.twist.linear;
    const auto& w = msg.twist.twist.angular;
    view.p_WB = {p.x, p.y, p.z};
    view.q_WB = Eigen::Quaterniond(q.w, q.x, q.y, q.z);
    view.v = {v.x, v.y, v.z};
    view.w_B = {w.x, w.y, w.z};
    const ros_logic::CheckedOdometry checked =
        ros_logic::CheckOdometry(view, odometry_checks_, now, odometry_.newest());
    if (!checked.odometry) {
      watchdog_.BadInput(now);
      Warn(std::string("odometry ") + ros_logic::ToString(checked.fault),
           "odometry rejected (" + std::string(ros_logic::ToString(checked.fault)) +
               "): " + checked.error + "; committed stop");
      return;
    }
    const Odometry& o = *checked.odometry;
    odometry_.Add(o);  // checked against the newest: never refused
    try {
      if (!initialized_) {
        planner_->Reset(FlatState::Hover(o.p_WB, ros_logic::YawOf(o.q_WB)), now);
        initialized_ = true;
        next_plan_ns_ = now;
        if (goal_) planner_->SetGoal(*goal_);
        ROS_INFO("arcnav_node: first odometry at (%.2f, %.2f, %.2f): holding there", o.p_WB.x(),
                 o.p_WB.y(), o.p_WB.z());
      }
      planner_->AddOdometry(o);
      watchdog_.OdometryReceived(o.stamp_ns, now);
    } catch (const std::exception& e) {
      watchdog_.PlannerError(now);
      ROS_WARN_THROTTLE(1.0, "arcnav_node: planner rejected odometry (committed stop): %s",
                        e.what());
    }
  }

  void OnGoal(const geometry_msgs::PoseStamped& msg) {
    if (!msg.header.frame_id.empty() && msg.header.frame_id != world_frame_) {
      ROS_WARN("arcnav_node: goal in frame '%s', expected '%s': ignored",
               msg.header.frame_id.c_str(), world_frame_.c_str());
      return;
    }
    const Eigen::Vector3d g(msg.pose.position.x, msg.pose.position.y, msg.pose.position.z);
    if (!g.allFinite()) {
      ROS_WARN("arcnav_node: non-finite goal ignored");
      return;
    }
    goal_ = g;
    try {
      if (initialized_) planner_->SetGoal(g);
      watchdog_.GoalReceived();
      ROS_INFO("arcnav_node: goal (%.2f, %.2f, %.2f)", g.x(), g.y(), g.z());
    } catch (const std::exception& e) {
      ROS_WARN("arcnav_node: goal rejected: %s", e.what());
    }
  }

  void OnTick(const ros::TimerEvent&) {
    const ros::Time now_ros = ros::Time::now();
    const TimeNs steady = SteadyNs();
    const ros_logic::MonotonicClock::Tick tick = clock_->Advance(
        ToNs(now_ros), ros::Time::isSimTime() ? std::nullopt : std::optional<TimeNs>(steady));
    const TimeNs t = tick.planner_ns;
    if (tick.jumped) {
      watchdog_.TimeJump(t);
      char text[200];
      std::snprintf(
          text, sizeof(text),
          "ROS clock stepped %.3f s in a %.3f s tick (%s %.3f s): a jump; the "
          "reference holds its time, committed stop, no planning for %.1f s",
          tick.jump_s, tick_s_, ros::Time::isSimTime() ? "sim time, tolerance" : "steady clock",
          ros::Time::isSimTime() ? watchdog_.options().time_jump_tolerance_s : tick.steady_step_s,
          watchdog_.options().time_jump_hold_s);
      Warn("time_jump", text);
    }
    const NodeStatus status = watchdog_.Check(t);
    if (!initialized_) {
      ROS_WARN_THROTTLE(2.0, "arcnav_node: waiting for odometry on %s",
                        odom_sub_.getTopic().c_str());
      return;
    }
    bool planned = false;
    if (status == NodeStatus::kOk && t >= next_plan_ns_) {
      // Rounds run on the planner's grid (Reset + k·period, planner.h), not on the tick that
      // noticed them: a round up to a tick late would otherwise take over inside the committed
      // stop and bleed speed every round.
      const bool on_grid = t - next_plan_ns_ < period_ns_;
      try {
        const PlanDiagnostics d = planner_->Plan(on_grid ? next_plan_ns_ : t);
        plan_status_ = ToString(d.status);
        planned = true;
      } catch (const std::exception& e) {
        watchdog_.PlannerError(t);
        ROS_WARN_THROTTLE(1.0, "arcnav_node: planning round failed (committed stop): %s", e.what());
      }
      next_plan_ns_ = (on_grid ? next_plan_ns_ : t) + period_ns_;
    } else if (status != NodeStatus::kOk) {
      ROS_WARN_THROTTLE(1.0, "arcnav_node: %s: no new plan, flying the committed stop",
                        ros_logic::ToString(status));
    }
    const FlatState ref = guard_.Filter(planner_->Reference(t));
    arcnav_ros::Reference m;
    m.header.stamp = now_ros;
    m.header.frame_id = world_frame_;
    m.position.x = ref.p_W.x(), m.position.y = ref.p_W.y(), m.position.z = ref.p_W.z();
    m.velocity.x = ref.v_W.x(), m.velocity.y = ref.v_W.y(), m.velocity.z = ref.v_W.z();
    m.acceleration.x = ref.a_W.x(), m.acceleration.y = ref.a_W.y(), m.acceleration.z = ref.a_W.z();
    m.jerk.x = ref.j_W.x(), m.jerk.y = ref.j_W.y(), m.jerk.z = ref.j_W.z();
    m.yaw = ref.yaw;
    m.yaw_rate = ref.yaw_rate;
    m.status = ros_logic::ToString(status);
    m.plan_status = plan_status_;
    m.at_rest = ref.v_W.norm() < 1e-3 && ref.a_W.norm() < 1e-3 && std::abs(ref.yaw_rate) < 1e-3;
    reference_pub_.publish(m);
    if (planned || t - last_path_ns_ > FromSeconds(0.5)) PublishPath(t, now_ros);
    if (planned && publish_markers_ && marker_pub_.getNumSubscribers() > 0) PublishMarkers(now_ros);
  }

  void PublishPath(TimeNs t, const ros::Time& stamp) {
    last_path_ns_ = t;
    nav_msgs::Path path;
    path.header.stamp = stamp;
    path.header.frame_id = world_frame_;
    for (const FlatState& s : ros_logic::SampleSchedule(*planner_, t, path_horizon_s_, 0.05)) {
      geometry_msgs::PoseStamped p;
      p.header = path.header;
      p.pose.position.x = s.p_W.x(), p.pose.position.y = s.p_W.y(), p.pose.position.z = s.p_W.z();
      p.pose.orientation.z = std::sin(0.5 * s.yaw);
      p.pose.orientation.w = std::cos(0.5 * s.yaw);
      path.poses.push_back(p);
    }
    path_pub_.publish(path);
  }

  // The library of the last round in the paper's colours: infeasible red, feasible blue,
  // chosen yellow, the chosen one's stop cyan (python/plot_snapshot.py uses the same).
  void PublishMarkers(const ros::Time& stamp) {
    const std::vector<ros_logic::LibraryStrip> strips = ros_logic::LibraryStrips(*planner_, 20);
    if (strips.empty()) return;
    visualization_msgs::MarkerArray array;
    visualization_msgs::Marker clear;
    clear.action = visualization_msgs::Marker::DELETEALL;
    array.markers.push_back(clear);
    int id = 0;
    for (const ros_logic::LibraryStrip& s : strips) {
      visualization_msgs::Marker mk;
      mk.header.stamp = stamp;
      mk.header.frame_id = world_frame_;
      mk.ns = "arcnav_library";
      mk.id = id++;
      mk.type = visualization_msgs::Marker::LINE_STRIP;
      mk.action = visualization_msgs::Marker::ADD;
      mk.pose.orientation.w = 1.0;
      mk.color.a = 0.9f;
      switch (s.kind) {
        case ros_logic::LibraryStrip::kInfeasible:
          mk.color.r = 0.9f, mk.color.g = 0.1f, mk.color.b = 0.1f, mk.scale.x = 0.03;
          break;
        case ros_logic::LibraryStrip::kFeasible:
          mk.color.r = 0.1f, mk.color.g = 0.3f, mk.color.b = 1.0f, mk.scale.x = 0.03;
          break;
        case ros_logic::LibraryStrip::kChosen:
          mk.color.r = 1.0f, mk.color.g = 0.85f, mk.color.b = 0.0f, mk.scale.x = 0.06;
          break;
        case ros_logic::LibraryStrip::kChosenStop:
          mk.color.r = 0.0f, mk.color.g = 0.9f, mk.color.b = 0.9f, mk.scale.x = 0.05;
          break;
      }
      for (const Eigen::Vector3d& p_W : s.points_W) {
        geometry_msgs::Point p;
        p.x = p_W.x(), p.y = p_W.y(), p.z = p_W.z();
        mk.points.push_back(p);
      }
      array.markers.push_back(mk);
    }
    marker_pub_.publish(array);
  }

  ros::NodeHandle nh_, pnh_;
  std::string planner_name_, world_frame_, body_frame_;
  bool use_tf_ = false, velocity_in_body_ = true, publish_markers_ = true;
  double path_horizon_s_ = 6.0, min_range_m_ = 0.4, max_range_m_ = 10.0, tick_s_ = 0.01;
  Eigen::Isometry3d X_BC_ = Eigen::Isometry3d::Identity();
  std::unique_ptr<Planner> planner_;
  TimeNs period_ns_ = 0, next_plan_ns_ = 0, last_path_ns_ = INT64_MIN / 2;
  ros_logic::Watchdog watchdog_;
  ros_logic::OdometryCheckOptions odometry_checks_;
  ros_logic::LogThrottle log_throttle_{1.0};
  std::unique_ptr<ros_logic::MonotonicClock> clock_;
  ros_logic::OdometryBuffer odometry_;
  ros_logic::ReferenceGuard guard_;
  ros_logic::CameraInfoView info_;
  bool have_info_ = false, initialized_ = false;
  std::optional<Eigen::Vector3d> goal_;
  std::string plan_status_ = "none";
  ros::Publisher reference_pub_, path_pub_, marker_pub_;
  ros::Subscriber depth_sub_, info_sub_, odom_sub_, goal_sub_;
  std::unique_ptr<tf2_ros::Buffer> tf_buffer_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  ros::Timer timer_;
};

}  // namespace
}  // namespace arcnav

int main(int argc, char** argv) {
  ros::init(argc, argv, "arcnav_node");
  ros::NodeHandle nh, pnh("~");
  try {
    arcnav::ArcnavNode node(nh, pnh);
    ros::spin();
  } catch (const std::exception& e) {
    ROS_FATAL("arcnav_node: %s", e.what());
    return 1;
  }
  return 0;
}
