// arcnav_ros_check: the observer of the ROS integration tests (test/run_integration.sh).
//   arcnav_ros_check reach_goal    <timeout_s>: exit 0 when the bridge reports "success"
//   arcnav_ros_check odometry_loss <timeout_s>: exit 0 when, after the bridge stops the
//       odometry mid-flight (the reference was moving), the reference reports
//       status "stale_odometry", comes to rest and stays there for 1 s.
//   arcnav_ros_check bad_depth <timeout_s>: the same when the bridge starts sending depth
//       images that do not match their camera_info: status "bad_input".
//   arcnav_ros_check future_odometry <timeout_s>: the same when the bridge stamps its odometry
//       an hour ahead: the node rejects it, so the odometry goes stale: "stale_odometry".
// Every reference must be finite. Wall-clock timeouts; prints what it saw.

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include <ros/ros.h>
#include <std_msgs/String.h>

#include "arcnav_ros/Reference.h"

namespace {

struct Observer {
  std::string expected_status = "stale_odometry";
  std::string sim_status = "none";
  int references = 0, non_finite = 0;
  double max_speed = 0.0, speed_at_loss = 0.0;
  bool loss_seen = false, stale_seen = false;
  std::string status_after_loss;
  bool rest_seen = false;
  ros::Time rest_since;
  double rest_x = 0, rest_y = 0, rest_z = 0, rest_drift = 0.0;
  bool rest_confirmed = false;
  double last_speed = 0.0;

  void OnStatus(const std_msgs::String& m) {
    sim_status = m.data;
    if ((m.data == "odometry_stopped" || m.data == "bad_depth_started" ||
         m.data == "odometry_future_stamped") &&
        !loss_seen) {
      loss_seen = true;
      speed_at_loss = last_speed;
    }
  }
  void OnReference(const arcnav_ros::Reference& m) {
    ++references;
    const double v = std::sqrt(m.velocity.x * m.velocity.x + m.velocity.y * m.velocity.y +
                               m.velocity.z * m.velocity.z);
    const bool finite = std::isfinite(m.position.x + m.position.y + m.position.z + v +
                                      m.acceleration.x + m.acceleration.y + m.acceleration.z +
                                      m.jerk.x + m.jerk.y + m.jerk.z + m.yaw + m.yaw_rate);
    if (!finite) ++non_finite;
    last_speed = v;
    max_speed = std::max(max_speed, v);
    if (!loss_seen) return;
    status_after_loss = m.status;
    if (m.status == expected_status) stale_seen = true;
    if (!stale_seen) return;
    if (m.at_rest && v < 1e-3) {
      if (!rest_seen) {
        rest_seen = true;
        rest_since = m.header.stamp;
        rest_x = m.position.x, rest_y = m.position.y, rest_z = m.position.z;
      }
      rest_drift = std::max(rest_drift, std::hypot(m.position.x - rest_x, m.position.y - rest_y,
                                                   m.position.z - rest_z));
      if ((m.header.stamp - rest_since).toSec() >= 1.0 && m.status == expected_status) {
        rest_confirmed = true;
      }
    } else {
      rest_seen = false;
    }
  }
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "arcnav_ros_check", ros::init_options::AnonymousName);
  if (argc < 3) {
    std::fprintf(stderr,
                 "usage: arcnav_ros_check reach_goal|odometry_loss|bad_depth|future_odometry "
                 "<timeout_s>\n");
    return 2;
  }
  const std::string mode = argv[1];
  const double timeout_s = std::stod(argv[2]);
  ros::NodeHandle nh;
  Observer obs;
  if (mode == "bad_depth") obs.expected_status = "bad_input";
  ros::Subscriber s1 = nh.subscribe("sim/status", 10, &Observer::OnStatus, &obs);
  ros::Subscriber s2 = nh.subscribe("arcnav/reference", 100, &Observer::OnReference, &obs);
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<long long>(timeout_s * 1e3));
  int rc = 1;
  while (ros::ok() && std::chrono::steady_clock::now() < deadline) {
    ros::WallDuration(0.005).sleep();
    ros::spinOnce();
    if (obs.non_finite > 0) break;
    if (mode == "reach_goal") {
      if (obs.sim_status == "success") {
        rc = 0;
        break;
      }
      if (obs.sim_status == "collision" || obs.sim_status == "timeout" ||
          obs.sim_status == "diverged")
        break;
    } else if (mode == "odometry_loss" || mode == "bad_depth" || mode == "future_odometry") {
      if (obs.rest_confirmed) {
        rc = 0;
        break;
      }
      if (obs.sim_status == "collision" || obs.sim_status == "diverged") break;
    } else {
      std::fprintf(stderr, "unknown mode %s\n", mode.c_str());
      return 2;
    }
  }
  std::printf(
      "arcnav_ros_check %s: %s | sim status %s, %d references (%d non-finite), max ref "
      "speed %.2f m/s, speed at the fault %.2f m/s, status after the fault '%s', at rest "
      "%s (drift %.4f m)\n",
      mode.c_str(), rc == 0 ? "PASS" : "FAIL", obs.sim_status.c_str(), obs.references,
      obs.non_finite, obs.max_speed, obs.speed_at_loss, obs.status_after_loss.c_str(),
      obs.rest_confirmed ? "confirmed" : "no", obs.rest_drift);
  if (mode != "reach_goal" && rc == 0 && obs.speed_at_loss < 0.5) {
    std::printf("arcnav_ros_check: FAIL: the vehicle was not flying when odometry stopped\n");
    rc = 1;
  }
  if (rc == 0 && obs.rest_drift > 1e-3) rc = 1;
  return rc;
}
