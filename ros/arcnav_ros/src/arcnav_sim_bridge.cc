// arcnav_sim_bridge: arcnav's simulator behind ROS topics (docs/ros.md). Runs the Simulator of
// the trial runner (sim/simulator.h: scene, ray-cast depth camera, quadrotor, cascaded
// controller, the same camera clock and collision rules) tick by tick, publishes /clock (sim
// time), depth (16UC1 mm or 32FC1 m), camera info, odometry, a latched goal, ground truth and
// the outcome, and flies the vehicle on arcnav_node's reference messages.
//
// Odometry is published at every control tick (100 Hz) and at every camera frame's tick, so
// the node poses each frame with the state at its own stamp. With realistic sensing (~sensing
// or the config's sensing.mode, sim/sensing.h) the depth is the D455 model's and the odometry
// the drifting VIO estimate, latency_s old; sim/ground_truth is always the true state.
//
// Lock-step: once the node answers, each control tick waits (up to lockstep_timeout_s of wall
// time) for a reference stamped at the previous control tick or later, so a slow machine slows
// the flight down instead of changing it.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/String.h>

#include "arcnav/common/check.h"
#include "arcnav_ros/Reference.h"
#include "arcnav_ros/sim_core.h"

namespace arcnav {
namespace {

ros::Time FromNs(TimeNs t) { return ros::Time().fromNSec(static_cast<uint64_t>(t)); }

// Sim time starts here rather than at 0 (ros::Time 0 means "no time yet" to roscpp).
constexpr TimeNs kEpochNs = 1'000'000'000;

class Bridge {
 public:
  Bridge(ros::NodeHandle nh, ros::NodeHandle pnh) : nh_(nh) {
    FlightRequest request;  // the one request type of `arcnav fly` and campaigns
    request.sources = {"~speed_mps", "~density", "~seed", "~sensing"};
    std::string config_path;
    pnh.param<std::string>("config", config_path, "");
    pnh.param<std::string>("scene", request.scene, request.scene);
    const bool density_given = pnh.getParam("density", request.density_per_m2);
    pnh.param("pair", request.pair, request.pair);
    pnh.param("run", request.run, request.run);
    int seed = 1;
    pnh.param("seed", seed, 1);
    if (seed < 0) throw InputError("~seed: must be >= 0, got " + std::to_string(seed));
    request.seed = static_cast<std::uint64_t>(seed);
    pnh.param("speed_mps", request.speed_mps, request.speed_mps);
    // The sensor stage (sim/sensing.h), as `arcnav fly --sensing`: "" = the config's
    // sensing.mode, else ideal.
    std::string sensing;
    pnh.param<std::string>("sensing", sensing, "");
    if (!sensing.empty()) request.sensing = sensing;
    pnh.param("odometry_stop_after_s", odometry_stop_after_s_, -1.0);
    pnh.param("bad_depth_after_s", bad_depth_after_s_, -1.0);
    pnh.param("future_odometry_after_s", future_odometry_after_s_, -1.0);
    pnh.param("future_odometry_lead_s", future_odometry_lead_s_, 3600.0);
    pnh.param("lockstep_timeout_s", lockstep_timeout_s_, 1.0);
    pnh.param("real_time_factor", real_time_factor_, 0.0);
    pnh.param<std::string>("depth_encoding", encoding_, "16UC1");
    pnh.param<std::string>("world_frame", world_frame_, "world");
    pnh.param<std::string>("body_frame", body_frame_, "base_link");
    pnh.param<std::string>("camera_frame", camera_frame_, "camera_depth_optical_frame");
    pnh.param("linger_s", linger_s_, 1.0);
    if (encoding_ != "16UC1" && encoding_ != "32FC1") {
      throw InputError("~depth_encoding: expected 16UC1 or 32FC1, got " + encoding_);
    }

    sim_ = std::make_unique<ros_logic::SimCore>(request, config_path, density_given,
                                                /*sensing_given=*/!sensing.empty());
    double limit_s = sim_->time_limit_s();
    pnh.param("max_sim_time_s", limit_s, limit_s);
    limit_ns_ = FromSeconds(limit_s);

    clock_pub_ = nh_.advertise<rosgraph_msgs::Clock>("/clock", 10);
    depth_pub_ = nh_.advertise<sensor_msgs::Image>("depth/image", 2);
    info_pub_ = nh_.advertise<sensor_msgs::CameraInfo>("depth/camera_info", 2);
    odom_pub_ = nh_.advertise<nav_msgs::Odometry>("odometry", 20);
    truth_pub_ = nh_.advertise<nav_msgs::Odometry>("sim/ground_truth", 20);
    goal_pub_ = nh_.advertise<geometry_msgs::PoseStamped>("goal", 1, true);
    status_pub_ = nh_.advertise<std_msgs::String>("sim/status", 1, true);
    ref_sub_ = nh_.subscribe("arcnav/reference", 10, &Bridge::OnReference, this,
                             ros::TransportHints().tcpNoDelay());
    ROS_INFO("arcnav_sim_bridge: %s, time limit %.0f s%s", sim_->description().c_str(), limit_s,
             odometry_stop_after_s_ >= 0 ? " (odometry stops mid-flight)" : "");
  }

