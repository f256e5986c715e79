# quadsmc-plant: the plant role as a process of a distributed run (DDS builds only).
add_executable(quadsmc-plant plant_node.cpp)
set_target_properties(quadsmc-plant PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(quadsmc-plant PRIVATE quadsmc::runtime quadsmc::sim quadsmc_warnings)
