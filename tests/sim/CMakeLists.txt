if(TARGET cavebench_sim)
  cavebench_test(sim_test
    SOURCES
      ${CMAKE_CURRENT_SOURCE_DIR}/scenario_test.cc
      ${CMAKE_CURRENT_SOURCE_DIR}/mission_test.cc
      ${CMAKE_CURRENT_SOURCE_DIR}/trail_test.cc
      ${CMAKE_CURRENT_SOURCE_DIR}/resource_estimate_test.cc
      ${CMAKE_CURRENT_SOURCE_DIR}/stages_test.cc
      ${CMAKE_CURRENT_SOURCE_DIR}/navigator_test.cc
      ${CMAKE_CURRENT_SOURCE_DIR}/body_clearance_test.cc
    DEPS cavebench::sim)
  cavebench_test(planners_e2e_test
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/planners_e2e_test.cc ${CMAKE_CURRENT_SOURCE_DIR}/open_worlds_test.cc
    DEPS cavebench::sim)
  cavebench_test(stress_worlds_test
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/stress_worlds_test.cc
    DEPS cavebench::sim)
endif()
if(TARGET cavebench)
  # scripts/profile.sh's repeat and A/B modes on 3 s missions (a few seconds).
  add_test(NAME ProfileScript.RepeatsInterleavesAndSummarises
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/profile_script_test.sh $<TARGET_FILE:cavebench>
                   ${CMAKE_BINARY_DIR}/test_tmp/profile_script)
  set_tests_properties(ProfileScript.RepeatsInterleavesAndSummarises PROPERTIES TIMEOUT 300
                       ENVIRONMENT "CAVEBENCH_SOURCE_DIR=${CAVEBENCH_SOURCE_DIR}")
endif()
if(TARGET cavebench_sim)
  # asan_slow (left out by scripts/sanitize.sh): 90 s missions on the small cave, several minutes
  # each under ASan on two cores. ref-paper, ref-code, nearest-frontier and mbplanner run the same scenario
  # under ASan in Regress.ReferenceSetMatches (its first 30 s, against the committed reference);
  # rapid-frontier, which has no reference run, keeps its full mission under ASan. All five run
  # in full in the Release suite. The label is set by a ctest include file read after the
  # discovered tests (gtest_discover_tests names them at build time, CMake 3.22 with the
  # "  # GetParam() = ..." suffix as part of the name).
  # BlindRepeats flies two whole ref-code missions on the same world (the rule engages only after
  # the first 25 s, and a shorter mission changes when REF heads home); it is mission logic on the
  # main thread, covered in the Release suite. MapPipeline, where threads share the loop's state,
  # stays in the sanitizer run.
  set(_slow "set_tests_properties([=[BlindRepeats.NoSecondWaitAtAnEdgeWhereAGoalWasGivenUp]=] PROPERTIES LABELS asan_slow)\n")
  foreach(p ref-paper ref-code nearest-frontier mbplanner)
    string(REPLACE "-" "_" _id ${p})
    string(APPEND _slow "set_tests_properties([=[AllExplorationPlanners/PlannerOnSmokeWorld."
           "ExploresWithoutCollisionAndEndsCleanly/${_id}  # GetParam() = \"${p}\"]=] PROPERTIES LABELS asan_slow)\n")
  endforeach()
  # The stress-world missions (stress_worlds_test.cc, StressMission.*: 60-120 s each, a few seconds
  # each in Release) are labelled `stress`, and asan_slow as well: they are mission logic on real
  # flights, a minute or more each under ASan. `ctest -L stress` runs them alone.
  foreach(t FloorAndCeilingOnVoxelBoundariesAt05 FloorAndCeilingOnVoxelBoundariesAt03 DISABLED_BoundaryHeadroomAt05
          DISABLED_BoundaryHeadroomAt03 WallThinnerThanAVoxel WallThinnerThanAVoxelAt03 TilesOverlappingAtASeam
          OverhangAboveAClimb DISABLED_LowPassageClosedAt05 DISABLED_LowPassageAt03 DISABLED_VerticalShaft FlatFloorUnderAWideVoid)
    string(APPEND _slow "set_tests_properties([=[StressMission.${t}]=] PROPERTIES LABELS \"stress;asan_slow\")\n")
  endforeach()
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/asan_slow.cmake "${_slow}")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/asan_slow.cmake)
endif()
