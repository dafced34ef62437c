# A campaign small enough for a quick check: 2 planners x 2 pairs of a small-density forest.
#   arcnav campaign campaigns/smoke.yaml --out /tmp/smoke --jobs 2
name: smoke
planners: [forward_arc, florence]
scenes:
  - {name: forest, densities_per_m2: [0.05], seeds: [1], pairs: [0, 5]}
speeds_mps: [3]
runs: 1
