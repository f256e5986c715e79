# System tests (label system): quadsmc launch with real processes over Cyclone DDS.
# RUN_SERIAL: each launch uses both cores; timing bounds (stop within 2 s) need them.
add_executable(system_tests launch_test.cpp)
target_link_libraries(system_tests PRIVATE GTest::gtest_main quadsmc_warnings)
target_compile_definitions(system_tests PRIVATE
  QUADSMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" QUADSMC_BINARY_DIR="${PROJECT_BINARY_DIR}")
gtest_discover_tests(system_tests PROPERTIES LABELS system RUN_SERIAL TRUE TIMEOUT 180
                     DISCOVERY_TIMEOUT 30)
