# quadsmc-disturbance: the disturbance role as a process of a distributed run (DDS builds only).
add_executable(quadsmc-disturbance disturbance_node.cpp)
set_target_properties(quadsmc-disturbance PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(quadsmc-disturbance PRIVATE quadsmc::runtime quadsmc::sim quadsmc_warnings)
