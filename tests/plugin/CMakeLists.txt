# Plugins for the tests (label integration / system): the example of examples/plugin built in
# tree, and the test-only faulty ones (faulty_plugin.cpp). Into ${PROJECT_BINARY_DIR}/test-plugins.
set(dir ${PROJECT_BINARY_DIR}/test-plugins)
add_library(test_my_pd MODULE ${PROJECT_SOURCE_DIR}/examples/plugin/my_pd.cpp)
target_link_libraries(test_my_pd PRIVATE quadsmc::plugin)
set_target_properties(test_my_pd PROPERTIES OUTPUT_NAME my_pd LIBRARY_OUTPUT_DIRECTORY ${dir}
                      CXX_VISIBILITY_PRESET hidden)
set(names faulty badversion noentry)
foreach(kind 0 1 2)
  list(GET names ${kind} name)
  add_library(test_plugin_${name} MODULE faulty_plugin.cpp)
  target_link_libraries(test_plugin_${name} PRIVATE quadsmc::plugin)
  target_compile_definitions(test_plugin_${name} PRIVATE QP_KIND=${kind})
  set_target_properties(test_plugin_${name} PROPERTIES OUTPUT_NAME qp_${name}
                        LIBRARY_OUTPUT_DIRECTORY ${dir})
endforeach()
add_custom_target(test_plugins DEPENDS test_my_pd test_plugin_faulty test_plugin_badversion
                                       test_plugin_noentry)
