# Controller plugins (docs/control-room.md, Plugins):
#   quadsmc::plugin         the stable C ABI header (installed; what a plugin links, INTERFACE)
#   quadsmc::plugin_loader  the host side: find, dlopen and check a plugin library (the scenario
#                           loader uses it)
add_library(quadsmc_plugin INTERFACE)
add_library(quadsmc::plugin ALIAS quadsmc_plugin)
target_include_directories(quadsmc_plugin INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_compile_features(quadsmc_plugin INTERFACE cxx_std_17)
set_target_properties(quadsmc_plugin PROPERTIES EXPORT_NAME plugin)

add_library(quadsmc_plugin_loader STATIC src/loader.cpp)
add_library(quadsmc::plugin_loader ALIAS quadsmc_plugin_loader)
target_link_libraries(quadsmc_plugin_loader PUBLIC quadsmc::controller PRIVATE quadsmc_warnings ${CMAKE_DL_LIBS})

# cmake --install: the header and a package config, so that an out-of-tree plugin does
#   find_package(quadsmc REQUIRED)  +  target_link_libraries(my_law PRIVATE quadsmc::plugin)
include(CMakePackageConfigHelpers)
install(FILES include/quadsmc/plugin/plugin.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/quadsmc/plugin)
install(TARGETS quadsmc_plugin EXPORT quadsmcTargets)
install(EXPORT quadsmcTargets NAMESPACE quadsmc:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/quadsmc)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/quadsmcConfig.cmake.in
  "@PACKAGE_INIT@\ninclude(\"\${CMAKE_CURRENT_LIST_DIR}/quadsmcTargets.cmake\")\n"
  "set(quadsmc_PLUGIN_ABI_VERSION 1)\ncheck_required_components(quadsmc)\n")
configure_package_config_file(${CMAKE_CURRENT_BINARY_DIR}/quadsmcConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/quadsmcConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/quadsmc)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/quadsmcConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/quadsmcConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/quadsmcConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/quadsmc)
