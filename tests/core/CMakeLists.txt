cavebench_test(core_test
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/options_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/rng_test.cc
  DEPS cavebench::core)

# Inputs that crashed or hung the YAML readers: run under a time limit so that a regression fails
# here instead of stopping the suite.
add_executable(yaml_limits_test ${CMAKE_CURRENT_SOURCE_DIR}/yaml_limits_test.cc)
target_link_libraries(yaml_limits_test PRIVATE cavebench::core GTest::gtest GTest::gtest_main)
target_compile_options(yaml_limits_test PRIVATE ${CAVEBENCH_WARNINGS})
target_compile_definitions(yaml_limits_test PRIVATE CAVEBENCH_BINARY_DIR="${CMAKE_BINARY_DIR}")
gtest_discover_tests(yaml_limits_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 20)
