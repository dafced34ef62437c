# baselines: RAPPIDS (issue 7) and Florence, behind arcnav::Planner.
arcnav_add_library(baselines
  SOURCES
    mueller_polynomial.cc
    mueller_trajectory.cc
    mueller_feasibility.cc
    rappids_pyramid.cc
    rappids_planner.cc
    florence_motion.cc
    florence_planner.cc
  DEPS arcnav::common arcnav::perception arcnav::primitives arcnav::planning)

arcnav_add_test(mueller_test
  SOURCES
    test/mueller_polynomial_test.cc
    test/mueller_trajectory_test.cc
    test/mueller_feasibility_test.cc
  DEPS arcnav::baselines)

arcnav_add_test(rappids_test
  SOURCES
    test/rappids_pyramid_test.cc
    test/rappids_planner_test.cc
  DEPS arcnav::baselines)

arcnav_add_test(florence_test
  SOURCES
    test/florence_motion_test.cc
    test/florence_planner_test.cc
  DEPS arcnav::baselines)
