# What every quadsmc-<role> executable and the DDS tools share (DDS builds only): argument
# parsing of a node, the DDS bus (participant, topics, QoS), the Status heartbeat (the liveness
# protocol is quadsmc/liveness.hpp) and the feeder loop of guidance and disturbance.
add_library(quadsmc_runtime STATIC src/node.cpp src/param_follower.cpp src/pins.cpp src/realtime.cpp)
add_library(quadsmc::runtime ALIAS quadsmc_runtime)
target_include_directories(quadsmc_runtime PUBLIC include)
target_link_libraries(quadsmc_runtime PUBLIC quadsmc::config quadsmc::msg quadsmc::mcap
                      PRIVATE quadsmc_warnings CLI11::CLI11)
target_compile_definitions(quadsmc_runtime PRIVATE QUADSMC_VERSION="${PROJECT_VERSION}")

