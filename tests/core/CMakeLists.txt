cavebench_test(core_test
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/options_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/rng_test.cc
  DEPS cavebench::core)
