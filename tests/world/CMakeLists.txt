cavebench_test(world_test
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/test_meshes.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/mesh_io_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/world_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/embree_scene_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/cave_generator_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/mine_generator_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/ground_truth_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_regressions_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/sdf_import_test.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/world_info_test.cc
  DEPS cavebench::world TBB::tbb)
