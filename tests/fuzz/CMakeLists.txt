# libFuzzer targets (clang only; CAVEBENCH_FUZZ=ON): the scenario reader, --set values, the sweep
# block, run summaries (as table and collect read them), the world-file reader, the mesh loaders and
# the SDF importer. They link the module libraries themselves, which a fuzz build compiles with
# coverage instrumentation (fuzzer-no-link), AddressSanitizer and UndefinedBehaviorSanitizer (the
# top-level CMakeLists.txt), so the readers run as `cavebench` runs them: the scenario reader with
# every planner and its option block registered. scripts/fuzz.sh builds and runs them.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "CAVEBENCH_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++ "
                      "-DCMAKE_C_COMPILER=clang")
endif()

set(CAVEBENCH_FUZZERS "")
# cavebench_fuzzer(NAME SOURCES... LIBS... DEFINES...): one fuzzer; only these binaries link
# libFuzzer's main.
function(cavebench_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS;DEFINES" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_link_libraries(${name} PRIVATE ${F_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer ${CAVEBENCH_WARNINGS})
  target_compile_definitions(${name} PRIVATE ${F_DEFINES})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set(CAVEBENCH_FUZZERS ${CAVEBENCH_FUZZERS} ${name} PARENT_SCOPE)
endfunction()

foreach(fmt obj ply stl dae)
  cavebench_fuzzer(fuzz_mesh_${fmt} SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_mesh.cc LIBS cavebench::world
                   DEFINES CAVEBENCH_FUZZ_MESH_EXT=".${fmt}")
endforeach()
cavebench_fuzzer(fuzz_world SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_world.cc LIBS cavebench::world)
cavebench_fuzzer(fuzz_sdf SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_sdf.cc LIBS cavebench::world)
cavebench_fuzzer(fuzz_scenario SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_scenario.cc LIBS cavebench::sim)
cavebench_fuzzer(fuzz_set SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_set.cc LIBS cavebench::sim)
cavebench_fuzzer(fuzz_sweep SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_sweep.cc LIBS cavebench::batch)
cavebench_fuzzer(fuzz_summary SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_summary.cc LIBS cavebench::batch)
add_custom_target(cavebench_fuzzers DEPENDS ${CAVEBENCH_FUZZERS})
