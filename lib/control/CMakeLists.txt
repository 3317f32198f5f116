find_package(NLopt REQUIRED)

cavebench_module(control
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/controller.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/polyline.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/pd_controller.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/nmpc.cc
  PUBLIC_DEPS cavebench::core cavebench::vehicle
  PRIVATE_DEPS NLopt::nlopt)
