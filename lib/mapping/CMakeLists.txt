find_package(octomap REQUIRED)
find_package(PCL 1.13 REQUIRED COMPONENTS common filters)

cavebench_module(mapping
  SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/map_options.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/occupancy_map.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/obstacle_points.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/scan_filter.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/pcl_voxel_grid.cc
  PUBLIC_DEPS cavebench::core ${OCTOMAP_LIBRARIES}
  PRIVATE_DEPS ${PCL_LIBRARIES} TBB::tbb)
# OctoMap is in the public headers (OccupancyMap::tree()); PCL stays inside pcl_voxel_grid.cc,
# which is built for the ISA Debian built PCL for (x86-64; see the file's comment): a later -march
# on the command line overrides the global one.
if(NOT CAVEBENCH_ARCH STREQUAL "")
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/pcl_voxel_grid.cc PROPERTIES COMPILE_OPTIONS "-march=x86-64;-mtune=generic")
endif()
target_include_directories(cavebench_mapping SYSTEM PUBLIC ${OCTOMAP_INCLUDE_DIRS})
target_include_directories(cavebench_mapping SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(cavebench_mapping PRIVATE ${PCL_DEFINITIONS})
# dynamicEDT3D (shipped with OctoMap): the alternative DistanceToObstacle was measured against in
# apps/bench/mapping_bench.cc; linked here so the benchmark binary gets it through this target.
find_package(dynamicEDT3D REQUIRED)
target_link_libraries(cavebench_mapping INTERFACE ${DYNAMICEDT3D_LIBRARIES})
target_include_directories(cavebench_mapping SYSTEM INTERFACE ${DYNAMICEDT3D_INCLUDE_DIRS})
