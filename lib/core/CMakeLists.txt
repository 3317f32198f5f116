cavebench_module(core
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/options.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/options_json.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/atomic_file.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/output_dir.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/log.cc
  PUBLIC_DEPS Eigen3::Eigen yaml-cpp nlohmann_json::nlohmann_json Threads::Threads)
