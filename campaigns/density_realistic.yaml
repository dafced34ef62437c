# Forward-Arc under realistic sensing with the vehicle's no_return_policy unknown, 3 m/s.
#   arcnav campaign campaigns/density_realistic.yaml --out results/density_realistic --jobs 2
# The guidance map leaves out returns behind a depth edge and beyond 6 m, as vehicle.yaml does
# (guidance.edge_window_px, max_depth_m), and takes its odometry-jump and sideways rules
# (odometry_jump_m, max_sideways_speed_mps; docs/forward_arc.md), and the newer frames' returns
# count where an older frame answers (history.newer_returns_count; docs/perception.md), and
# a hole beside far returns only is beyond range too (history.beyond_range_fill_px), and a
# blocked guidance cell within 6 m that the history verifies free opens again (guidance.
# clear_seen_free_m, its ball grown with range by clear_margin_per_m; docs/forward_arc.md).
name: density_realistic_unknown
planners: [forward_arc]
scenes:
  - {name: forest, densities_per_m2: [0.05, 0.075, 0.10], seeds: [1, 2, 3, 4, 5], pairs: 10}
speeds_mps: [3]
runs: 1
sensing: [realistic]
overrides: {forward_arc: {history: {no_return_policy: unknown, newer_returns_count: true, beyond_range_fill_px: 24}, guidance: {edge_window_px: 2, max_depth_m: 6, clear_seen_free_m: 6, clear_margin_per_m: 0.008}, odometry_jump_m: 0.05, max_sideways_speed_mps: 0.5}}
