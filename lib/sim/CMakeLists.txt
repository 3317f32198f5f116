# The mission loop sits on every module below it; while one is still missing (during bring-up),
# skip it rather than break the configure of the rest.
foreach(dep world sensor vehicle mapping planning control exploration)
  if(NOT TARGET cavebench_${dep})
    message(STATUS "cavebench: sim module skipped, cavebench_${dep} not present")
    return()
  endif()
endforeach()

find_package(octomap REQUIRED)

# Provenance (git revision, build type, compiler), regenerated at every build, rewritten only when
# it changed.
set(CAVEBENCH_PROVENANCE_CC ${CMAKE_BINARY_DIR}/generated/provenance.cc)
add_custom_target(cavebench_provenance
  COMMAND ${CMAKE_COMMAND} -DSRC=${CAVEBENCH_SOURCE_DIR} -DOUT=${CAVEBENCH_PROVENANCE_CC}
          -DBUILD_TYPE=${CMAKE_BUILD_TYPE}
          "-DCOMPILER=${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}"
          -P ${CAVEBENCH_SOURCE_DIR}/cmake/provenance.cmake
  BYPRODUCTS ${CAVEBENCH_PROVENANCE_CC}
  COMMENT "Recording provenance")

cavebench_module(sim
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/scenario.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/mission.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/mission_setup.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/mission_loop.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/map_stage.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/goal_stage.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/navigator.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/body_clearance.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/plant.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/recorder.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/profiler.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/summary.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/results.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/resource_estimate.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/json_io.cc
    ${CAVEBENCH_PROVENANCE_CC}
  PUBLIC_DEPS cavebench::core cavebench::world cavebench::sensor cavebench::vehicle
              cavebench::mapping cavebench::planning cavebench::control cavebench::exploration nlohmann_json::nlohmann_json
  PRIVATE_DEPS ${OCTOMAP_LIBRARIES} TBB::tbb)
target_include_directories(cavebench_sim SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
add_dependencies(cavebench_sim cavebench_provenance)
# Versions of the libraries without a version macro of their own, for summary.json provenance.
find_package(PCL 1.13 QUIET COMPONENTS common)
find_package(NLopt QUIET)
find_package(assimp QUIET)
target_compile_definitions(cavebench_sim PRIVATE
  CAVEBENCH_OCTOMAP_VERSION="${OCTOMAP_VERSION}"
  CAVEBENCH_PCL_VERSION="${PCL_VERSION}"
  CAVEBENCH_NLOPT_VERSION="${NLopt_VERSION}"
  CAVEBENCH_ASSIMP_VERSION="${assimp_VERSION}"
  CAVEBENCH_ARCH="${CAVEBENCH_ARCH}"
  CAVEBENCH_VERSION="${PROJECT_VERSION}")
