# The disaster suite (the paper's Table I): 11 scenes, 90 start-goal pairs x 5 runs x 3 planners
# = 1350 trials. Run r > 0 perturbs the start (0.5 m, 0.2 rad) by the seed.
#   arcnav campaign campaigns/disaster.yaml --out results/disaster --jobs 2
name: disaster
planners: [forward_arc, rappids, florence]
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
