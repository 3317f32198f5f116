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

if(CAVEBENCH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings apply to our own targets only (third-party headers are included as SYSTEM).
set(CAVEBENCH_WARNINGS -Wall -Wextra -Wpedantic -Wshadow=local -Wnon-virtual-dtor -Wno-unused-parameter)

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

# Modules, lowest first; a module may only depend on the ones listed before it.
set(CAVEBENCH_MODULES core world sensor vehicle mapping planning control exploration sim render)
foreach(m ${CAVEBENCH_MODULES})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/lib/${m}/CMakeLists.txt)
    add_subdirectory(lib/${m})
  endif()
endforeach()

add_subdirectory(apps)

if(CAVEBENCH_BUILD_TESTS)
  foreach(m ${CAVEBENCH_MODULES} e2e sweep)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/${m}/CMakeLists.txt)
      add_subdirectory(tests/${m})
    endif()
  endforeach()
endif()

if(CAVEBENCH_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
