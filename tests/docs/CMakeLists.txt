# The documents in docs/ against what the binary writes and lists.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME Docs.MetricsDocumentEveryKey
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_metrics_doc.py $<TARGET_FILE:cavebench>
                 ${CAVEBENCH_SOURCE_DIR} ${CMAKE_BINARY_DIR}/test_tmp/docs/metrics)
set_tests_properties(Docs.MetricsDocumentEveryKey PROPERTIES TIMEOUT 300)
add_test(NAME Docs.ScenarioKeysCurrent
         COMMAND ${Python3_EXECUTABLE} ${CAVEBENCH_SOURCE_DIR}/scripts/gen_scenario_keys.py
                 --binary $<TARGET_FILE:cavebench> --check ${CAVEBENCH_SOURCE_DIR}/docs/scenario-keys.md)
