# The arcnav command line: one binary, one file per subcommand.
add_executable(arcnav main.cc python_plot.cc version_command.cc
  fly_command.cc
  snapshot.cc
  bench_command.cc
  config_command.cc
  campaign_command.cc
  scene_files.cc
  scene_command.cc
  primitives_command.cc)
target_compile_options(arcnav PRIVATE ${ARCNAV_WARNINGS})
target_link_libraries(arcnav PRIVATE arcnav::common arcnav::primitives CLI11::CLI11 spdlog::spdlog
  arcnav::scene arcnav::sim arcnav::experiments)
set_target_properties(arcnav PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_compile_definitions(arcnav PRIVATE
  ARCNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ARCNAV_SOURCE_PYTHON_DIR="${PROJECT_SOURCE_DIR}/python"
  ARCNAV_INSTALL_PYTHON_DIR="${CMAKE_INSTALL_FULL_DATADIR}/arcnav/python")
install(TARGETS arcnav RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
