cavebench_module(vehicle
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/quadrotor.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/collision.cc
  PUBLIC_DEPS cavebench::core cavebench::world)
