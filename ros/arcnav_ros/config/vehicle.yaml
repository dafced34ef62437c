# A starting point for a real vehicle (README "Flying arcnav on a vehicle (ROS 1)"):
# a RealSense D455 depth stream at 424x240 and the planner a little more conservative than in
# simulation. Camera extrinsics X_BC of the depth optical frame in the body (FLU) frame; set
# them to your mount, or use tf (arcnav_node ~use_tf:=true).
camera:
  intrinsics:
    min_range_m: 0.4   # D455: nearer depths are dropped, i.e. read as no return (below)
    max_range_m: 8.0   # D455 depth is noisy beyond ~8 m
  p_BC_m: [0.10, 0.0, 0.02]
  rpy_BM_rad: [0.0, 0.0, 0.0]
forward_arc:
  library:                           # the speed is the node's ~speed_mps (vehicle.launch: speed)
    vz_values_mps: [-0.5, 0.0, 0.5]  # a few z primitives on hardware (DESIGN §3)
  collision_radius_m: 0.8
  history:
    # unknown, not free_to_range (the simulator's default): a D455 reports 0 ("no return") not
    # only where nothing lies within range but also where something is there that it cannot
    # match: random dropouts, the occlusion band beside the left edge of every foreground
    # object, textureless or sunlit surfaces, branches it drops, and anything nearer than
    # min_range_m. free_to_range would call such a ray free up to max_range_m, i.e. call the
    # obstacle on it free space; unknown counts the ray's points as not seen (occluded), so
    # only space in front of a measured surface is free (docs/perception.md, docs/sensing.md).
    # The price: with nothing behind it to return (open sky at the horizon, a clearing wider
    # than the far returns) the space at the camera's own height is never seen free, and the
    # vehicle comes to rest there. free_past_blind_band flies such places and keeps out of the
    # blind band, but calls free whatever returns nothing past min_range_m (a textureless,
    # sunlit or black surface, the invalid pixels about a thin branch: in the simulator's
    # branch forests it collides more often than unknown): choose it only where the scene
    # cannot hold such things.
    no_return_policy: unknown
    # A branch the D455 loses at a distance shows only as the vehicle comes near: where an older
    # frame that saw through it answers, the newer frames' returns near the point count too
    # (docs/perception.md, "A thin obstacle seen late").
    newer_returns_count: true
    # The horizon past a far floor: a pixel without a return that lies within 24 px of a
    # beyond-range return (a reading above max_range_m) and has no reading within range that
    # near counts as beyond range too, free to the range. Looking across an open hall or out of a
    # forest, the floor returns beyond the range up to where the D455 stops (about 20 m: 17 px
    # below the horizon at 1.6 m above it, fy 212.5) and nothing at the camera's own height,
    # which unknown alone never sees free (docs/perception.md, "The horizon past a far floor").
    # A hole beside a reading within range (a dropout on a wall, an occlusion band, a lost
    # branch in front of a near background) stays unknown; so does a frame with no far reading.
    beyond_range_fill_px: 24
  guidance:
    # Leave returns behind a depth edge out of the guidance map: stereo mixes every edge with
    # its background (flying pixels), and the map keeps what it is given for the whole flight,
    # so those points would close the gaps between trunks and send the vehicle wandering. The
    # depth history, which decides what is safe, still sees every return (docs/forward_arc.md).
    edge_window_px: 2
    # And returns beyond 6 m: stereo error grows as z² (0.27 m RMS at 8 m), and far returns of a
    # floor or ceiling scatter into the flight altitude and close a tunnel that is open.
    max_depth_m: 6.0
    # The map keeps every return for the whole flight; what stereo's flying pixels and a drifting
    # estimate put in it closes passages that are open. So within 6 m of the vehicle a blocked
    # cell whose space the depth history now verifies free opens again: the newest frame sees its
    # centre, and no return lies in a ball that holds the cell (0.22 m) grown by 0.008 d² at the
    # cell's distance d (twice the D455's RMS depth error at 424x240, 0.004 d²), so a far
    # obstacle's scattered returns do not let the ball pass beside it (docs/forward_arc.md,
    # "Clearing what the history sees free").
    clear_seen_free_m: 6.0
    clear_margin_per_m: 0.008
  # A VIO estimate can jump (a relocalisation, an altitude step during a stop): a position
  # jump of more than 5 cm that the estimate's own velocities do not explain moves the depth
  # history's older frames and the committed reference with it, so the vehicle stays where
  # it physically is (docs/forward_arc.md, "Odometry jumps").
  odometry_jump_m: 0.05
  # Do not slide sideways out of the camera's view: a primitive whose velocity points more
  # than 45 degrees off its heading faster than 0.5 m/s is rejected (docs/forward_arc.md,
  # "Sideways swings").
  max_sideways_speed_mps: 0.5
  # Fly no faster than stops for a 3 cm branch once the camera shows it: the D455 at 424x240
  # (f = 212.5 px) with a 4 px matching window sees 3 cm within 1.59 m, which caps the speed at
  # 1.63 m/s (docs/forward_arc.md, "Thin obstacles"). Thinner branches can still be hit at that
  # speed; 0.02 caps it at 0.91 m/s. Measure your matcher's window (window_px) on your sensor.
  thin_obstacle:
    diameter_m: 0.03
  narrow:                            # the slow pass for narrow passages (docs/ros.md)
    speed_mps: 0.5
    collision_radius_m: 0.6
    adaptive_max_speed_mps: 0.0      # the slow pass stays one, with adaptive speed too
ros:
  watchdog:
    odometry_timeout_s: 0.1
    depth_timeout_s: 0.3
    bad_input_hold_s: 0.5
    time_jump_hold_s: 1.0
    time_jump_tolerance_s: 0.05  # a ROS clock step this far off the real one is a jump
  odometry:                      # every message is checked (docs/ros.md "Safety behaviour")
    quaternion_norm_tolerance: 1.0e-3  # |norm - 1| beyond: rejected, not normalised
    max_future_stamp_s: 0.05     # a stamp further ahead of the node's clock: rejected
