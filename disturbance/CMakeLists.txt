add_library(quadsmc_disturbance STATIC src/disturbance.cpp)
add_library(quadsmc::disturbance ALIAS quadsmc_disturbance)
target_include_directories(quadsmc_disturbance PUBLIC include)
target_link_libraries(quadsmc_disturbance PUBLIC quadsmc::types PRIVATE quadsmc_warnings)

if(QUADSMC_WITH_DDS)
  add_subdirectory(node)  # the quadsmc-disturbance executable
endif()
