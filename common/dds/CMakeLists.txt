# RAII C++ layer over the Cyclone DDS C API plus the IDL <-> quadsmc::types codecs. The only
# code in the project that includes dds/dds.h or the generated quadsmc/msg.h (built from idl/).
find_package(Threads REQUIRED)

add_library(quadsmc_dds STATIC
  src/builtin.cpp
  src/codec.cpp
  src/validate.cpp
  src/endpoint.cpp
  src/entity.cpp
  src/error.cpp
  src/participant.cpp
  src/qos.cpp
  src/security.cpp
  src/waitset.cpp)
add_library(quadsmc::dds ALIAS quadsmc_dds)
target_include_directories(quadsmc_dds PUBLIC include)
# quadsmc::idl is PUBLIC because codec.hpp exposes the generated structs (and through them the
# Cyclone include path for dds/ddsc/dds_public_impl.h); dds/dds.h itself stays in src/.
target_link_libraries(quadsmc_dds
  PUBLIC quadsmc::idl quadsmc::types
  PRIVATE Threads::Threads quadsmc_warnings)
