cmake_minimum_required(VERSION 3.22)
project(cavebench VERSION 0.1.0 LANGUAGES C CXX)

# Release by default: cavebench is a benchmark, and its figures only mean something optimised.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(CAVEBENCH_BUILD_TESTS "Build the GoogleTest suites" ON)
option(CAVEBENCH_BUILD_BENCH "Build the Google Benchmark binary" ON)
option(CAVEBENCH_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer (scripts/sanitize.sh)" OFF)
option(CAVEBENCH_FUZZ "Build the libFuzzer targets in tests/fuzz (clang only; scripts/fuzz.sh)" OFF)

# Target ISA of our own code. x86-64-v3 (AVX2, FMA, BMI2: x86 CPUs since 2013-2015) when the
# compiler takes it and the machine configuring the build runs it; otherwise the compiler's
# default (x86-64: SSE2). The wider ISA speeds up the hot paths the compiler vectorises (the NMPC
# solve, the scan update, the voxel grid filter; apps/bench times them). Embree picks its own ISA
# at run time either way. -ffp-contract=off in every case: GCC would otherwise fuse
# a * b + c into an FMA where the ISA has one, changing results with the ISA. Set
# -DCAVEBENCH_ARCH= (empty) for a binary that runs on any x86-64, or to another -march value.
include(CheckCXXCompilerFlag)
include(CheckCXXSourceRuns)
if(NOT DEFINED CAVEBENCH_ARCH)
  set(arch_default "")
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND NOT CMAKE_CROSSCOMPILING)
    check_cxx_compiler_flag(-march=x86-64-v3 CAVEBENCH_HAS_MARCH_V3)
    if(CAVEBENCH_HAS_MARCH_V3)
      # AVX2, FMA and BMI2 stand for the level (every CPU with all three has the rest of it);
      # clang 14 does not know every feature name of the level ("f16c" failed to compile).
      check_cxx_source_runs([=[
        int main() {
          __builtin_cpu_init();
          return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
                 __builtin_cpu_supports("bmi2") ? 0 : 1;
        }]=] CAVEBENCH_CPU_RUNS_V3)
      if(CAVEBENCH_CPU_RUNS_V3)
        set(arch_default "x86-64-v3")
      endif()
    endif()
  endif()
  set(CAVEBENCH_ARCH "${arch_default}" CACHE STRING "-march value for cavebench's own code (empty: the compiler's default)")
endif()
add_compile_options(-ffp-contract=off)
if(NOT CAVEBENCH_ARCH STREQUAL "")
  add_compile_options(-march=${CAVEBENCH_ARCH})
endif()
message(STATUS "cavebench: -march=${CAVEBENCH_ARCH} (empty: the compiler's default), -ffp-contract=off")

if(CAVEBENCH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
# A fuzz build instruments every target, the module libraries included, for libFuzzer's coverage
# and sanitizes it; tests/fuzz links libFuzzer's main into the fuzzers only.
if(CAVEBENCH_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings apply to our own targets only (third-party headers are included as SYSTEM).
# -Wshadow=local is GCC's spelling; clang has -Wshadow only (noisier), so clang goes without.
set(CAVEBENCH_WARNINGS -Wall -Wextra -Wpedantic)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  list(APPEND CAVEBENCH_WARNINGS -Wshadow=local)
endif()
list(APPEND CAVEBENCH_WARNINGS -Wnon-virtual-dtor -Wno-unused-parameter)

include(GNUInstallDirs)
find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(TBB REQUIRED)

# The source tree root, for tests that read committed worlds and scenarios.
set(CAVEBENCH_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})

# cavebench_module(NAME SOURCES... DEPS...) : one static library per lib/ module.
function(cavebench_module name)
  cmake_parse_arguments(M "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(cavebench_${name} STATIC ${M_SOURCES})
  add_library(cavebench::${name} ALIAS cavebench_${name})
  target_include_directories(cavebench_${name} PUBLIC ${CAVEBENCH_SOURCE_DIR}/lib)
  target_link_libraries(cavebench_${name} PUBLIC ${M_PUBLIC_DEPS} PRIVATE ${M_PRIVATE_DEPS})
  target_compile_options(cavebench_${name} PRIVATE ${CAVEBENCH_WARNINGS})
endfunction()

if(CAVEBENCH_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # cavebench_test(NAME SOURCES... DEPS...) : one GoogleTest binary per lib/ module.
  function(cavebench_test name)
    cmake_parse_arguments(T "" "" "SOURCES;DEPS" ${ARGN})
    add_executable(${name} ${T_SOURCES})
    target_link_libraries(${name} PRIVATE ${T_DEPS} GTest::gtest GTest::gmock GTest::gtest_main)
    target_compile_options(${name} PRIVATE ${CAVEBENCH_WARNINGS})
    target_compile_definitions(${name} PRIVATE CAVEBENCH_SOURCE_DIR="${CAVEBENCH_SOURCE_DIR}"
                                               CAVEBENCH_BINARY_DIR="${CMAKE_BINARY_DIR}")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                         PROPERTIES ENVIRONMENT "CAVEBENCH_SOURCE_DIR=${CAVEBENCH_SOURCE_DIR}")
  endfunction()
endif()

# The planner plugin API (include/cavebench/planner_api.h): header only and self-contained, so a
# plugin built against the installed package (find_package(cavebench), target
# cavebench::planner_api) needs none of cavebench's libraries or their headers.
add_library(cavebench_planner_api INTERFACE)
add_library(cavebench::planner_api ALIAS cavebench_planner_api)
target_include_directories(cavebench_planner_api INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(cavebench_planner_api INTERFACE cxx_std_17)
set_target_properties(cavebench_planner_api PROPERTIES EXPORT_NAME planner_api)

# Modules, lowest first; a module may only depend on the ones listed before it.
set(CAVEBENCH_MODULES core world sensor vehicle mapping planning control exploration sim batch render)
foreach(m ${CAVEBENCH_MODULES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/lib/${m}/CMakeLists.txt)
    add_subdirectory(lib/${m})
  endif()
endforeach()

add_subdirectory(apps)

if(CAVEBENCH_BUILD_TESTS)
  foreach(m ${CAVEBENCH_MODULES} e2e docs plugin)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/${m}/CMakeLists.txt)
      add_subdirectory(tests/${m})
    endif()
  endforeach()
endif()

if(CAVEBENCH_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# `cmake --install BUILD --prefix PREFIX`: the cavebench binary, the plugin API header and the CMake
# package (find_package(cavebench) gives cavebench::planner_api, cavebench_EXECUTABLE and
# cavebench_VERSION); docs/own-planner.md.
include(CMakePackageConfigHelpers)
set(CAVEBENCH_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/cavebench)
install(TARGETS cavebench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/cavebench DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS cavebench_planner_api EXPORT cavebenchTargets)
install(EXPORT cavebenchTargets NAMESPACE cavebench:: DESTINATION ${CAVEBENCH_CMAKE_DIR})
configure_package_config_file(cmake/cavebenchConfig.cmake.in ${CMAKE_BINARY_DIR}/cavebenchConfig.cmake
  INSTALL_DESTINATION ${CAVEBENCH_CMAKE_DIR} PATH_VARS CMAKE_INSTALL_BINDIR)
# 0.x: a minor version may change the plugin API; the API version is checked at load besides.
write_basic_package_version_file(${CMAKE_BINARY_DIR}/cavebenchConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/cavebenchConfig.cmake ${CMAKE_BINARY_DIR}/cavebenchConfigVersion.cmake
  DESTINATION ${CAVEBENCH_CMAKE_DIR})
