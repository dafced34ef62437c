# Scene options for `arcnav scene forest --config config/forest.yaml` (SceneOptions,
# src/arcnav/scene/scene_registry.h). Every key is optional; these are the defaults.
forest:
  density_per_m2: 0.1      # rho, trunks per m^2 of free area (the paper: 0.05-0.10)
  trunk_diameter_m: 0.75   # the paper's trunks
  trunk_height_m: 10.0
  min_spacing_m: 0.0       # Poisson-disk spacing; 0 = auto (pi d^2/4 rho = 0.27)
  goal_distance_m: 70.0    # start to goal (the paper)
  length_m: 90.0           # forest extent along x
  width_m: 60.0            # forest extent along y
  pair_spread_m: 45.0      # starts spread over this much y
  clear_radius_m: 2.0      # no trunk surface this close to a start or goal
  altitude_m: 1.5          # start and goal height
  pair_count: 10           # start-goal pairs per forest seed
  branches:                # thin obstacles on the trunks (docs/sensing.md); none by default
    per_trunk: 0.0         # mean branches per trunk (`arcnav fly --branches`, a campaign's branches_per_trunk)
    diameter_min_m: 0.01   # diameter uniform in [min, max]: 1-5 cm
    diameter_max_m: 0.05
    length_min_m: 0.5      # length beyond the trunk's surface, uniform in [min, max]
    length_max_m: 1.5
    z_min_m: 0.5           # root height on the trunk's axis, uniform in [min, max]
    z_max_m: 3.0
    max_elevation_rad: 0.6 # elevation from horizontal, uniform in [-max, max]; azimuth uniform