  int Run() {
    const FlatState hover = FlatState::Hover(sim_->start_W(), sim_->start_yaw_rad());

    PublishClock(0);
    // Wait (wall clock) for the node's subscriptions so that nothing is lost at the start.
    const auto wall0 = std::chrono::steady_clock::now();
    // The node advertises its reference after subscribing to its inputs.
    while (ros::ok() &&
           (ref_sub_.getNumPublishers() == 0 || odom_pub_.getNumSubscribers() == 0 ||
            depth_pub_.getNumSubscribers() == 0) &&
           std::chrono::steady_clock::now() - wall0 < std::chrono::seconds(30)) {
      PublishClock(0);
      ros::WallDuration(0.05).sleep();
      ros::spinOnce();
    }
    ros::WallDuration(0.3).sleep();  // let the connections settle
    PublishGoal();
    PublishStatus("flying");

    std::string outcome;
    const auto wall_start = std::chrono::steady_clock::now();
    bool odometry_stopped = false, bad_depth_started = false, odometry_future = false;
    while (ros::ok() && outcome.empty()) {
      const TimeNs t = sim_->t_ns();
      if (t >= limit_ns_) {
        outcome = "timeout";
        break;
      }
      const bool control = sim_->ControlDue(), frame = sim_->FrameDue();
      if (control || frame) {
        PublishClock(t);
        // Fault injection: counted from the node's first reference (when it took over).
        const bool stop = odometry_stop_after_s_ >= 0 && first_reference_ns_ &&
                          t >= *first_reference_ns_ + FromSeconds(odometry_stop_after_s_);
        if (stop && !odometry_stopped) {
          ROS_WARN("arcnav_sim_bridge: odometry stopped at t=%.2f s (fault injection)",
                   ToSeconds(t));
          PublishStatus("odometry_stopped");
          odometry_stopped = true;
        }
        // Fault injection: odometry stamped future_odometry_lead_s ahead (a sender on a clock
        // that is not the node's).
        const bool future = future_odometry_after_s_ >= 0 && first_reference_ns_ &&
                            t >= *first_reference_ns_ + FromSeconds(future_odometry_after_s_);
        if (future && !odometry_future) {
          ROS_WARN(
              "arcnav_sim_bridge: odometry stamped %.0f s ahead from t=%.2f s (fault "
              "injection)",
              future_odometry_lead_s_, ToSeconds(t));
          PublishStatus("odometry_future_stamped");
          odometry_future = true;
        }
        Odometry odometry = sim_->CurrentOdometry();
        if (future) odometry.stamp_ns += FromSeconds(future_odometry_lead_s_);
        if (!stop) PublishOdometry(odom_pub_, odometry);
        PublishOdometry(truth_pub_, sim_->TrueOdometry());
      }
      if (frame) {
        // Fault injection: depth images that do not match their camera_info.
        const bool bad_depth = bad_depth_after_s_ >= 0 && first_reference_ns_ &&
                               t >= *first_reference_ns_ + FromSeconds(bad_depth_after_s_);
        if (bad_depth && !bad_depth_started) {
          ROS_WARN("arcnav_sim_bridge: depth images cropped from t=%.2f s (fault injection)",
                   ToSeconds(t));
          PublishStatus("bad_depth_started");
          bad_depth_started = true;
        }
        PublishDepth(sim_->RenderFrame(), t, bad_depth);
      }
      if (control) WaitForReference(t - sim_->control_period_ns());
      sim_->Step(reference_ ? *reference_ : hover);
      outcome = sim_->outcome();
      if (real_time_factor_ > 0 && control) {
        std::this_thread::sleep_until(wall_start + std::chrono::nanoseconds(static_cast<long long>(
                                                       ToSeconds(t) / real_time_factor_ * 1e9)));
      }
    }
    if (outcome.empty()) outcome = "interrupted";
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    ROS_INFO("arcnav_sim_bridge: %s at t=%.2f s sim (%.1f s wall), %d lock-step timeouts; %s",
             outcome.c_str(), ToSeconds(sim_->t_ns()), wall_s, lockstep_timeouts_,
             sim_->Summary().c_str());
    PublishStatus(outcome);
    // Keep the clock ticking for a moment so that subscribers receive the outcome.
    for (int k = 0; k < static_cast<int>(linger_s_ / 0.05) && ros::ok(); ++k) {
      PublishClock(sim_->t_ns() + k * FromSeconds(0.05));
      ros::WallDuration(0.05).sleep();
      ros::spinOnce();
    }
    return outcome == "success" ? 0 : 2;
  }

