find_package(embree 3 REQUIRED)

cavebench_module(sensor
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/sensor_options.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/ray_pattern.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/ray_caster.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/sensor.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/scan_benchmark.cc
  PUBLIC_DEPS cavebench::core cavebench::world embree
  PRIVATE_DEPS TBB::tbb)
