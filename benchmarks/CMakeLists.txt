# benchmarks: Google Benchmark programs, one per hot path

arcnav_add_benchmark(perception_benchmark
  SOURCES perception_benchmark.cc
  DEPS arcnav::perception nanoflann::nanoflann)

arcnav_add_benchmark(scene_benchmark
  SOURCES scene_benchmark.cc
  DEPS arcnav::scene)

arcnav_add_benchmark(vehicle_benchmark
  SOURCES vehicle_benchmark.cc
  DEPS arcnav::vehicle)

arcnav_add_benchmark(primitives_benchmark
  SOURCES primitives_benchmark.cc
  DEPS arcnav::primitives)

arcnav_add_benchmark(rappids_benchmark
  SOURCES rappids_benchmark.cc
  DEPS arcnav::baselines)

arcnav_add_benchmark(florence_benchmark
  SOURCES florence_benchmark.cc
  DEPS arcnav::baselines)

arcnav_add_benchmark(disaster_benchmark
  SOURCES disaster_benchmark.cc
  DEPS arcnav::scene arcnav::planning)

arcnav_add_benchmark(sim_benchmark
  SOURCES sim_benchmark.cc
  DEPS arcnav::sim)

arcnav_add_benchmark(sensing_benchmark
  SOURCES sensing_benchmark.cc
  DEPS arcnav::sim)
