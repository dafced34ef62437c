# RAPPIDS baseline (Bucki, Lee, Mueller, RA-L 2020) with the paper's adaptations; see
# docs/rappids.md and src/arcnav/baselines/rappids_planner.h. Defaults: DESIGN §6.
rappids:
  # speed_mps (the desired cruise speed) is the flight's: `arcnav fly --speed`
  reference_speed_mps: 1.8       # ranges scale by speed/reference; unscaled they cruise at 2.1 m/s uncapped [m/s]
  depth_speed_exponent: 0.5      # depth scale k_d = (speed/reference)^exponent; durations scale by k_d*reference/speed
  depth_min_m: 1.5               # candidate depth range along the optical axis, before scaling [m]
  depth_max_m: 3.0
  duration_min_s: 2.0            # candidate duration range, before scaling [s]
  duration_max_s: 3.0
  budget_candidates: 500         # candidates per depth frame (deterministic budget)
  # seed (of the candidate stream, std::mt19937_64) is the flight's: `arcnav fly --seed`
  camera_rate_hz: 30.0           # replanning on every depth frame [Hz]
  # r_phys, the physical radius, is the vehicle's: vehicle.radius_m (0.3 m)
  yaw_min_speed_mps: 0.3         # yaw tracks velocity above this horizontal speed [m/s]
  goal_tolerance_m: 0.2          # committed end this close to the goal: goal reached [m]
  goal_candidate_fraction: 0.1   # share of candidates ending at the goal when it is within reach
  max_speed_ratio: 1.0           # candidates whose peak speed exceeds this × speed_mps are rejected
  collision:
    r_plan_m: 0.46               # planning radius: margin to pyramid faces [m]
    min_collision_distance_m: 1.25 # trajectory parts nearer than this depth are not checked [m]
    buffer_px: 2                 # search buffer [px]
    no_return_is_free: true      # 0 (no return) = free up to the sensing range
    max_pyramids_per_section: 8  # pyramids one depth-monotonic section may pass through; more = blocked
  limits:
    thrust_min_mps2: 0.0         # mass-normalized thrust range [m/s^2]
    thrust_max_mps2: 30.0
    body_rate_max_radps: 20.0    # roll/pitch body-rate limit [rad/s]
    min_section_s: 0.02          # Mueller's recursion stops below this section length [s]
    gravity_mps2: 9.81
