# quadsmc-plant: the plant role as a process of a distributed run (DDS builds only). The body is
# a library so that tests can run the real node loop in their own process.
add_library(quadsmc_plant_node STATIC plant_run.cpp fleet_plant.cpp)
target_include_directories(quadsmc_plant_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(quadsmc_plant_node PUBLIC quadsmc::runtime quadsmc::sim PRIVATE quadsmc_warnings)
add_executable(quadsmc-plant plant_node.cpp)
set_target_properties(quadsmc-plant PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(quadsmc-plant PRIVATE quadsmc_plant_node quadsmc_warnings)
