arcnav_add_library(planning
  SOURCES
    planner.cc
    forward_arc_planner.cc
    guidance.cc
  DEPS arcnav::common arcnav::perception arcnav::primitives)

arcnav_add_test(planning_test
  SOURCES test/forward_arc_planner_test.cc test/guidance_test.cc
  DEPS arcnav::planning)
