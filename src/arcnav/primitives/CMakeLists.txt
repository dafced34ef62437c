arcnav_add_library(primitives
  SOURCES forward_arc.cc stop.cc library.cc schedule.cc
  DEPS arcnav::common)

arcnav_add_test(primitives_test
  SOURCES test/forward_arc_test.cc test/stop_test.cc test/library_test.cc
          test/schedule_test.cc
  DEPS arcnav::primitives)
