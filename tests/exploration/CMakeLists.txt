cavebench_test(exploration_test
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/baselines_test.cc
  DEPS cavebench::exploration cavebench::mapping)
# REF: frontier oracle, selection on hand-built maps, end-to-end missions (needs sim).
if(TARGET cavebench_sim)
  cavebench_test(ref_test
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/ref_test.cc
    DEPS cavebench::exploration cavebench::sim)
endif()
if(TARGET cavebench_sim)
  # asan_slow (left out by scripts/sanitize.sh): two 90 s REF missions on the small cave, about
  # 76 s in Release and over 15 min under ASan on two loaded cores. The same scenario with both
  # presets runs under ASan in Regress.ReferenceSetMatches (its first 30 s, against the committed
  # reference) and in the Release suite in full. gtest_discover_tests names the tests at build
  # time, so the label is set by a ctest include file read after the discovered list.
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/asan_slow.cmake
       "set_tests_properties(RefMission.BothPresetsExploreTheSmallCaveWithoutCollision PROPERTIES LABELS asan_slow)\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/asan_slow.cmake)
endif()
