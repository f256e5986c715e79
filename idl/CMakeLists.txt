# Wire contracts. idlc turns quadsmc/msg.idl into C (quadsmc/msg.h + msg.c under this binary dir);
# the C file is compiled exactly once, into quadsmc_idl. Only common/dds includes the header.
idlc_generate(TARGET quadsmc_msg_gen
  BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR}
  FILES quadsmc/msg.idl
  WARNINGS no-implicit-extensibility)

add_library(quadsmc_idl STATIC)
add_library(quadsmc::idl ALIAS quadsmc_idl)
# PRIVATE: the generated msg.c (an INTERFACE source of quadsmc_msg_gen) lands in this target only.
target_link_libraries(quadsmc_idl PRIVATE quadsmc_msg_gen PUBLIC CycloneDDS::ddsc)
target_include_directories(quadsmc_idl
  PUBLIC $<TARGET_PROPERTY:quadsmc_msg_gen,INTERFACE_INCLUDE_DIRECTORIES>)

# The RAII C++ layer over the Cyclone C API lives in common/dds but needs quadsmc::idl, so it is
# built from here (the top level only enters idl/ when QUADSMC_WITH_DDS is on).
add_subdirectory(${PROJECT_SOURCE_DIR}/common/dds ${CMAKE_BINARY_DIR}/common_dds)
