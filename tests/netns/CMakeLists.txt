# Multi-host system tests (label netns): three hosts as Linux network namespaces joined by a
# bridge in a namespace of its own, one quadsmc agent per host, launch from one of them.
# Needs root and `ip netns` (CI runs as root); skipped with a message otherwise. RUN_SERIAL: the
# namespaces have fixed names (prefix qsmh-) and every run uses both cores.
add_executable(netns_tests netns_test.cpp)
target_link_libraries(netns_tests PRIVATE quadsmc::launch quadsmc::config quadsmc::msg GTest::gtest_main
                      quadsmc_warnings)
target_compile_definitions(netns_tests PRIVATE
  QUADSMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" QUADSMC_BINARY_DIR="${PROJECT_BINARY_DIR}")
gtest_discover_tests(netns_tests PROPERTIES LABELS netns RUN_SERIAL TRUE TIMEOUT 180
                     DISCOVERY_TIMEOUT 30)

# The monitor's rows without Telemetry (the logic behind the link-down runs above), no DDS and
# no root: label unit.
add_executable(telemetry_gap_tests telemetry_gap_test.cpp)
target_link_libraries(telemetry_gap_tests PRIVATE quadsmc::monitor GTest::gtest_main quadsmc_warnings)
gtest_discover_tests(telemetry_gap_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 30)
