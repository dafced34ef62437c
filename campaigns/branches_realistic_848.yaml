# Forward-Arc in branch forests (thin obstacles, 1-5 cm) under realistic sensing with the D455
# at 848x480 (config/d455_848x480.yaml: f = 425 px), the vehicle's settings
# (campaigns/branches_realistic_sighted.yaml) with their pixel widths doubled (the fill's 48 px,
# the guidance's 4 px edge window) and the clearing's margin halved (the depth error is half),
# stopping for a 1 cm branch once the stereo model shows it: forward_arc.thin_obstacle
# diameter_m 0.01 caps the speed at 0.63 m/s at f = 425 px (a 1 cm branch is 4 px wide inside
# 1.06 m), and the flights are commanded 0.6 m/s. Four pairs per seed (40 trials): a flight
# here costs about 45 s of one core, three times a 424x240 one at 1.6 m/s.
#   arcnav campaign campaigns/branches_realistic_848.yaml --config config/d455_848x480.yaml \
#     --out results/branches_848 --jobs 2
name: branches_realistic_848
planners: [forward_arc]
scenes:
  - {name: forest, densities_per_m2: [0.075], branches_per_trunk: [2, 4], seeds: [1, 2, 3, 4, 5], pairs: 4}
speeds_mps: [0.6]
runs: 1
sensing: [realistic]
overrides: {forward_arc: {history: {no_return_policy: unknown, newer_returns_count: true, beyond_range_fill_px: 48}, guidance: {edge_window_px: 4, max_depth_m: 6, clear_seen_free_m: 6, clear_margin_per_m: 0.004}, odometry_jump_m: 0.05, max_sideways_speed_mps: 0.5, thin_obstacle: {diameter_m: 0.01}}}
