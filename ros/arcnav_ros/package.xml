<?xml version="1.0"?>
<package format="2">
  <name>arcnav_ros</name>
  <version>0.1.0</version>
  <description>
    ROS 1 node for arcnav (forward-arc motion primitives on depth, Lee et al. 2024): depth
    image + camera info + odometry + goal in, a committed reference out; and a bridge that
    flies arcnav's simulated quadrotor in a simulated scene on that reference.
  </description>
  <maintainer email="arcnav@example.com">arcnav</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>cmake</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>roscpp</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>rosgraph_msgs</depend>
  <depend>tf2_ros</depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <export>
    <build_type>cmake</build_type>
  </export>
</package>
