cavebench_test(planning_test
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/dstar_plus_test.cc
  DEPS cavebench::planning)
