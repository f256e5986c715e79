add_library(quadsmc_monitor STATIC src/monitor.cpp src/assembler.cpp src/shadow.cpp)
add_library(quadsmc::monitor ALIAS quadsmc_monitor)
target_include_directories(quadsmc_monitor PUBLIC include)
target_link_libraries(quadsmc_monitor PUBLIC quadsmc::types PRIVATE quadsmc_warnings)

if(QUADSMC_WITH_DDS)
  add_subdirectory(node)  # the quadsmc-monitor executable
endif()
