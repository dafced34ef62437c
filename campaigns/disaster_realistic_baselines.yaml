# RAPPIDS and Florence over the disaster suite at 3 m/s under realistic sensing, each at its own
# defaults (a pixel without a return is free to the range, the paper's semantics), as
# campaigns/density_realistic_baselines.yaml does on the density grid. 900 trials.
#   arcnav campaign campaigns/disaster_realistic_baselines.yaml --out results/disaster_realistic_baselines --jobs 2
name: disaster_realistic_baselines
planners: [rappids, florence]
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
