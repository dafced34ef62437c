arcnav_add_library(sim
  SOURCES
    metrics.cc
    failure_mode.cc
    simulator.cc
    trial.cc
    flight.cc
    pair_check.cc
  DEPS arcnav::planners arcnav::scene arcnav::vehicle nlohmann_json::nlohmann_json)

arcnav_add_test(sim_test
  SOURCES test/trial_test.cc test/forward_arc_safety_test.cc test/guidance_trial_test.cc
    test/pair_check_test.cc test/rappids_trial_test.cc
  DEPS arcnav::sim)
