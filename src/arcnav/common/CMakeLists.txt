arcnav_add_library(common
  SOURCES check.cc cpu.cc yaml_archive.cc png.cc
  DEPS Eigen3::Eigen yaml-cpp PNG::PNG)

arcnav_add_test(common_test
  SOURCES test/yaml_archive_test.cc test/png_test.cc test/time_test.cc
  DEPS arcnav::common)
