# Off-screen snapshots: OSMesa (Mesa's llvmpipe, no display, no GPU),
# legacy OpenGL, PNG through libpng. OSMesa has no CMake package: pkg-config.
find_package(octomap REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(PNG REQUIRED)

cavebench_module(render
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/image.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/camera.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/renderer.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/run_data.cc
  PUBLIC_DEPS cavebench::core cavebench::world ${OCTOMAP_LIBRARIES}
  PRIVATE_DEPS PkgConfig::OSMESA PNG::PNG nlohmann_json::nlohmann_json)
target_include_directories(cavebench_render SYSTEM PUBLIC ${OCTOMAP_INCLUDE_DIRS})
