# quadsmc-monitor: the monitor role as a process of a distributed run (DDS builds only).
add_executable(quadsmc-monitor monitor_node.cpp)
set_target_properties(quadsmc-monitor PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(quadsmc-monitor PRIVATE quadsmc::runtime quadsmc::sim quadsmc_warnings)
