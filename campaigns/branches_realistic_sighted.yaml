# Forward-Arc in branch forests (thin obstacles, 1-5 cm) under realistic sensing, the vehicle's
# settings (campaigns/branches_realistic.yaml), at the speed that stops for a 3 cm branch once
# the stereo model shows it: forward_arc.thin_obstacle.diameter_m 0.03 caps the speed at
# 1.63 m/s on the simulated D455 (docs/forward_arc.md, "Thin obstacles"), and the flights are
# commanded 1.6 m/s so that their time limits are a 1.6 m/s flight's.
#   arcnav campaign campaigns/branches_realistic_sighted.yaml --out results/branches_sighted --jobs 2
# Branches thinner than 3 cm can still be hit; with only the ones it stops for:
#   arcnav campaign campaigns/branches_realistic_sighted.yaml --out results/branches_sighted_3cm \
#     --jobs 2 --set scene.forest.branches.diameter_min_m=0.03
name: branches_realistic_sighted
planners: [forward_arc]
scenes:
  - {name: forest, densities_per_m2: [0.075], branches_per_trunk: [2, 4], seeds: [1, 2, 3, 4, 5], pairs: 10}
speeds_mps: [1.6]
runs: 1
sensing: [realistic]
overrides: {forward_arc: {history: {no_return_policy: unknown, newer_returns_count: true, beyond_range_fill_px: 24}, guidance: {edge_window_px: 2, max_depth_m: 6, clear_seen_free_m: 6, clear_margin_per_m: 0.008}, odometry_jump_m: 0.05, max_sideways_speed_mps: 0.5, thin_obstacle: {diameter_m: 0.03}}}
