# Sensing models (src/arcnav/sim/sensing.h, docs/sensing.md): what a D455 and a VIO estimator
# do to the simulator's perfect depth and pose. These are the built-in defaults; they apply with
# `arcnav fly --sensing realistic` (or `arcnav scene ... --sensing realistic`, a campaign's
# `sensing: [ideal, realistic]`). sensing.mode is the flag's: leave it out of a file you pass
# with --config, or it must agree with --sensing.
sensing:
  depth:                                    # the fast D455 stereo model, on the rendered depth
    enabled: true
    baseline_m: 0.095                       # B: the D455's stereo baseline
    subpixel_rms_px: 0.08                   # s: Intel's RMS depth error z^2 s / (f B)
    disparity_step_px: 0.03125              # the D4xx report disparity in 1/32 px
    max_disparity_px: 126.0                 # search range: nearer than f B / 126 = 0.16 m, no match
    occlusion: true                         # the band left of a foreground edge, f B (1/z_near - 1/z_far) px
    flying_pixel_probability: 0.3           # at a depth edge (jump > edge_jump_px), a mix of both depths
    edge_jump_px: 1.0                       # [px of disparity]
    dropout_probability: 0.01               # at range 0, growing linearly to ...
    dropout_probability_at_max_range: 0.05  # ... this at the camera's max_range_m
  thin_structure:                           # what a window-based matcher loses
    enabled: true
    min_width_px: 3                         # foreground narrower than this (rows or columns) is lost
    replacement: background                 # background (matched through it) | invalid
  odometry:                                 # VIO-like drift; the planner, history, controller see it
    enabled: true
    scale_error_rms: 0.005                  # per flight, a fraction of every displacement
    position_random_walk_m_per_sqrt_m: 0.03 # per horizontal axis [m/sqrt(m) flown]
    position_random_walk_m_per_sqrt_s: 0.002 # [m/sqrt(s)]
    vertical_factor: 0.5                    # the vertical walk is the horizontal one's times this
    yaw_random_walk_rad_per_sqrt_m: 0.001   # [rad/sqrt(m)]
    yaw_random_walk_rad_per_sqrt_s: 0.003   # [rad/sqrt(s)]: 1.3 deg RMS after a minute of hover
    stop_speed_mps: 0.2                     # below this true speed the vehicle is stopped ...
    altitude_step_rate_hz: 0.1              # ... and the altitude estimate steps at this rate ...
    altitude_step_m: 0.15                   # ... by this RMS (the paper's cave crash)
    jitter_position_m: 0.003                # white noise per estimate, per axis
    jitter_yaw_rad: 0.001
    jitter_velocity_mps: 0.02
    latency_s: 0.02                         # age of the odometry the planner gets
