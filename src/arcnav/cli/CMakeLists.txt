# The arcnav command line: one binary, one file per subcommand.

# The replay page's script, bundled by web/CMakeLists.txt: where replay.cc looks for it.
set(ARCNAV_REPLAY_BUNDLE_DEFINITIONS
  ARCNAV_REPLAY_BUNDLE_BUILD="${PROJECT_BINARY_DIR}/web/replay.js"
  ARCNAV_REPLAY_BUNDLE_INSTALL="${CMAKE_INSTALL_FULL_DATADIR}/arcnav/web/replay.js")

add_executable(arcnav main.cc python_plot.cc version_command.cc
  fly_command.cc
  snapshot.cc
  replay.cc
  bench_command.cc
  config_command.cc
  campaign_command.cc
  scene_files.cc
  scene_command.cc
  primitives_command.cc
  report_command.cc)
target_compile_options(arcnav PRIVATE ${ARCNAV_WARNINGS})
target_link_libraries(arcnav PRIVATE arcnav::common arcnav::primitives CLI11::CLI11 spdlog::spdlog
  arcnav::scene arcnav::sim arcnav::experiments ZLIB::ZLIB)
set_target_properties(arcnav PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_compile_definitions(arcnav PRIVATE
  ARCNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ARCNAV_SOURCE_PYTHON_DIR="${PROJECT_SOURCE_DIR}/python"
  ARCNAV_INSTALL_PYTHON_DIR="${CMAKE_INSTALL_FULL_DATADIR}/arcnav/python"
  ${ARCNAV_REPLAY_BUNDLE_DEFINITIONS})
install(TARGETS arcnav RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The revision the binary is built from (the campaign records' git_rev), refreshed on every
# build: read at run time it named whatever the source tree held then.
set(ARCNAV_GIT_REVISION_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
add_custom_target(arcnav_git_revision
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${ARCNAV_GIT_REVISION_DIR}/arcnav_git_revision.h
          -P ${PROJECT_SOURCE_DIR}/cmake/git_revision.cmake
  BYPRODUCTS ${ARCNAV_GIT_REVISION_DIR}/arcnav_git_revision.h
  VERBATIM)
add_dependencies(arcnav arcnav_git_revision)
target_include_directories(arcnav PRIVATE ${ARCNAV_GIT_REVISION_DIR})

# The report end to end: a tiny campaign, then `arcnav report` on it (needs the arcnav binary).
arcnav_add_test(report_test
  SOURCES test/report_test.cc
  DEPS arcnav::common nlohmann_json::nlohmann_json)
if(TARGET report_test)
  add_dependencies(report_test arcnav)
  target_compile_definitions(report_test PRIVATE ARCNAV_BINARY="$<TARGET_FILE:arcnav>")
endif()

# `arcnav campaign` and `arcnav merge` as a user runs them (needs the arcnav binary).
arcnav_add_test(campaign_command_test
  SOURCES test/campaign_command_test.cc
  DEPS arcnav::common nlohmann_json::nlohmann_json)
if(TARGET campaign_command_test)
  add_dependencies(campaign_command_test arcnav)
  target_compile_definitions(campaign_command_test PRIVATE ARCNAV_BINARY="$<TARGET_FILE:arcnav>")
endif()

# `arcnav scene --sensing` and `arcnav fly --sensing` (needs the arcnav binary).
arcnav_add_test(sensing_command_test
  SOURCES test/sensing_command_test.cc
  DEPS arcnav::common nlohmann_json::nlohmann_json)
if(TARGET sensing_command_test)
  add_dependencies(sensing_command_test arcnav)
  target_compile_definitions(sensing_command_test PRIVATE ARCNAV_BINARY="$<TARGET_FILE:arcnav>")
endif()

arcnav_add_test(scene_files_test
  SOURCES test/scene_files_test.cc scene_files.cc
  DEPS arcnav::scene)

# The replay writer on real flights (the page's data decoded and checked), and `arcnav fly`
# without the page script (the flight still succeeds and says why there is no replay).
arcnav_add_test(replay_test
  SOURCES test/replay_test.cc replay.cc
  DEPS arcnav::sim arcnav::scene ZLIB::ZLIB nlohmann_json::nlohmann_json)
if(TARGET replay_test)
  add_dependencies(replay_test arcnav)
  target_compile_definitions(replay_test PRIVATE ARCNAV_BINARY="$<TARGET_FILE:arcnav>"
    ${ARCNAV_REPLAY_BUNDLE_DEFINITIONS})
endif()
