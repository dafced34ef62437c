# The integration tests' forest of sim_test.yaml (the same scene section; a test checks they
# agree, and sim_test.yaml says why the forest goes on past the goal) flown the way a D455
# vehicle flies it: the simulator's realistic sensing (the D455 stereo model and the drifting,
# delayed VIO estimate, docs/sensing.md), the vehicle's history.no_return_policy unknown and
# its guidance filters, odometry-jump, sideways and thin-obstacle rules (config/vehicle.yaml
# says why). The planner otherwise at its defaults,
# the camera the simulator's.
scene:
  forest:
    goal_distance_m: 25.0
    length_m: 55.0   # the forest goes on 15 m past the goal: see below
    width_m: 24.0
    pair_spread_m: 12.0
    pair_count: 4
sensing:
  mode: realistic
forward_arc:
  history:
    no_return_policy: unknown
    newer_returns_count: true
    beyond_range_fill_px: 24
  guidance:
    edge_window_px: 2
    max_depth_m: 6.0
    clear_seen_free_m: 6.0
    clear_margin_per_m: 0.008
  odometry_jump_m: 0.05
  max_sideways_speed_mps: 0.5
  thin_obstacle:
    diameter_m: 0.03
ros:
  watchdog:
    odometry_timeout_s: 0.1
    depth_timeout_s: 0.5
    bad_input_hold_s: 0.5
    time_jump_hold_s: 1.0
    time_jump_tolerance_s: 0.05
  odometry:
    quaternion_norm_tolerance: 1.0e-3
    max_future_stamp_s: 0.05
