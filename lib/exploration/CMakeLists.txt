# The planners register themselves from their own files (planner_registry.h), so nothing refers to
# them by name: the library is linked whole (WHOLE_ARCHIVE) wherever it is linked, or the linker
# would drop the registrations. cavebench::exploration is that whole-archive link.
cavebench_module(exploration_impl
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/planner_registry.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/waypoint_planner.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/mbplanner.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/frontier_baselines.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/frontiers.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/ref_planner.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/plugin_planner.cc
  PUBLIC_DEPS cavebench::core cavebench::vehicle cavebench::mapping cavebench::planning
  PRIVATE_DEPS cavebench::planner_api ${CMAKE_DL_LIBS})
add_library(cavebench_exploration INTERFACE)
target_link_libraries(cavebench_exploration INTERFACE "$<LINK_LIBRARY:WHOLE_ARCHIVE,cavebench_exploration_impl>")
add_library(cavebench::exploration ALIAS cavebench_exploration)
