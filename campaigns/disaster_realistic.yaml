# The disaster suite for Forward-Arc under realistic sensing with the vehicle's no_return_policy unknown.
#   arcnav campaign campaigns/disaster_realistic.yaml --out results/disaster_realistic --jobs 2
# 450 trials; run r > 0 perturbs the start (0.5 m, 0.2 rad) by the seed.
# The guidance map leaves out returns behind a depth edge and beyond 6 m, as vehicle.yaml does
# (guidance.edge_window_px, max_depth_m), and takes its odometry-jump and sideways rules
# (odometry_jump_m, max_sideways_speed_mps; docs/forward_arc.md), and the newer frames' returns
# count where an older frame answers (history.newer_returns_count; docs/perception.md), and
# a hole beside far returns only is beyond range too (history.beyond_range_fill_px), and a
# blocked guidance cell within 6 m that the history verifies free opens again (guidance.
# clear_seen_free_m, its ball grown with range by clear_margin_per_m; docs/forward_arc.md).
name: disaster_realistic_unknown
planners: [forward_arc]
scenes:
  - {name: cave1, pairs: 6}
  - {name: cave2, pairs: 8}
  - {name: industry1, pairs: 6}
  - {name: industry2, pairs: 20}
  - {name: mine, pairs: 2}
  - {name: sewer1, pairs: 6}
  - {name: sewer2, pairs: 8}
  - {name: sewer3, pairs: 6}
  - {name: sewer4, pairs: 6}
  - {name: sewer5, pairs: 12}
  - {name: sewer6, pairs: 10}
speeds_mps: [3]
runs: 5
sensing: [realistic]
overrides: {forward_arc: {history: {no_return_policy: unknown, newer_returns_count: true, beyond_range_fill_px: 24}, guidance: {edge_window_px: 2, max_depth_m: 6, clear_seen_free_m: 6, clear_margin_per_m: 0.008}, odometry_jump_m: 0.05, max_sideways_speed_mps: 0.5}}
