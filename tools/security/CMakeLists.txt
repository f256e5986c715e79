# `quadsmc security init`: the PKI, governance and least-privilege permissions (openssl).
add_library(quadsmc_security STATIC src/security.cpp)
add_library(quadsmc::security ALIAS quadsmc_security)
target_include_directories(quadsmc_security PUBLIC include)
target_link_libraries(quadsmc_security PUBLIC quadsmc::msg PRIVATE quadsmc_warnings)
