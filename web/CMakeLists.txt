# The replay page's script (docs/replay.md): web/src and three.js bundled by esbuild into
# ${PROJECT_BINARY_DIR}/web/replay.js, which `arcnav fly` inlines into replay.html. The npm
# packages come from `npm ci` in web/ (scripts/setup.sh). Without them the build goes on: the
# bundle is left out, the reason is written to replay.js.missing, and arcnav says so when it
# skips a replay.
set(ARCNAV_REPLAY_BUNDLE ${PROJECT_BINARY_DIR}/web/replay.js)
find_program(ARCNAV_NODE NAMES node nodejs)
file(GLOB ARCNAV_WEB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.js)
add_custom_command(
  OUTPUT ${ARCNAV_REPLAY_BUNDLE}
  COMMAND ${CMAKE_COMMAND} -DNODE=${ARCNAV_NODE} -DWEB_DIR=${CMAKE_CURRENT_SOURCE_DIR}
          -DOUT=${ARCNAV_REPLAY_BUNDLE} -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/bundle.cmake
  DEPENDS ${ARCNAV_WEB_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs
          ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json ${CMAKE_CURRENT_SOURCE_DIR}/cmake/bundle.cmake
  COMMENT "Bundling the replay page (three.js, esbuild) -> web/replay.js"
  VERBATIM)
add_custom_target(replay_bundle ALL DEPENDS ${ARCNAV_REPLAY_BUNDLE})
add_dependencies(arcnav replay_bundle)
install(FILES ${ARCNAV_REPLAY_BUNDLE} DESTINATION ${CMAKE_INSTALL_DATADIR}/arcnav/web OPTIONAL)

# The page in a real browser: a forest and a disaster replay opened from file:// in headless
# Chromium (Debian's), no console errors, the timeline moves the vehicle, screenshots not blank.
if(ARCNAV_BUILD_TESTS AND TARGET arcnav)
  if(ARCNAV_NODE)
    set(ARCNAV_REPLAY_TEST_COMMAND ${ARCNAV_NODE})
  else()
    set(ARCNAV_REPLAY_TEST_COMMAND /bin/sh -c
        "echo 'replay_page_test: Node.js was not found when configuring; run scripts/setup.sh and reconfigure' >&2; exit 1")
  endif()
  add_test(NAME replay_page_test
    COMMAND ${ARCNAV_REPLAY_TEST_COMMAND} ${CMAKE_CURRENT_SOURCE_DIR}/test/replay_page_test.mjs
            --arcnav $<TARGET_FILE:arcnav> --bundle ${ARCNAV_REPLAY_BUNDLE}
            --work ${CMAKE_CURRENT_BINARY_DIR}/replay_page_test_tmp)
  set_tests_properties(replay_page_test PROPERTIES TIMEOUT 600 LABELS browser)
endif()
