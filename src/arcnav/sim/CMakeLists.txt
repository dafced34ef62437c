arcnav_add_library(sim
  SOURCES
    metrics.cc
    failure_mode.cc
    simulator.cc
    trial.cc
    flight.cc
    pair_check.cc
    sensing.cc
    sgm_depth.cc
  DEPS arcnav::planners arcnav::scene arcnav::vehicle nlohmann_json::nlohmann_json)
# The high-fidelity stereo mode's matcher; OpenCV stays out of the public headers.
target_link_libraries(arcnav_sim PRIVATE opencv_core opencv_calib3d opencv_imgproc)
target_include_directories(arcnav_sim SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# The stereo model's passes are branch-free loops over rows; these let GCC vectorise them (as
# for the depth camera, scene/CMakeLists.txt). No contraction: AVX-512F has fused multiply-adds
# of its own, and the model's AVX-512 variant must compute the baseline's bits.
set_source_files_properties(sensing.cc PROPERTIES COMPILE_OPTIONS
                            "-fno-math-errno;-fno-trapping-math;-ffp-contract=off")

arcnav_add_test(sim_test
  SOURCES test/trial_test.cc test/forward_arc_safety_test.cc test/guidance_trial_test.cc
    test/pair_check_test.cc test/rappids_trial_test.cc
  DEPS arcnav::sim)

arcnav_add_test(sensing_test SOURCES test/sensing_test.cc test/sensing_flight_test.cc
    test/sgm_depth_test.cc
  DEPS arcnav::sim)

# The measurements of docs/sensing.md (the fast model on planar walls and thin branches).
add_executable(sensing_measure sensing_measure.cc)
target_link_libraries(sensing_measure PRIVATE arcnav::sim)
target_compile_options(sensing_measure PRIVATE ${ARCNAV_WARNINGS})
set_target_properties(sensing_measure PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
