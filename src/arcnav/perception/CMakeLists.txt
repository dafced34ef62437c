arcnav_add_library(perception
  SOURCES depth_frame.cc depth_camera_options.cc depth_history.cc
  DEPS arcnav::common)

arcnav_add_test(perception_test
  SOURCES test/depth_frame_test.cc test/depth_history_test.cc
  DEPS arcnav::perception)
