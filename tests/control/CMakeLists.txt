cavebench_test(control_test
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/polyline_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/pd_controller_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/nmpc_test.cc
  DEPS cavebench::control)
