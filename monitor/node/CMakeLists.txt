# quadsmc-monitor: the monitor role as a process of a distributed run (DDS builds only). The body
# is a library, as the plant's.
add_library(quadsmc_monitor_node STATIC monitor_run.cpp fleet_monitor.cpp)
target_include_directories(quadsmc_monitor_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(quadsmc_monitor_node PUBLIC quadsmc::runtime quadsmc::sim PRIVATE quadsmc_warnings)
add_executable(quadsmc-monitor monitor_node.cpp)
set_target_properties(quadsmc-monitor PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(quadsmc-monitor PRIVATE quadsmc_monitor_node quadsmc_warnings)
