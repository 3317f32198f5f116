cavebench_module(exploration
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/planner_factory.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/waypoint_planner.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/mbplanner.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/frontier_baselines.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/frontiers.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/ref_planner.cc
  PUBLIC_DEPS cavebench::core cavebench::vehicle cavebench::mapping cavebench::planning)
