# Florence baseline (Florence, Carter, Tedrake WAFR 2016; NanoMap ICRA 2018) as the paper ran it
# (no "dolphin" oscillation, no z-modulating motions); see docs/florence.md and
# src/arcnav/baselines/florence_planner.h. Defaults: DESIGN §6.
florence:
  # speed_mps (v_des, also the speed limit of every motion) is the flight's: `arcnav fly --speed`
  period_s: 0.03333333333333333  # planning period: one round per 30 Hz depth frame [s]
  horizon_s: 1.5                 # motion horizon T [s]
  samples: 20                    # collision samples per motion
  jerk_ramp_s: 0.2               # jerk ramp to the commanded acceleration [s]
  accel_base_mps2: 3.0           # a_max(v) = min(accel_max, accel_base + accel_gain*|v_h|) [m/s^2]
  accel_gain_per_s: 1.0          # [1/s]
  accel_max_mps2: 8.0            # [m/s^2]
  circle_radii: [1.0, 0.6, 0.4, 0.15]  # circles of accelerations, fractions of a_max
  circle_headings: 16            # headings per circle (2 + 4*16 = 66 motions)
  goal_gain_per_s: 2.0           # goal-seeking acceleration = sat(gain*(v_des*g_hat - v_h), a_max) [1/s]
  robot_radius_m: 0.45           # robot sphere (0.3 m) plus tracking margin [m]
  depth_sigma_m: 0.05            # depth noise std: depth_sigma_m + depth_sigma_per_m2*z^2 [m]
  depth_sigma_per_m2: 0.002      # [1/m]
  uncertainty:                   # propagated to older frames (sigma^2 grows per edge)
    sigma_per_frame_m: 0.01      # per-frame random walk std [m]
    drift_per_m: 0.02            # std per metre of relative translation
    drift_per_rad: 0.02          # std per radian of relative rotation, times the depth
  p_fov: 0.5                     # behind / outside the view / beyond range
  p_occluded: 0.999              # occluded
  goal_weight: 1.0               # objective (goal_weight*progress + speed_weight*speed)*(1-P) - collision_weight*P
  speed_weight: 1.0
  collision_weight: 10000.0
  emergency_threshold: 0.6       # emergency stop when every motion's P >= this
  emergency_tilt_rad: 1.0471975511965976  # 60 deg: braking at g*tan(tilt)
  gravity_mps2: 9.81
  yaw_min_speed_mps: 0.3         # yaw tracks the velocity heading above this speed [m/s]
  goal_tolerance_m: 1.0          # terminal stop this close to the goal [m]
  history:
    history_s: 1.0               # 30 frames at 30 Hz (the paper)
    max_frames: 30
    no_return_policy: free_to_range
    occlusion_margin_m: 0.1
    answer_rule: nanomap         # NanoMap's rule (the newest frame that sees the point free)
