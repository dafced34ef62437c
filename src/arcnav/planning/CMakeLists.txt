arcnav_add_library(planning
  SOURCES
    planner.cc
    forward_arc_planner.cc
  DEPS arcnav::common arcnav::perception arcnav::primitives)
