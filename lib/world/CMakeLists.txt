find_package(embree 3 REQUIRED)
find_package(assimp REQUIRED)
# OpenVDB ships its FindOpenVDB.cmake (and the Find modules it needs) in its own folder.
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED COMPONENTS openvdb)

cavebench_module(world
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/embree_scene.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/mesh_io.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/world.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/cave_generator.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/ground_truth.cc
  PUBLIC_DEPS cavebench::core embree
  PRIVATE_DEPS assimp::assimp TBB::tbb OpenVDB::openvdb)
