# Sweeps: plan expansion and ids, bad input, collection, the paper's table, end-to-end
# sweeps through the cavebench binary (failing cell, resume after an interruption), and a Slurm
# round trip on a one-node cluster started by the test itself.
if(TARGET cavebench_sim AND COMMAND cavebench_test)
  cavebench_test(sweep_test
    SOURCES
      ${CMAKE_CURRENT_LIST_DIR}/sweep_test.cc
      ${CMAKE_CURRENT_LIST_DIR}/table_test.cc
      ${CMAKE_CURRENT_LIST_DIR}/sweep_cli_test.cc
    DEPS cavebench::sim)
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
