add_library(quadsmc_plant STATIC src/plant.cpp src/arbiter.cpp src/step_protocol.cpp)
add_library(quadsmc::plant ALIAS quadsmc_plant)
target_include_directories(quadsmc_plant PUBLIC include)
target_link_libraries(quadsmc_plant PUBLIC quadsmc::types PRIVATE quadsmc_warnings Eigen3::Eigen)

if(QUADSMC_WITH_DDS)
  add_subdirectory(node)  # the quadsmc-plant executable
endif()
