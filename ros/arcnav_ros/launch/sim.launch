<!-- A simulated flight through ROS: arcnav_sim_bridge (scene, depth camera, quadrotor,
     controller; publishes /clock) and arcnav_node (the planner), optionally recorded.
       source <build>/ros_ws/setup.sh
       roslaunch arcnav_ros sim.launch record:=true bag:=/tmp/flight.bag
     The launch ends when the bridge reports the outcome (success / collision / timeout). -->
<launch>
  <arg name="config" default="$(find arcnav_ros)/config/sim_test.yaml"/>
  <arg name="planner" default="forward_arc"/>
  <arg name="speed" default="3.0"/>
  <arg name="scene" default="forest"/>
  <arg name="density" default="0.05"/>
  <arg name="pair" default="0"/>
  <arg name="seed" default="1"/>
  <arg name="depth_encoding" default="16UC1"/>
  <!-- the sensor stage (docs/sensing.md): ideal or realistic; "" = the config's sensing.mode -->
  <arg name="sensing" default=""/>
  <!-- fault injection: stop the odometry this long [s] after the node took over; negative = never -->
  <arg name="odometry_stop_after_s" default="-1"/>
  <!-- fault injection: depth images one row short of camera_info from this time [s] -->
  <arg name="bad_depth_after_s" default="-1"/>
  <!-- fault injection: odometry stamped an hour ahead from this time [s] -->
  <arg name="future_odometry_after_s" default="-1"/>
  <arg name="max_sim_time_s" default="60"/>
  <arg name="real_time_factor" default="0"/>
  <arg name="record" default="false"/>
  <arg name="bag" default="/tmp/arcnav_sim.bag"/>
  <arg name="required" default="true"/>

  <param name="use_sim_time" value="true"/>

  <node pkg="arcnav_ros" type="arcnav_sim_bridge" name="arcnav_sim_bridge" output="screen"
        required="$(arg required)">
    <param name="config" value="$(arg config)"/>
    <param name="scene" value="$(arg scene)"/>
    <param name="density" value="$(arg density)"/>
    <param name="pair" value="$(arg pair)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="speed_mps" value="$(arg speed)"/>
    <param name="depth_encoding" value="$(arg depth_encoding)"/>
    <param name="sensing" value="$(arg sensing)"/>
    <param name="odometry_stop_after_s" value="$(arg odometry_stop_after_s)"/>
    <param name="bad_depth_after_s" value="$(arg bad_depth_after_s)"/>
    <param name="future_odometry_after_s" value="$(arg future_odometry_after_s)"/>
    <param name="max_sim_time_s" value="$(arg max_sim_time_s)"/>
    <param name="real_time_factor" value="$(arg real_time_factor)"/>
  </node>

  <include file="$(find arcnav_ros)/launch/arcnav_node.launch">
    <arg name="config" value="$(arg config)"/>
    <arg name="planner" value="$(arg planner)"/>
    <arg name="speed" value="$(arg speed)"/>
    <arg name="seed" value="$(arg seed)"/>
  </include>

  <node if="$(arg record)" pkg="rosbag" type="record" name="arcnav_record" output="log"
        args="-O $(arg bag) /clock /depth/image /depth/camera_info /odometry /goal
              /arcnav/reference /arcnav/path /arcnav/markers /sim/status /sim/ground_truth"/>
</launch>
