find_package(octomap REQUIRED)

cavebench_module(planning
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/dstar_plus.cc
  PUBLIC_DEPS cavebench::core ${OCTOMAP_LIBRARIES})
# OctoMap's headers as SYSTEM includes: their warnings are not ours.
target_include_directories(cavebench_planning SYSTEM PUBLIC ${OCTOMAP_INCLUDE_DIRS})
