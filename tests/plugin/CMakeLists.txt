# The planner plugin: the installed package, the example plugin built out of tree against it and
# flown through `cavebench run` and a sweep, and a library per way a plugin can go wrong.
set(fault_names bad_version no_entry throw_create throw_plan nan_goal outside_goal crash throw_scan)
set(fault_libs "")
set(i 1)
foreach(name ${fault_names})
  add_library(faulty_${name} MODULE ${CMAKE_CURRENT_SOURCE_DIR}/faulty_plugins.cc)
  target_link_libraries(faulty_${name} PRIVATE cavebench::planner_api)
  target_compile_definitions(faulty_${name} PRIVATE FAULT=${i})
  target_compile_options(faulty_${name} PRIVATE ${CAVEBENCH_WARNINGS})
  set_target_properties(faulty_${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/faulty)
  list(APPEND fault_libs faulty_${name})
  math(EXPR i "${i} + 1")
endforeach()
add_custom_target(cavebench_faulty_plugins ALL DEPENDS ${fault_libs})

add_test(NAME Plugin.InstallBuildFlyAndBadPlugins
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/plugin_test.sh ${CMAKE_BINARY_DIR} ${CAVEBENCH_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/faulty ${CMAKE_BINARY_DIR}/test_tmp/plugin ${PROJECT_VERSION})
set_tests_properties(Plugin.InstallBuildFlyAndBadPlugins PROPERTIES TIMEOUT 1200)

add_library(probe_plugin MODULE ${CMAKE_CURRENT_SOURCE_DIR}/probe_plugin.cc)
target_link_libraries(probe_plugin PRIVATE cavebench::planner_api)
target_compile_options(probe_plugin PRIVATE ${CAVEBENCH_WARNINGS})
cavebench_test(plugin_planner_test
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/plugin_planner_test.cc
  DEPS cavebench::exploration cavebench::mapping)
target_compile_definitions(plugin_planner_test PRIVATE PROBE_PLUGIN_PATH="$<TARGET_FILE:probe_plugin>")
add_dependencies(plugin_planner_test probe_plugin)
