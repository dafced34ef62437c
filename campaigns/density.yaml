# The paper's density campaign (§IV-C): speeds x densities x planners x (5 forest seeds x 10
# pairs) = 4 x 3 x 3 x 50 = 1800 trials.
#   arcnav campaign campaigns/density.yaml --out results/density --jobs 2
name: density
planners: [forward_arc, rappids, florence]
scenes:
  - {name: forest, densities_per_m2: [0.05, 0.075, 0.10], seeds: [1, 2, 3, 4, 5], pairs: 10}
speeds_mps: [2, 3, 4, 5]
runs: 1
