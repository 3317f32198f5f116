find_package(embree 3 REQUIRED)
find_package(assimp REQUIRED)
# SDF import: tinyxml2 (small, maintained, in Debian) rather than libsdformat, which pulls in
# Gazebo's math and utility stack for what is here a read of a few elements.
find_package(tinyxml2 CONFIG REQUIRED)
# OpenVDB ships its FindOpenVDB.cmake (and the Find modules it needs) in its own folder.
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB REQUIRED COMPONENTS openvdb)

cavebench_module(world
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/embree_scene.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/mesh_io.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/world.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/cave_generator.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/mine_generator.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/level_set_mesh.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/ground_truth.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/sdf_import.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/world_info.cc
  PUBLIC_DEPS cavebench::core embree
  PRIVATE_DEPS assimp::assimp TBB::tbb OpenVDB::openvdb tinyxml2::tinyxml2)
