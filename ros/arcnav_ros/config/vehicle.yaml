# A starting point for a real vehicle (README "Flying arcnav on a vehicle (ROS 1)"):
# a RealSense D455 depth stream at 424x240 and the planner a little more conservative than in
# simulation. Camera extrinsics X_BC of the depth optical frame in the body (FLU) frame; set
# them to your mount, or use tf (arcnav_node ~use_tf:=true).
camera:
  intrinsics:
    min_range_m: 0.4
    max_range_m: 8.0   # D455 depth is noisy beyond ~8 m
  p_BC_m: [0.10, 0.0, 0.02]
  rpy_BM_rad: [0.0, 0.0, 0.0]
forward_arc:
  library:                           # the speed is the node's ~speed_mps (vehicle.launch: speed)
    vz_values_mps: [-0.5, 0.0, 0.5]  # a few z primitives on hardware (DESIGN §3)
  collision_radius_m: 0.8
  narrow:                            # the slow pass for narrow passages (docs/ros.md)
    speed_mps: 0.5
    collision_radius_m: 0.6
ros:
  watchdog:
    odometry_timeout_s: 0.1
    depth_timeout_s: 0.3
    bad_input_hold_s: 0.5
    time_jump_hold_s: 1.0
