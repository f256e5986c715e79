# Shared scaffolding of the quadsmc-<role> executables (DDS builds only).
add_library(quadsmc_node STATIC src/node.cpp)
add_library(quadsmc::node ALIAS quadsmc_node)
target_include_directories(quadsmc_node PUBLIC include)
target_link_libraries(quadsmc_node PUBLIC quadsmc::sim quadsmc::dds PRIVATE quadsmc_warnings CLI11::CLI11)
target_compile_definitions(quadsmc_node PRIVATE QUADSMC_VERSION="${PROJECT_VERSION}")

# One executable per role; the sources live with their component (<component>/node/).
foreach(role plant guidance disturbance controller monitor)
  add_executable(quadsmc-${role} ${PROJECT_SOURCE_DIR}/${role}/node/${role}_node.cpp)
  set_target_properties(quadsmc-${role} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  target_link_libraries(quadsmc-${role} PRIVATE quadsmc::node quadsmc_warnings)
endforeach()
