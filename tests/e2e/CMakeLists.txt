# End-to-end tests of the cavebench binary as users run it.
add_test(NAME E2E.InterruptWritesPartialResults
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/interrupt_test.sh $<TARGET_FILE:cavebench>
                 ${CAVEBENCH_SOURCE_DIR} ${CMAKE_BINARY_DIR}/test_tmp/e2e/interrupt)
set_tests_properties(E2E.InterruptWritesPartialResults PROPERTIES TIMEOUT 300)

add_test(NAME E2E.BadInputExitsNonZeroNamingFileAndKey
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bad_input_test.sh $<TARGET_FILE:cavebench>
                 ${CAVEBENCH_SOURCE_DIR} ${CMAKE_BINARY_DIR}/test_tmp/e2e/bad_input)
set_tests_properties(E2E.BadInputExitsNonZeroNamingFileAndKey PROPERTIES TIMEOUT 900)

add_test(NAME E2E.RunDirHoldsOnlyTheLastRunsFiles
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_dir_test.sh $<TARGET_FILE:cavebench>
                 ${CAVEBENCH_SOURCE_DIR} ${CMAKE_BINARY_DIR}/test_tmp/e2e/run_dir)
set_tests_properties(E2E.RunDirHoldsOnlyTheLastRunsFiles PROPERTIES TIMEOUT 600)
