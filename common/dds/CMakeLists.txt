# RAII C++ layer over the Cyclone DDS C API: participants, QoS, typed topics/readers/writers over
# type-erased code, waitsets, builtin topics, security, the XCDR1 bytes of a sample. No message
# type here (the message library, idl/, specialises the topic traits); no Cyclone header in the
# public headers.
find_package(Threads REQUIRED)

add_library(quadsmc_dds STATIC
  src/builtin.cpp
  src/cdr.cpp
  src/endpoint.cpp
  src/entity.cpp
  src/error.cpp
  src/participant.cpp
  src/qos.cpp
  src/security.cpp
  src/waitset.cpp)
add_library(quadsmc::dds ALIAS quadsmc_dds)
target_include_directories(quadsmc_dds PUBLIC include)
target_link_libraries(quadsmc_dds
  PUBLIC quadsmc::types
  PRIVATE CycloneDDS::ddsc Threads::Threads quadsmc_warnings)
