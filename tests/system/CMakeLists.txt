# System tests (label system): quadsmc launch with real processes over Cyclone DDS.
# RUN_SERIAL: each launch uses both cores; one at a time keeps the hang deadlines far away.
add_executable(system_tests launch_test.cpp swap_test.cpp)
target_link_libraries(system_tests PRIVATE GTest::gtest_main quadsmc_warnings)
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
