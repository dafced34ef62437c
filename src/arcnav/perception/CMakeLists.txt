arcnav_add_library(perception
  SOURCES depth_frame.cc depth_camera_options.cc depth_history.cc
  DEPS arcnav::common)
# The pyramid's leaf boxes (LeafBoxesBody and its helpers) vectorise only when a float compare may
# be if-converted: no code here reads floating-point exception flags.
set_source_files_properties(depth_history.cc PROPERTIES COMPILE_OPTIONS -fno-trapping-math)

arcnav_add_test(perception_test
  SOURCES test/depth_frame_test.cc test/depth_history_test.cc
  DEPS arcnav::perception)
