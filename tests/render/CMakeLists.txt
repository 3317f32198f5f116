if(TARGET cavebench_render)
  cavebench_test(render_test
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/render_test.cc
    DEPS cavebench::render)
endif()

# The CI regression check (scripts/regress.py, results/reference/manifest.yaml): regenerate the
# reference set's runs with this build's binary and compare them against the committed results
# within the manifest's per-metric tolerances; writes test_tmp/regress/overlay.png. The binary is
# deterministic for a scenario and seed, so on the build that produced the reference it matches
# exactly; after an intended behaviour change, `scripts/regress.py update --binary build/cavebench`.
add_test(NAME Regress.ReferenceSetMatches
         COMMAND ${CAVEBENCH_SOURCE_DIR}/scripts/regress.py check --binary $<TARGET_FILE:cavebench>
                 --work ${CMAKE_BINARY_DIR}/test_tmp/regress)
# Eight short missions: about 25 s in Release, many minutes under ASan (scripts/sanitize.sh), where
# it is also the REF, nearest-frontier and mbplanner end-to-end run (see tests/sim/CMakeLists.txt).
if(CAVEBENCH_SANITIZE)
  set_tests_properties(Regress.ReferenceSetMatches PROPERTIES TIMEOUT 2400)
else()
  set_tests_properties(Regress.ReferenceSetMatches PROPERTIES TIMEOUT 600)
endif()
# The check itself: the reference passes against itself, doctored summaries and curves fail.
add_test(NAME Regress.DoctoredSummaryFailsReferencePasses
         COMMAND ${CAVEBENCH_SOURCE_DIR}/scripts/regress.py selftest
                 --work ${CMAKE_BINARY_DIR}/test_tmp/regress_selftest)
# plot.py draws every figure from result files alone (here: the committed reference set).
add_test(NAME Plot.FromReferenceSet
         COMMAND ${CAVEBENCH_SOURCE_DIR}/scripts/plot.py ${CAVEBENCH_SOURCE_DIR}/results/reference
                 --out ${CMAKE_BINARY_DIR}/test_tmp/plots)
