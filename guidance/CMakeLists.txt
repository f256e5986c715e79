add_library(quadsmc_guidance STATIC src/guidance.cpp src/waypoints.cpp)
add_library(quadsmc::guidance ALIAS quadsmc_guidance)
target_include_directories(quadsmc_guidance PUBLIC include)
target_link_libraries(quadsmc_guidance PUBLIC quadsmc::types PRIVATE quadsmc_warnings)

if(QUADSMC_WITH_DDS)
  add_subdirectory(node)  # the quadsmc-guidance executable
endif()
