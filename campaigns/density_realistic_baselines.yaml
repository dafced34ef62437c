# RAPPIDS and Florence on the density grid at 3 m/s under realistic sensing, each at its own
# defaults (a pixel without a return is free to the range, the paper's semantics: RAPPIDS
# rappids.pyramid.no_return_is_free, Florence florence.history.no_return_policy free_to_range).
#   arcnav campaign campaigns/density_realistic_baselines.yaml --out results/density_realistic_baselines --jobs 2
name: density_realistic_baselines
planners: [rappids, florence]
scenes:
  - {name: forest, densities_per_m2: [0.05, 0.075, 0.10], seeds: [1, 2, 3, 4, 5], pairs: 10}
speeds_mps: [3]
runs: 1
sensing: [realistic]
