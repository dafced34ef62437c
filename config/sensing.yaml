# Sensing models (src/arcnav/sim/sensing.h, docs/sensing.md): what a D455 and a VIO estimator
# do to the simulator's perfect depth and pose. These are the built-in defaults; they apply with
# `arcnav fly --sensing realistic` (or `arcnav scene ... --sensing realistic`, a campaign's
# `sensing: [ideal, realistic]`). sensing.mode is the flag's: leave it out of a file you pass
# with --config, or it must agree with --sensing.
sensing:
  depth:                                    # the D455 stereo model
    enabled: true
    model: fast                             # fast (on the rendered depth, the keys below and
                                            # thin_structure) | sgm (an IR pair matched by
                                            # OpenCV's SGBM, section sgm; slow: for checks)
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
    min_width_px: 4                         # foreground narrower than this (rows or columns) is lost (4: no kinder than SGM)
    replacement: background                 # background (matched through it) | invalid
  sgm:                                      # depth.model sgm (src/arcnav/sim/sgm_depth.h)
    projector:                              # a fixed dot pattern from the left imager's centre
      enabled: true
      dot_pitch_px: 3.0                     # jittered grid of the projector [px of the image]
      dot_probability: 0.7                  # share of the grid's cells with a dot
      dot_sigma_px: 0.6                     # Gaussian radius of a dot [px]
      power_grey_at_1m: 160.0               # grey level of a dot's centre at 1 m; falls as 1/r^2
      seed: 455                             # the pattern (the same in every trial)
    ambient_grey: 40.0                      # ambient light on a surface [grey levels of 255]
    texture_contrast: 0.0                   # a stand-in for the scenes' texture (they have none)
    texture_scale_m: 0.05                   # its feature size
    noise_rms_grey: 2.0                     # sensor noise on both images
    supersample: 2                          # samples per pixel and axis (box-filtered)
    matcher:                                # cv::StereoSGBM's parameters
      block_size_px: 7
      num_disparities: 128                  # nearest z = f B / 128 = 0.16 m
      p1_per_pixel: 8                       # P1 = 8 block^2
      p2_per_pixel: 32                      # P2 = 32 block^2
      disp12_max_diff_px: 1                 # left-right check
      uniqueness_ratio: 10                  # [%]
      speckle_window_px: 100
      speckle_range_px: 2
      pre_filter_cap: 63
      mode: sgbm                            # sgbm | hh | sgbm_3way | hh4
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
