# Depth history (NanoMap semantics; docs/perception.md, src/arcnav/perception/depth_history.h).
# Defaults; load with LoadOptions<DepthHistoryOptions>(node, "depth_history").
history_s: 1.0               # window [s]; a frame exactly history_s older than the newest is dropped
max_frames: 30               # hard cap on frames kept (~0.48 MB each at 424x240)
no_return_policy: free_to_range   # free_to_range (paper's simulation) | unknown (real D455 dropouts) | free_past_blind_band
occlusion_margin_m: 0.1      # a point must be this much nearer than the measured depth to be free
# self_radius_m (points this close to a frame's camera count as seen free) is the vehicle's
# radius, vehicle.radius_m; the planner that owns the history sets it.
