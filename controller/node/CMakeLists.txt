# quadsmc-controller: the controller role as a process of a distributed run (DDS builds only).
add_executable(quadsmc-controller controller_node.cpp fleet_controller.cpp)
set_target_properties(quadsmc-controller PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(quadsmc-controller PRIVATE quadsmc::runtime quadsmc::sim quadsmc_warnings)
