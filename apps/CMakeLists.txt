# The cavebench CLI: one file per subcommand (cmd_*.cc), each exposing a Register*Command function
# that main.cc calls.
file(GLOB CAVEBENCH_CMD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cavebench/*.cc)
add_executable(cavebench ${CAVEBENCH_CMD_SOURCES})
target_link_libraries(cavebench PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json)
target_include_directories(cavebench PRIVATE ${CAVEBENCH_SOURCE_DIR})
foreach(m ${CAVEBENCH_MODULES})
  if(TARGET cavebench_${m})
    target_link_libraries(cavebench PRIVATE cavebench::${m})
  endif()
endforeach()
target_compile_options(cavebench PRIVATE ${CAVEBENCH_WARNINGS})
target_compile_definitions(cavebench PRIVATE CAVEBENCH_VERSION="${PROJECT_VERSION}")
# The binary sits at the top of the build directory: build/cavebench.
set_target_properties(cavebench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# Micro-benchmarks (Google Benchmark): one file per module (bench/*_bench.cc), one binary.
if(CAVEBENCH_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB CAVEBENCH_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*_bench.cc)
  if(CAVEBENCH_BENCH_SOURCES)
    add_executable(cavebench_bench ${CAVEBENCH_BENCH_SOURCES})
    target_link_libraries(cavebench_bench PRIVATE benchmark::benchmark_main)
    foreach(m ${CAVEBENCH_MODULES})
      if(TARGET cavebench_${m})
        target_link_libraries(cavebench_bench PRIVATE cavebench::${m})
      endif()
    endforeach()
    target_compile_definitions(cavebench_bench PRIVATE CAVEBENCH_SOURCE_DIR="${CAVEBENCH_SOURCE_DIR}"
                                                       CAVEBENCH_BINARY_DIR="${CMAKE_BINARY_DIR}")
    set_target_properties(cavebench_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
  endif()
endif()
