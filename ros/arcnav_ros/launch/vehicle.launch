<!-- arcnav_node on a vehicle: a RealSense D455 (realsense2_camera, aligned depth not needed:
     the depth stream with its own camera_info) and VIO odometry (VINS-Fusion publishes its
     twist in the world frame and child_frame_id "world", hence velocity_in_body:=false and
     odometry_child_frame:=world; for a REP-105 estimator pass the body frame and true).
     Start the camera and the VIO first, then:  roslaunch arcnav_ros vehicle.launch
     and send a goal (world frame, z = flight altitude):
       rostopic pub -1 /arcnav/goal geometry_msgs/PoseStamped \
         '{header: {frame_id: world}, pose: {position: {x: 20, y: 0, z: 1.5}, orientation: {w: 1}}}'
     Feed /arcnav/reference (arcnav_ros/Reference) to the position controller. -->
<launch>
  <arg name="config" default="$(find arcnav_ros)/config/vehicle.yaml"/>
  <arg name="speed" default="2.0"/>
  <arg name="depth_image" default="/camera/depth/image_rect_raw"/>
  <arg name="camera_info" default="/camera/depth/camera_info"/>
  <arg name="odometry" default="/vins_estimator/odometry"/>
  <arg name="velocity_in_body" default="false"/>
  <arg name="world_frame" default="world"/>
  <arg name="body_frame" default="body"/>
  <arg name="odometry_child_frame" default="world"/>
  <arg name="use_tf" default="false"/>
  <arg name="record" default="false"/>
  <arg name="bag" default="/tmp/arcnav_vehicle.bag"/>

  <include file="$(find arcnav_ros)/launch/arcnav_node.launch">
    <arg name="config" value="$(arg config)"/>
    <arg name="speed" value="$(arg speed)"/>
    <arg name="depth_image" value="$(arg depth_image)"/>
    <arg name="camera_info" value="$(arg camera_info)"/>
    <arg name="odometry" value="$(arg odometry)"/>
    <arg name="goal" value="/arcnav/goal"/>
    <arg name="world_frame" value="$(arg world_frame)"/>
    <arg name="body_frame" value="$(arg body_frame)"/>
    <arg name="odometry_child_frame" value="$(arg odometry_child_frame)"/>
    <arg name="use_tf" value="$(arg use_tf)"/>
    <arg name="velocity_in_body" value="$(arg velocity_in_body)"/>
  </include>

  <node if="$(arg record)" pkg="rosbag" type="record" name="arcnav_record" output="log"
        args="-O $(arg bag) $(arg depth_image) $(arg camera_info) $(arg odometry) /arcnav/goal
              /arcnav/reference /arcnav/path /tf /tf_static"/>
</launch>
