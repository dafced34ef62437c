cmake_minimum_required(VERSION 3.22)
project(arcnav VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ARCNAV_BUILD_TESTS "Build the GoogleTest suites" ON)
option(ARCNAV_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(ARCNAV_BUILD_CLI "Build the arcnav command line (needs the simulator)" ON)
option(ARCNAV_WITH_ROS "Build the ROS 1 node, bridge and their tests (ros/arcnav_ros)" OFF)
option(ARCNAV_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

if(ARCNAV_SANITIZE)
  # float-cast-overflow is not part of GCC's "undefined": a double out of an int's range cast
  # to int is undefined behaviour all the same (a far goal once reached one).
  add_compile_options(-fsanitize=address,undefined,float-cast-overflow -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined,float-cast-overflow)
  add_link_options(-fsanitize=address,undefined,float-cast-overflow)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nanoflann REQUIRED)
find_package(embree 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(assimp REQUIRED)
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
# The high-fidelity stereo mode's matcher (cv::StereoSGBM, sim/sgm_depth.h).
find_package(OpenCV REQUIRED COMPONENTS core calib3d imgproc)

if(ARCNAV_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(ARCNAV_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

set(ARCNAV_WARNINGS -Wall -Wextra -Wpedantic -Wno-deprecated-copy)

# arcnav_add_library(NAME SOURCES ... DEPS ...) -> target arcnav_NAME, alias arcnav::NAME.
function(arcnav_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(arcnav_${name} ${ARG_SOURCES})
  add_library(arcnav::${name} ALIAS arcnav_${name})
  set_target_properties(arcnav_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(arcnav_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_options(arcnav_${name} PRIVATE ${ARCNAV_WARNINGS})
  target_link_libraries(arcnav_${name} PUBLIC ${ARG_DEPS})
  install(TARGETS arcnav_${name} EXPORT arcnavTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
endfunction()

# arcnav_add_test(NAME SOURCES ... DEPS ...) -> GoogleTest executable, one ctest per test.
function(arcnav_add_test name)
  if(NOT ARCNAV_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_compile_options(${name} PRIVATE ${ARCNAV_WARNINGS})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    ARCNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    ARCNAV_TEST_TMPDIR="${CMAKE_CURRENT_BINARY_DIR}/${name}_tmp")
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 900)
endfunction()

# arcnav_add_benchmark(NAME SOURCES ... DEPS ...)
function(arcnav_add_benchmark name)
  if(NOT ARCNAV_BUILD_BENCHMARKS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_compile_options(${name} PRIVATE ${ARCNAV_WARNINGS})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE ARCNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endfunction()

add_subdirectory(src/arcnav/common)
add_subdirectory(src/arcnav/primitives)
add_subdirectory(src/arcnav/perception)
add_subdirectory(src/arcnav/scene)
add_subdirectory(src/arcnav/vehicle)
add_subdirectory(src/arcnav/planning)
add_subdirectory(src/arcnav/baselines)
add_subdirectory(src/arcnav/planners)
add_subdirectory(src/arcnav/sim)
add_subdirectory(src/arcnav/experiments)
if(ARCNAV_BUILD_CLI)
  add_subdirectory(src/arcnav/cli)
  add_subdirectory(web)
endif()
add_subdirectory(benchmarks)
if(ARCNAV_WITH_ROS)
  include(ros/FindArcnavRos.cmake)
  if(ARCNAV_ROS_FOUND)
    add_subdirectory(ros/arcnav_ros)
  else()
    message(WARNING "ARCNAV_WITH_ROS=ON but ROS 1 is incomplete, the ROS node is NOT built; "
                    "missing: ${ARCNAV_ROS_MISSING}. Install with: ARCNAV_WITH_ROS=1 bash scripts/setup.sh")
  endif()
endif()

install(DIRECTORY src/arcnav DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        FILES_MATCHING PATTERN "*.h" PATTERN "test" EXCLUDE)
install(DIRECTORY config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/arcnav/config)
install(DIRECTORY python/ DESTINATION ${CMAKE_INSTALL_DATADIR}/arcnav/python
        FILES_MATCHING PATTERN "*.py")
install(EXPORT arcnavTargets NAMESPACE arcnav::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/arcnav)
configure_package_config_file(cmake/arcnavConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/arcnavConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/arcnav)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/arcnavConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/arcnavConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/arcnavConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/arcnav)
