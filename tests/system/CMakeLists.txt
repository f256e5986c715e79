# System tests (label system): quadsmc launch with real processes over Cyclone DDS.
# RUN_SERIAL: each launch uses both cores; one at a time keeps the hang deadlines far away.
add_executable(system_tests launch_test.cpp swap_test.cpp uncertainty_launch_test.cpp control_room_test.cpp
  plugin_launch_test.cpp)
add_dependencies(system_tests test_plugins)  # plugin_launch_test.cpp flies the example plugin
target_link_libraries(system_tests PRIVATE quadsmc::mcap nlohmann_json::nlohmann_json GTest::gtest_main
                      quadsmc_warnings)
target_compile_definitions(system_tests PRIVATE
  QUADSMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" QUADSMC_BINARY_DIR="${PROJECT_BINARY_DIR}")
gtest_discover_tests(system_tests PROPERTIES LABELS system RUN_SERIAL TRUE TIMEOUT 180
                     DISCOVERY_TIMEOUT 30)

# Health tools (label system): quadsmc list/status/top/echo/hz/doctor against real processes,
# plus their pure parts (QoS rules, field tables, assessment) from the health library.
add_executable(health_tests health_test.cpp)
target_link_libraries(health_tests PRIVATE quadsmc::health quadsmc::config
                      nlohmann_json::nlohmann_json GTest::gtest_main quadsmc_warnings)
target_compile_definitions(health_tests PRIVATE
  QUADSMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" QUADSMC_BINARY_DIR="${PROJECT_BINARY_DIR}")
gtest_discover_tests(health_tests PROPERTIES LABELS system RUN_SERIAL TRUE TIMEOUT 120
                     DISCOVERY_TIMEOUT 30)

# The plant's node loop in the test process (it replaces operator new to count allocations),
# against the other roles as real processes.
add_executable(plant_alloc_tests plant_alloc_test.cpp)
target_link_libraries(plant_alloc_tests PRIVATE quadsmc_plant_node GTest::gtest_main quadsmc_warnings)
target_compile_definitions(plant_alloc_tests PRIVATE
  QUADSMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" QUADSMC_BINARY_DIR="${PROJECT_BINARY_DIR}")
gtest_discover_tests(plant_alloc_tests PROPERTIES LABELS system RUN_SERIAL TRUE TIMEOUT 180
                     DISCOVERY_TIMEOUT 30)

# Trust and self-healing (label system): pinned sources against an injector of its own
# participant, a refused second claimant, supervised controllers under a seeded chaos script.
add_executable(trust_tests trust_test.cpp)
target_link_libraries(trust_tests PRIVATE quadsmc::launch quadsmc::msg nlohmann_json::nlohmann_json
                      GTest::gtest_main quadsmc_warnings)
target_compile_definitions(trust_tests PRIVATE
  QUADSMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" QUADSMC_BINARY_DIR="${PROJECT_BINARY_DIR}")
gtest_discover_tests(trust_tests PROPERTIES LABELS system RUN_SERIAL TRUE TIMEOUT 180
                     DISCOVERY_TIMEOUT 30)
# Real-time scheduling of the role processes (runtime/realtime.hpp), in forked children.
add_executable(realtime_tests realtime_test.cpp)
target_link_libraries(realtime_tests PRIVATE quadsmc::runtime GTest::gtest_main quadsmc_warnings)
gtest_discover_tests(realtime_tests PROPERTIES LABELS unit TIMEOUT 60 DISCOVERY_TIMEOUT 30)
