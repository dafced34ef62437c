arcnav_add_library(planning
  SOURCES planner.cc
  DEPS arcnav::common arcnav::perception)
