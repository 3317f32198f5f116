cavebench_test(mapping_test
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/occupancy_map_test.cc
  DEPS cavebench::mapping)
