find_package(embree 3 REQUIRED)
find_package(assimp REQUIRED)

cavebench_module(world
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/embree_scene.cc
  PUBLIC_DEPS cavebench::core embree
  PRIVATE_DEPS assimp::assimp TBB::tbb)
