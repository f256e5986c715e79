add_library(quadsmc_controller STATIC src/amsmc.cpp src/ssosm.cpp src/chained.cpp src/variants.cpp
  src/plugin_law.cpp)
add_library(quadsmc::controller ALIAS quadsmc_controller)
target_include_directories(quadsmc_controller PUBLIC include)
target_link_libraries(quadsmc_controller PUBLIC quadsmc::types quadsmc::plugin Eigen3::Eigen PRIVATE quadsmc_warnings)

if(QUADSMC_WITH_DDS)
  add_subdirectory(node)  # the quadsmc-controller executable
endif()
