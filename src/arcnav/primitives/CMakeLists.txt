arcnav_add_library(primitives
  SOURCES trajectory.cc
  DEPS arcnav::common)
