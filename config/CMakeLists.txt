# The scenario file: the strict YAML reader (FILE:LINE:COL errors, --set overrides), the
# component parameter blocks it fills and the deployment blocks (dds, security, hosts,
# placement), with their checks and the config hash.
add_library(quadsmc_config STATIC src/scenario.cpp)
add_library(quadsmc::config ALIAS quadsmc_config)
target_include_directories(quadsmc_config PUBLIC include)
target_link_libraries(quadsmc_config
  PUBLIC quadsmc::plant quadsmc::guidance quadsmc::disturbance quadsmc::controller quadsmc::monitor
  PRIVATE quadsmc_warnings yaml-cpp)
