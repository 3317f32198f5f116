cavebench_test(sensor_test
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/sensor_options_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/ray_pattern_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/sensor_oracle_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/sensor_noise_test.cc
  DEPS cavebench::sensor)
