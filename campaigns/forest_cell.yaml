# The paper's reference cell: rho = 0.075 trunks/m^2 at 3 m/s, 5 forest seeds x 10 pairs.
name: forest_cell
planners: [forward_arc]
scenes:
  - {name: forest, densities_per_m2: [0.075], seeds: [1, 2, 3, 4, 5], pairs: 10}
speeds_mps: [3]
runs: 1
