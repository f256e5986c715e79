# quadsmc-guidance: the guidance role as a process of a distributed run (DDS builds only).
add_executable(quadsmc-guidance guidance_node.cpp)
set_target_properties(quadsmc-guidance PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(quadsmc-guidance PRIVATE quadsmc::runtime quadsmc::sim quadsmc_warnings)
