# Forward-Arc planner (the paper §III; docs/forward_arc.md). These are the built-in defaults;
# a test checks that this file matches them. Use it as a starting point:
#   arcnav fly --config config/forward_arc.yaml --set forward_arc.collision_radius_m=0.7
forward_arc:
  library:
    # speed_mps (v_x) is the flight's: `arcnav fly --speed`, a campaign's speeds_mps
    omega_count: 15              # odd: keeps omega = 0
    max_lateral_accel_mps2: 3.0  # |omega| <= a_lat / v_x ...
    max_yaw_rate_radps: 1.5      # ... and <= this
    vz_values_mps: [0.0]         # the paper removed z primitives in simulation
    duration_s: 2.0              # T
    yaw_ramp_s: 0.3              # Yang's yaw-rate ramp
    sample_spacing_m: 0.15       # <= r_coll / 2
    stop:
      max_decel_mps2: 5.0
      max_jerk_mps3: 20.0
      min_duration_s: 0.5
      max_duration_s: 10.0
      yaw_ramp_s: 0.3
  period_s: 0.083333333333333329  # t_p = 1/12 s (12 Hz)
  round_slack_s: 0.01           # a round this late or early plans from its nominal time (last commit + k t_p)
  pin_tolerance_m: 0.02         # this far inside a pass's radius: plan at the radius the vehicle is free at
  pin_tolerance_slow_m: 0.1     # the same up to narrow.speed_mps (a turn in place shows the walls beside it nearer)
  collision_radius_m: 0.6        # r_coll: vehicle sphere 0.3 m + margins
  history:
    history_s: 1.0               # 30 frames at 30 Hz
    max_frames: 30
    no_return_policy: free_to_range  # or: unknown, free_past_blind_band (docs/perception.md)
    occlusion_margin_m: 0.1
    answer_rule: held_view       # a frame answers only for samples whose r_coll-ball it holds;
                                 # near field (r_coll / sin narrowest half-angle): every kept
                                 # frame's points count; nanomap = the paper's rule
    max_keyframes: 10            # frames kept past the 1 s window when the camera moved/turned
    keyframe_spacing_m: 0.75
    keyframe_angle_rad: 0.5
    keyframe_max_age_s: 10.0
    confirm_frames: 0            # > 0: a return at a depth edge the frames before saw through is no obstacle
    confirm_window_px: 2
    confirm_tolerance_m: 0.1     # + confirm_tolerance_per_m2 * z^2
    confirm_tolerance_per_m2: 0.02
    newer_returns_count: false   # true: where an older frame answers, the newer frames' returns near p count too (thin obstacles seen late)
    held_view_sees_inside: false # true: a frame answers only where no return nearer its camera hides part of the ball (docs/perception.md)
  goal_tolerance_m: 1.0
  check_all_primitives: false    # true: check the whole library (the same choice; kept details always do)
  recovery_yaw_rate_radps: 1.5   # arcnav extension: turn in place when stuck (<= library.max_yaw_rate_radps); 0 = paper
  goal_approach_min_speed_mps: 1.0  # arcnav extension: slow down near the goal so arcs can turn onto it; 0 = paper
  guidance:                      # arcnav extension: cost-to-go on a map of all returns seen (docs/forward_arc.md)
    enabled: true                # false: the paper's straight-line cost
    cell_m: 0.25
    margin_m: 20.0               # map: the (x, y) box of vehicle and goal grown by this
    band_m: 0.4                  # returns within this of the flight altitude block their cell
    z_extent_m: 8.0              # altitude span kept per cell (32 slices)
    pixel_stride: 2
    edge_window_px: 0            # > 0: leave out returns with a nearer one this many pixels beside them
    edge_jump_fraction: 0.1      # ... nearer by this fraction of their depth (flying pixels; vehicle.yaml: 2)
    max_depth_m: 0.0             # > 0: leave out returns farther than this (stereo noise; vehicle.yaml: 6)
    replan_period_s: 0.5
    switch_margin_m: 2.0         # a new path must be this much shorter to replace an open one
    leave_distance_m: 2.0
    min_progress_m: 0.5          # no primitive lowers the cost-to-go this much: stop and turn
    min_bend_rad: 0.6            # slow down before a bend out of sight sharper than this
    stall_s: 10.0                # no 1 m of progress for this long: close the path ahead
    stall_block_m: 3.0
  max_backward_speed_mps: 0.1    # arcnav: reject primitives that swing backwards faster than this
  max_sideways_speed_mps: 0.0    # arcnav: reject primitives moving more than 45° off their heading faster than this (0 = off; vehicle.yaml: 0.5)
  narrow:                        # arcnav: nothing feasible makes progress -> check the library again, slower and closer
    enabled: true
    speed_mps: 1.0
    collision_radius_m: 0.45     # vehicle sphere 0.3 m + tracking, sampling, depth (<= 0.15 m)
    adaptive_max_speed_mps: 3.0  # with adaptive speed: levels of min(cap, this) down to speed_mps (0 = speed_mps only)
  adaptive_speed:                # arcnav: several forward speeds up to --speed (the cap), fastest feasible wins
    enabled: false               # experimental until it meets its campaign targets (docs/forward_arc.md)
    speed_fractions: [1.0, 0.75, 0.5, 0.3]  # of the cap, fastest first; below min_speed_mps dropped
    min_speed_mps: 1.0
    slower_margin_m: 1.0         # a slower level wins only if its cost is lower by more than this
    lookahead_m: 6.0             # a level checks min(duration_s, lookahead_m / v) ahead
    min_blend_s: 0.8             # starts from below min_speed_mps blend as fast as the stop's limits allow
    slow_for_bends: false        # lower the cap before a bend out of sight (as fixed speed); false: the levels take it
    goal_turn_margin: 3.0        # the cap comes down for the goal in sight as its bearing asks (arcs of d / (2 sin|b| margin)); 0: d / 4, as fixed speed
  thin_obstacle:                 # arcnav: cap the speed so that the thinnest obstacle is stopped for once seen
    diameter_m: 0.0              # its diameter [m]; 0 = off (docs/forward_arc.md, "Thin obstacles")
    window_px: 4.0               # the matcher loses what is narrower than this (sensing.thin_structure.min_width_px)
    latency_s: 0.05              # a frame's interval and latency
  odometry_jump_m: 0.0           # arcnav: an estimate that jumps by more than this [m] moves the history's older frames and the reference with it (0 = off)
