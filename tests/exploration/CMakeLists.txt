cavebench_test(exploration_test
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/baselines_test.cc
  DEPS cavebench::exploration cavebench::mapping)
# REF (issue 4): frontier oracle, selection on hand-built maps, end-to-end missions (needs sim).
if(TARGET cavebench_sim)
  cavebench_test(ref_test
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/ref_test.cc
    DEPS cavebench::exploration cavebench::sim)
endif()
