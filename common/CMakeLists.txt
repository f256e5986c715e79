add_library(quadsmc_types INTERFACE)
add_library(quadsmc::types ALIAS quadsmc_types)
target_include_directories(quadsmc_types INTERFACE include)
