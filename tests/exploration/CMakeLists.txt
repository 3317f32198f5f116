cavebench_test(exploration_test
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/baselines_test.cc
  DEPS cavebench::exploration cavebench::mapping)