 private:
  void OnReference(const arcnav_ros::Reference& m) {
    FlatState r;
    r.p_W = {m.position.x, m.position.y, m.position.z};
    r.v_W = {m.velocity.x, m.velocity.y, m.velocity.z};
    r.a_W = {m.acceleration.x, m.acceleration.y, m.acceleration.z};
    r.j_W = {m.jerk.x, m.jerk.y, m.jerk.z};
    r.yaw = m.yaw;
    r.yaw_rate = m.yaw_rate;
    if (!r.AllFinite()) {
      ROS_ERROR_THROTTLE(1.0, "arcnav_sim_bridge: non-finite reference ignored");
      return;
    }
    reference_ = r;
    if (!first_reference_ns_)
      first_reference_ns_ = static_cast<TimeNs>(m.header.stamp.toNSec()) - kEpochNs;
    last_reference_ns_ = static_cast<TimeNs>(m.header.stamp.toNSec()) - kEpochNs;
  }

  void WaitForReference(TimeNs t_min) {
    if (!reference_) {  // the node is not up yet: hover, at about real time
      ros::WallDuration(ToSeconds(t_min >= 0 ? 10'000'000 : 0)).sleep();
      ros::spinOnce();
      return;
    }
    const auto deadline =
        std::chrono::steady_clock::now() +
        std::chrono::nanoseconds(static_cast<long long>(lockstep_timeout_s_ * 1e9));
    ros::spinOnce();
    while (ros::ok() && last_reference_ns_ < t_min) {
      if (std::chrono::steady_clock::now() > deadline) {
        ++lockstep_timeouts_;
        ROS_WARN_THROTTLE(1.0, "arcnav_sim_bridge: no reference for t=%.2f s within %.2f s wall",
                          ToSeconds(t_min), lockstep_timeout_s_);
        return;
      }
      ros::WallDuration(0.0002).sleep();
      ros::spinOnce();
    }
  }

  void PublishClock(TimeNs t) {
    rosgraph_msgs::Clock c;
    c.clock = FromNs(t + kEpochNs);
    clock_pub_.publish(c);
  }

  void PublishGoal() {
    geometry_msgs::PoseStamped g;
    g.header.stamp = FromNs(kEpochNs);
    g.header.frame_id = world_frame_;
    const Eigen::Vector3d goal = sim_->goal_W();
    g.pose.position.x = goal.x(), g.pose.position.y = goal.y(), g.pose.position.z = goal.z();
    g.pose.orientation.w = 1.0;
    goal_pub_.publish(g);
  }

  void PublishStatus(const std::string& s) {
    std_msgs::String m;
    m.data = s;
    status_pub_.publish(m);
  }

