# Sweeps: plan expansion and ids, bad input, collection, the paper's table, end-to-end
# sweeps through the cavebench binary (failing cell, resume after an interruption), and a Slurm
# round trip on a one-node cluster started by the test itself.
if(TARGET cavebench_batch AND COMMAND cavebench_test)
  cavebench_test(sweep_test
    SOURCES
      ${CMAKE_CURRENT_LIST_DIR}/sweep_test.cc
      ${CMAKE_CURRENT_LIST_DIR}/table_test.cc
      ${CMAKE_CURRENT_LIST_DIR}/sweep_cli_test.cc
    DEPS cavebench::batch)
  # The end-to-end tests run the binary itself.
  add_dependencies(sweep_test cavebench)
  target_compile_definitions(sweep_test PRIVATE CAVEBENCH_EXE="$<TARGET_FILE:cavebench>")

  # Installs slurm-wlm and munge (scripts/setup.sh --with-slurm), starts munged, slurmctld and
  # slurmd, runs a small sweep as an array job and compares it with the same sweep run locally.
  # Needs root (or sudo) and a few minutes on a fresh machine (package installation).
  add_test(NAME sweep_slurm_roundtrip
           COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/slurm_roundtrip_test.sh $<TARGET_FILE:cavebench>
                   ${CMAKE_BINARY_DIR}/test_tmp/sweep/slurm)
  set_tests_properties(sweep_slurm_roundtrip PROPERTIES TIMEOUT 900 LABELS "slurm"
                       ENVIRONMENT "CAVEBENCH_SOURCE_DIR=${CAVEBENCH_SOURCE_DIR}")
endif()

# Sweep and output-folder guards, under a time limit per test (planning cost, lock, rerun).
if(TARGET cavebench_batch)
  add_executable(sweep_guard_test ${CMAKE_CURRENT_LIST_DIR}/sweep_guard_test.cc)
  target_link_libraries(sweep_guard_test PRIVATE cavebench::batch GTest::gtest GTest::gtest_main)
  target_compile_options(sweep_guard_test PRIVATE ${CAVEBENCH_WARNINGS})
  target_compile_definitions(sweep_guard_test PRIVATE CAVEBENCH_SOURCE_DIR="${CAVEBENCH_SOURCE_DIR}"
                             CAVEBENCH_BINARY_DIR="${CMAKE_BINARY_DIR}" CAVEBENCH_EXE="$<TARGET_FILE:cavebench>")
  add_dependencies(sweep_guard_test cavebench)
  gtest_discover_tests(sweep_guard_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
  # asan_slow (left out by scripts/sanitize.sh): planning 8,000 cells is YAML work on the main
  # thread, many times slower under ASan, and what it checks (planning cost linear in the cells)
  # is a property of the Release build; the suite runs it there.
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/asan_slow.cmake
       "set_tests_properties([=[SweepGuards.PlanningManyCellsIsNotQuadratic]=] PROPERTIES LABELS asan_slow)\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/asan_slow.cmake)
endif()
