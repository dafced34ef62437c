# The ROS integration tests' flight (test/run_integration.sh): a short forest at 0.05
# trunks/m^2, 25 m from start to goal, the planner at its defaults (config/forward_arc.yaml).
# The same document format as `arcnav fly --config`, plus the node's own `ros` section.
# The forest goes on 15 m past the goal (starts at x = 15, goals at x = 40), as a real one
# would: with a forest that ends just behind the goal, the camera looks into empty space there,
# which returns nothing, and under history.no_return_policy unknown (sim_d455.yaml) nothing at
# the camera's own height can then be verified free (docs/perception.md "The forest's edge"):
# the vehicle stops short of the goal, safely, and the flight times out.
scene:
  forest:
    goal_distance_m: 25.0
    length_m: 55.0   # the forest goes on 15 m past the goal: see below
    width_m: 24.0
    pair_spread_m: 12.0
    pair_count: 4
ros:
  watchdog:
    odometry_timeout_s: 0.1
    depth_timeout_s: 0.5
    bad_input_hold_s: 0.5
    time_jump_hold_s: 1.0
    time_jump_tolerance_s: 0.05  # a ROS clock step this far off the real one is a jump
  odometry:                      # every message is checked (docs/ros.md "Safety behaviour")
    quaternion_norm_tolerance: 1.0e-3  # |norm - 1| beyond: rejected, not normalised
    max_future_stamp_s: 0.05     # a stamp further ahead of the node's clock: rejected