  void PublishOdometry(const ros::Publisher& pub, const Odometry& s) {
    nav_msgs::Odometry o;
    o.header.stamp = FromNs(s.stamp_ns + kEpochNs);
    o.header.frame_id = world_frame_;
    o.child_frame_id = body_frame_;
    o.pose.pose.position.x = s.p_WB.x(), o.pose.pose.position.y = s.p_WB.y(),
    o.pose.pose.position.z = s.p_WB.z();
    o.pose.pose.orientation.w = s.q_WB.w(), o.pose.pose.orientation.x = s.q_WB.x();
    o.pose.pose.orientation.y = s.q_WB.y(), o.pose.pose.orientation.z = s.q_WB.z();
    const Eigen::Vector3d v_B = s.q_WB.conjugate() * s.v_WB;  // REP-105: twist in child frame
    o.twist.twist.linear.x = v_B.x(), o.twist.twist.linear.y = v_B.y(),
    o.twist.twist.linear.z = v_B.z();
    o.twist.twist.angular.x = s.w_B.x(), o.twist.twist.angular.y = s.w_B.y(),
    o.twist.twist.angular.z = s.w_B.z();
    pub.publish(o);
  }

  void PublishDepth(const DepthFrame& f, TimeNs t, bool crop_rows = false) {
    const CameraIntrinsics& k = f.intrinsics;
    sensor_msgs::CameraInfo info;
    info.header.stamp = FromNs(t + kEpochNs);
    info.header.frame_id = camera_frame_;
    info.width = k.width_px;
    info.height = k.height_px;
    info.distortion_model = "plumb_bob";
    info.D = {0, 0, 0, 0, 0};
    info.K = {k.fx_px, 0, k.cx_px, 0, k.fy_px, k.cy_px, 0, 0, 1};
    info.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    info.P = {k.fx_px, 0, k.cx_px, 0, 0, k.fy_px, k.cy_px, 0, 0, 0, 1, 0};
    sensor_msgs::Image img;
    img.header = info.header;
    img.width = k.width_px;
    img.height = k.height_px;
    img.encoding = encoding_;
    img.is_bigendian = 0;
    const std::size_t n = f.depth_m.size();
    if (encoding_ == "16UC1") {
      img.step = 2 * k.width_px;
      img.data.resize(2 * n);
      // A return beyond the range goes out as a D455 sends one: a reading past max_range_m
      // (65.535 m, the encoding's largest), which the node flags beyond_range.
      for (std::size_t i = 0; i < n; ++i) {
        const double mm = f.BeyondRange(i) ? 65535.0 : std::round(f.depth_m[i] * 1000.0);
        const std::uint16_t v = static_cast<std::uint16_t>(std::clamp(mm, 0.0, 65535.0));
        img.data[2 * i] = static_cast<std::uint8_t>(v & 0xff);
        img.data[2 * i + 1] = static_cast<std::uint8_t>(v >> 8);
      }
    } else {
      img.step = 4 * k.width_px;
      img.data.resize(4 * n);
      std::vector<float> metres(f.depth_m);
      for (std::size_t i = 0; i < n; ++i) {  // REP 118: +inf, too far
        if (f.BeyondRange(i)) metres[i] = std::numeric_limits<float>::infinity();
      }
      std::memcpy(img.data.data(), metres.data(), 4 * n);
    }
    if (crop_rows) {  // one row short of what camera_info says
      img.height -= 1;
      img.data.resize(static_cast<std::size_t>(img.step) * img.height);
    }
    info_pub_.publish(info);
    depth_pub_.publish(img);
  }

  ros::NodeHandle nh_;
  std::unique_ptr<ros_logic::SimCore> sim_;
  TimeNs limit_ns_ = 0;
  double odometry_stop_after_s_ = -1, bad_depth_after_s_ = -1, future_odometry_after_s_ = -1,
         future_odometry_lead_s_ = 3600.0, lockstep_timeout_s_ = 1.0, real_time_factor_ = 0.0,
         linger_s_ = 1.0;
  std::string encoding_, world_frame_, body_frame_, camera_frame_;
  std::optional<FlatState> reference_;
  std::optional<TimeNs> first_reference_ns_;
  TimeNs last_reference_ns_ = INT64_MIN / 2;
  int lockstep_timeouts_ = 0;
  ros::Publisher clock_pub_, depth_pub_, info_pub_, odom_pub_, truth_pub_, goal_pub_, status_pub_;
  ros::Subscriber ref_sub_;
};

}  // namespace
}  // namespace arcnav

int main(int argc, char** argv) {
  ros::init(argc, argv, "arcnav_sim_bridge");
  ros::NodeHandle nh, pnh("~");
  try {
    arcnav::Bridge bridge(nh, pnh);
    return bridge.Run();
  } catch (const std::exception& e) {
    ROS_FATAL("arcnav_sim_bridge: %s", e.what());
    return 1;
  }
}
