# planners: every planner by name (Forward-Arc and the baselines), built from its YAML section
# and the flight's speed, seed and vehicle radius. What the simulator, the CLI and the ROS node
# use to make a planner; it links no simulator code.
arcnav_add_library(planners
  SOURCES planner_factory.cc
  DEPS arcnav::planning arcnav::baselines yaml-cpp)

arcnav_add_test(planners_test
  SOURCES test/planner_factory_test.cc
  DEPS arcnav::planners)
