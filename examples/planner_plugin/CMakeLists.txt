# An exploration planner built outside cavebench, against the installed package:
#   cmake -S examples/planner_plugin -B build-plugin -DCMAKE_PREFIX_PATH=<cavebench prefix>
#   cmake --build build-plugin
# gives build-plugin/libclosest_frontier.so; a scenario flies it with
#   planner: {name: plugin, plugin: {path: <that file>, options: {...}}}
cmake_minimum_required(VERSION 3.22)
project(closest_frontier_planner LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(cavebench 0.1 REQUIRED)

# MODULE: a library loaded with dlopen, not linked against.
add_library(closest_frontier MODULE closest_frontier.cc)
target_link_libraries(closest_frontier PRIVATE cavebench::planner_api)
target_compile_features(closest_frontier PRIVATE cxx_std_17)
target_compile_options(closest_frontier PRIVATE -Wall -Wextra -Wpedantic)
# Only the entry point needs to be visible (CAVEBENCH_PLANNER_PLUGIN marks it so).
set_target_properties(closest_frontier PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
