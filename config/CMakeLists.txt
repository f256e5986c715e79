# The scenario file, in three libraries that point down only:
#   quadsmc::yaml_reader  the strict YAML reader (FILE:LINE:COL errors, --set overrides, any block
#                         by name); yaml-cpp stays private to it
#   quadsmc::sim_config   the simulation blocks (components' parameters, timing, variants)
#   quadsmc::deployment   the deployment blocks (dds, security, hosts, placement); no components
#   quadsmc::config       the whole scenario = both, plus the checks that span them
add_library(quadsmc_yaml_reader STATIC src/yaml_reader.cpp)
add_library(quadsmc::yaml_reader ALIAS quadsmc_yaml_reader)
target_include_directories(quadsmc_yaml_reader PUBLIC include)
target_link_libraries(quadsmc_yaml_reader PUBLIC quadsmc::types PRIVATE quadsmc_warnings yaml-cpp)

add_library(quadsmc_sim_config STATIC src/sim_config.cpp src/uncertainty.cpp)
add_library(quadsmc::sim_config ALIAS quadsmc_sim_config)
target_link_libraries(quadsmc_sim_config
  PUBLIC quadsmc::yaml_reader quadsmc::plant quadsmc::guidance quadsmc::disturbance
         quadsmc::controller quadsmc::monitor
  PRIVATE quadsmc_warnings quadsmc::plugin_loader)

add_library(quadsmc_deployment STATIC src/deployment.cpp)
add_library(quadsmc::deployment ALIAS quadsmc_deployment)
target_link_libraries(quadsmc_deployment PUBLIC quadsmc::yaml_reader PRIVATE quadsmc_warnings)

add_library(quadsmc_config STATIC src/scenario.cpp src/fleet.cpp)
add_library(quadsmc::config ALIAS quadsmc_config)
target_link_libraries(quadsmc_config PUBLIC quadsmc::sim_config quadsmc::deployment
  PRIVATE quadsmc_warnings)
