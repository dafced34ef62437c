<!-- arcnav_node alone, with the topic names it uses. On a vehicle remap them to the camera's
     and the odometry's (see vehicle.launch). -->
<launch>
  <arg name="config" default=""/>
  <arg name="planner" default="forward_arc"/>
  <arg name="speed" default="3.0"/>
  <arg name="seed" default="1"/>
  <arg name="depth_image" default="depth/image"/>
  <arg name="camera_info" default="depth/camera_info"/>
  <arg name="odometry" default="odometry"/>
  <arg name="goal" default="goal"/>
  <arg name="world_frame" default="world"/>
  <arg name="body_frame" default="base_link"/>
  <!-- the odometry's child_frame_id (checked on every message) -->
  <arg name="odometry_child_frame" default="$(arg body_frame)"/>
  <arg name="use_tf" default="false"/>
  <arg name="velocity_in_body" default="true"/>

  <node pkg="arcnav_ros" type="arcnav_node" name="arcnav_node" output="screen">
    <param name="config" value="$(arg config)"/>
    <param name="planner" value="$(arg planner)"/>
    <param name="speed_mps" value="$(arg speed)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="world_frame" value="$(arg world_frame)"/>
    <param name="body_frame" value="$(arg body_frame)"/>
    <param name="odometry_child_frame" value="$(arg odometry_child_frame)"/>
    <param name="use_tf" value="$(arg use_tf)"/>
    <param name="velocity_in_body" value="$(arg velocity_in_body)"/>
    <remap from="depth/image" to="$(arg depth_image)"/>
    <remap from="depth/camera_info" to="$(arg camera_info)"/>
    <remap from="odometry" to="$(arg odometry)"/>
    <remap from="goal" to="$(arg goal)"/>
  </node>
</launch>
