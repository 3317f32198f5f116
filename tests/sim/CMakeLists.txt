if(TARGET cavebench_sim)
  cavebench_test(sim_test
    SOURCES
      ${CMAKE_CURRENT_SOURCE_DIR}/scenario_test.cc
      ${CMAKE_CURRENT_SOURCE_DIR}/mission_test.cc
      ${CMAKE_CURRENT_SOURCE_DIR}/trail_test.cc
    DEPS cavebench::sim)
  cavebench_test(planners_e2e_test
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/planners_e2e_test.cc
    DEPS cavebench::sim)
endif()
