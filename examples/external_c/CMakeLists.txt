# quadsmc-external-c: an external controller variant in plain C11 against the Cyclone DDS C API
# (docs/external-controller.md). It needs nothing of quadsmc but the wire contract msg.idl:
#   in tree:      cmake -S examples/external_c -B build-ext        (finds ../../idl/quadsmc/msg.idl)
#   installed:    cmake -S . -B build -DCMAKE_PREFIX_PATH=/opt/quadsmc
#                 (quadsmc's `cmake --install` puts it in PREFIX/share/quadsmc/idl/quadsmc/msg.idl)
#   anywhere:     -DQUADSMC_IDL_DIR=DIR   (DIR/quadsmc/msg.idl)
cmake_minimum_required(VERSION 3.16)
project(quadsmc_external_c VERSION 1.0 LANGUAGES C)

find_package(CycloneDDS REQUIRED)  # Debian: cyclonedds-dev + cyclonedds-tools (idlc)

set(QUADSMC_IDL_DIR "" CACHE PATH "directory that holds quadsmc/msg.idl (the quadsmc wire contract)")
if(NOT QUADSMC_IDL_DIR)
  if(EXISTS "${CMAKE_CURRENT_LIST_DIR}/../../idl/quadsmc/msg.idl")
    set(QUADSMC_IDL_DIR "${CMAKE_CURRENT_LIST_DIR}/../../idl")  # a quadsmc source tree
  else()
    find_path(QUADSMC_IDL_FOUND quadsmc/msg.idl PATH_SUFFIXES share/quadsmc/idl)
    if(NOT QUADSMC_IDL_FOUND)
      message(FATAL_ERROR "quadsmc/msg.idl not found: pass -DQUADSMC_IDL_DIR=DIR (DIR/quadsmc/msg.idl) "
                          "or -DCMAKE_PREFIX_PATH=<quadsmc install prefix>")
    endif()
    set(QUADSMC_IDL_DIR "${QUADSMC_IDL_FOUND}")
  endif()
endif()
if(NOT EXISTS "${QUADSMC_IDL_DIR}/quadsmc/msg.idl")
  message(FATAL_ERROR "no quadsmc/msg.idl in QUADSMC_IDL_DIR=${QUADSMC_IDL_DIR}")
endif()
message(STATUS "quadsmc wire contract: ${QUADSMC_IDL_DIR}/quadsmc/msg.idl")

# The types from idlc: quadsmc/msg.h and msg.c in this build directory (no copy of the IDL).
idlc_generate(TARGET quadsmc_external_msg
  BASE_DIR "${QUADSMC_IDL_DIR}"
  FILES "${QUADSMC_IDL_DIR}/quadsmc/msg.idl"
  WARNINGS no-implicit-extensibility)

add_executable(quadsmc-external-c main.c)
target_link_libraries(quadsmc-external-c PRIVATE quadsmc_external_msg CycloneDDS::ddsc m)
set_target_properties(quadsmc-external-c PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(quadsmc-external-c PRIVATE -Wall -Wextra -Wpedantic)
endif()
