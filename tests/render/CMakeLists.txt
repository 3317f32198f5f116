if(TARGET cavebench_render)
  cavebench_test(render_test
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/render_test.cc
    DEPS cavebench::render)
endif()
