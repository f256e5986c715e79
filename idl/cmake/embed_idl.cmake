# cmake -DIN=msg.idl -DTEMPLATE=idl_text.cpp.in -DOUT=idl_text.cpp -P embed_idl.cmake
# Puts the IDL file, verbatim, into the template's raw string (string(REPLACE): no @VAR@ expansion
# of the IDL's annotations).
file(READ "${IN}" idl)
string(FIND "${idl}" ")quadsmc_idl" clash)
if(NOT clash EQUAL -1)
  message(FATAL_ERROR "${IN} contains the raw-string delimiter )quadsmc_idl")
endif()
file(READ "${TEMPLATE}" source)
string(REPLACE "@QUADSMC_IDL_TEXT@" "${idl}" source "${source}")
file(WRITE "${OUT}.tmp" "${source}")
file(COPY_FILE "${OUT}.tmp" "${OUT}" ONLY_IF_DIFFERENT)
file(REMOVE "${OUT}.tmp")
