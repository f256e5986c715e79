# The message library: the wire contract idl/quadsmc/msg.idl, turned by idlc into C
# (quadsmc/msg.h + msg.c under this binary dir; the C file is compiled exactly once, here), the
# codecs between the wire structs and quadsmc/types.hpp, the validators of received samples, the
# topic of each struct (quadsmc/msg/topics.hpp) and a C++ view of Status for the tools. Only this
# library includes the generated header directly; the RAII wrapper (common/dds) knows no message.
idlc_generate(TARGET quadsmc_msg_gen
  BASE_DIR ${CMAKE_CURRENT_SOURCE_DIR}
  FILES quadsmc/msg.idl
  WARNINGS no-implicit-extensibility)

# The RAII C++ layer over the Cyclone C API (common/dds) comes first: messages are typed on it.
add_subdirectory(${PROJECT_SOURCE_DIR}/common/dds ${CMAKE_BINARY_DIR}/common_dds)

# The wire contract as text, for recordings that carry their schema (quadsmc/msg/idl_text.hpp).
set(QUADSMC_IDL_FILE ${CMAKE_CURRENT_SOURCE_DIR}/quadsmc/msg.idl)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/idl_text.cpp
  COMMAND ${CMAKE_COMMAND} -DIN=${QUADSMC_IDL_FILE}
          -DTEMPLATE=${CMAKE_CURRENT_SOURCE_DIR}/src/idl_text.cpp.in
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/idl_text.cpp -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_idl.cmake
  DEPENDS ${QUADSMC_IDL_FILE} ${CMAKE_CURRENT_SOURCE_DIR}/src/idl_text.cpp.in
          ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_idl.cmake
  COMMENT "embedding idl/quadsmc/msg.idl")

add_library(quadsmc_msg STATIC src/codec.cpp src/validate.cpp src/topics.cpp src/status.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/idl_text.cpp)
add_library(quadsmc::msg ALIAS quadsmc_msg)
# PRIVATE: the generated msg.c (an INTERFACE source of quadsmc_msg_gen) lands in this target only.
target_link_libraries(quadsmc_msg PRIVATE quadsmc_msg_gen quadsmc_warnings
  PUBLIC quadsmc::dds quadsmc::types CycloneDDS::ddsc)
# The generated header is public: codec.hpp exposes the generated structs (and through them the
# Cyclone include path for dds/ddsc/dds_public_impl.h); dds/dds.h itself stays in sources.
target_include_directories(quadsmc_msg PUBLIC include
  $<TARGET_PROPERTY:quadsmc_msg_gen,INTERFACE_INCLUDE_DIRECTORIES>)

# The wire contract for programs outside this project (an external controller in any language,
# docs/external-controller.md): `cmake --install` puts it in PREFIX/share/quadsmc/idl/quadsmc/.
install(FILES quadsmc/msg.idl DESTINATION share/quadsmc/idl/quadsmc COMPONENT idl)
