# The disaster suite for Forward-Arc under realistic sensing with no_return_policy
# free_past_blind_band (docs/perception.md).
#   arcnav campaign campaigns/disaster_realistic_past_blind_band.yaml --out results/disaster_realistic_past_blind_band --jobs 2
# 450 trials; run r > 0 perturbs the start (0.5 m, 0.2 rad) by the seed.
# The guidance map leaves out returns behind a depth edge and beyond 6 m, as vehicle.yaml does
# (guidance.edge_window_px, max_depth_m), and takes its odometry-jump and sideways rules
# (odometry_jump_m, max_sideways_speed_mps; docs/forward_arc.md), and the newer frames' returns
# count where an older frame answers (history.newer_returns_count; docs/perception.md).
name: disaster_realistic_past_blind_band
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
overrides: {forward_arc: {history: {no_return_policy: free_past_blind_band, newer_returns_count: true}, guidance: {edge_window_px: 2, max_depth_m: 6}, odometry_jump_m: 0.05, max_sideways_speed_mps: 0.5}}
