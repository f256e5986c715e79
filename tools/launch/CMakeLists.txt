# Process supervision: `quadsmc launch` (one process per role, on this host or across hosts
# through agents), `quadsmc agent`, `quadsmc swap`, and the one subprocess type they use.
add_library(quadsmc_launch STATIC
  src/launch.cpp
  src/multihost.cpp
  src/agent.cpp
  src/control_desk.cpp
  src/subprocess.cpp
  src/supervisor.cpp
  src/swap.cpp
  src/param_live.cpp)
add_library(quadsmc::launch ALIAS quadsmc_launch)
target_include_directories(quadsmc_launch PUBLIC include)
target_link_libraries(quadsmc_launch PUBLIC quadsmc::config quadsmc::msg
                      PRIVATE quadsmc::runtime quadsmc::sim quadsmc::recorder quadsmc_warnings)
