# Vehicle: quadrotor dynamics and the cascaded controller (DESIGN §7, docs/vehicle.md).
arcnav_add_library(vehicle
  SOURCES quadrotor.cc motor_mixer.cc controller.cc
  DEPS arcnav::common Eigen3::Eigen)

arcnav_add_test(vehicle_test
  SOURCES test/quadrotor_test.cc test/controller_test.cc
  DEPS arcnav::vehicle)

arcnav_add_test(vehicle_allocation_test
  SOURCES test/allocation_test.cc
  DEPS arcnav::vehicle)
