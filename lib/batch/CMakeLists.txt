# Batch work above the mission loop: sweeps (the plan, a cell's state and run, collection) and the
# paper's table, over the run directories that sim writes.
if(NOT TARGET cavebench_sim)
  message(STATUS "cavebench: batch module skipped, cavebench_sim not present")
  return()
endif()

cavebench_module(batch
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/sweep.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/sweep_plan.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/run_summary.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/table.cc
  PUBLIC_DEPS cavebench::core cavebench::sim nlohmann_json::nlohmann_json)
