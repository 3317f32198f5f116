# libFuzzer targets (clang only; CAVEBENCH_FUZZ=ON): the scenario reader, --set values, the sweep
# block, run summaries (as table and collect read them), the world-file reader, the mesh loaders and
# the SDF importer, built with AddressSanitizer and UndefinedBehaviorSanitizer. Each target compiles
# the readers' own sources (and what they call) rather than linking the module libraries, so a fuzz
# build does not compile the whole simulator. scripts/fuzz.sh builds and runs them.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "CAVEBENCH_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++ "
                      "-DCMAKE_C_COMPILER=clang")
endif()
find_package(assimp REQUIRED)
find_package(tinyxml2 CONFIG REQUIRED)
# -Wshadow=local is GCC's spelling; clang has -Wshadow only (noisier), so leave it out here.
set(CAVEBENCH_FUZZ_WARNINGS ${CAVEBENCH_WARNINGS})
list(REMOVE_ITEM CAVEBENCH_FUZZ_WARNINGS -Wshadow=local)

# The code under test is instrumented for coverage (fuzzer-no-link) and sanitized; only the
# fuzzer binaries link libFuzzer's main.
set(CAVEBENCH_FUZZ_SAN -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)

# cavebench_fuzz_objects(NAME SOURCES... DEPS...): reader sources compiled once, shared by the fuzzers.
function(cavebench_fuzz_objects name)
  cmake_parse_arguments(O "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} OBJECT ${O_SOURCES})
  target_include_directories(${name} PUBLIC ${CAVEBENCH_SOURCE_DIR}/lib ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC Eigen3::Eigen yaml-cpp Threads::Threads ${O_DEPS})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer-no-link ${CAVEBENCH_FUZZ_SAN} ${CAVEBENCH_FUZZ_WARNINGS})
endfunction()

cavebench_fuzz_objects(cavebench_fuzz_core SOURCES ${CAVEBENCH_SOURCE_DIR}/lib/core/options.cc
                       ${CAVEBENCH_SOURCE_DIR}/lib/core/options_json.cc
                       ${CAVEBENCH_SOURCE_DIR}/lib/core/atomic_file.cc ${CAVEBENCH_SOURCE_DIR}/lib/core/log.cc
                       DEPS nlohmann_json::nlohmann_json)
cavebench_fuzz_objects(cavebench_fuzz_world SOURCES ${CAVEBENCH_SOURCE_DIR}/lib/world/mesh_io.cc
                       ${CAVEBENCH_SOURCE_DIR}/lib/world/world.cc DEPS assimp::assimp)
cavebench_fuzz_objects(cavebench_fuzz_scenario SOURCES ${CAVEBENCH_SOURCE_DIR}/lib/sim/scenario.cc
                       ${CAVEBENCH_SOURCE_DIR}/lib/sim/resource_estimate.cc
                       ${CAVEBENCH_SOURCE_DIR}/lib/sensor/sensor_options.cc
                       ${CAVEBENCH_SOURCE_DIR}/lib/mapping/map_options.cc)

set(CAVEBENCH_FUZZERS "")
function(cavebench_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;OBJECTS;DEFINES" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_link_libraries(${name} PRIVATE ${F_OBJECTS})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer ${CAVEBENCH_FUZZ_SAN} ${CAVEBENCH_FUZZ_WARNINGS})
  target_compile_definitions(${name} PRIVATE ${F_DEFINES})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer ${CAVEBENCH_FUZZ_SAN})
  set(CAVEBENCH_FUZZERS ${CAVEBENCH_FUZZERS} ${name} PARENT_SCOPE)
endfunction()

foreach(fmt obj ply stl dae)
  cavebench_fuzzer(fuzz_mesh_${fmt} SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_mesh.cc
                   OBJECTS cavebench_fuzz_world cavebench_fuzz_core DEFINES CAVEBENCH_FUZZ_MESH_EXT=".${fmt}")
endforeach()
cavebench_fuzzer(fuzz_world SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_world.cc
                 OBJECTS cavebench_fuzz_world cavebench_fuzz_core)
# The scenario reader checks waypoints and the memory estimate against the world's bounds
# (world.cc, which is in cavebench_fuzz_world).
cavebench_fuzzer(fuzz_scenario SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_scenario.cc
                 OBJECTS cavebench_fuzz_scenario cavebench_fuzz_world cavebench_fuzz_core)
cavebench_fuzz_objects(cavebench_fuzz_sweep SOURCES ${CAVEBENCH_SOURCE_DIR}/lib/batch/sweep_plan.cc
                       ${CAVEBENCH_SOURCE_DIR}/lib/batch/run_summary.cc ${CAVEBENCH_SOURCE_DIR}/lib/sim/json_io.cc DEPS nlohmann_json::nlohmann_json)
cavebench_fuzzer(fuzz_sweep SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_sweep.cc
                 OBJECTS cavebench_fuzz_sweep cavebench_fuzz_scenario cavebench_fuzz_world cavebench_fuzz_core)
cavebench_fuzzer(fuzz_summary SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_summary.cc
                 OBJECTS cavebench_fuzz_sweep cavebench_fuzz_scenario cavebench_fuzz_world cavebench_fuzz_core)
cavebench_fuzzer(fuzz_set SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_set.cc
                 OBJECTS cavebench_fuzz_scenario cavebench_fuzz_world cavebench_fuzz_core)
cavebench_fuzz_objects(cavebench_fuzz_sdf SOURCES ${CAVEBENCH_SOURCE_DIR}/lib/world/sdf_import.cc
                       DEPS tinyxml2::tinyxml2)
cavebench_fuzzer(fuzz_sdf SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_sdf.cc
                 OBJECTS cavebench_fuzz_sdf cavebench_fuzz_world cavebench_fuzz_core)
add_custom_target(cavebench_fuzzers DEPENDS ${CAVEBENCH_FUZZERS})
