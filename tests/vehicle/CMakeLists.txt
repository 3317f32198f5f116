cavebench_test(vehicle_test
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/quadrotor_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/collision_test.cc
  DEPS cavebench::vehicle)
