# System tests (label system): quadsmc launch with real processes over Cyclone DDS.
# RUN_SERIAL: each launch uses both cores; one at a time keeps the hang deadlines far away.
add_executable(system_tests launch_test.cpp swap_test.cpp uncertainty_launch_test.cpp control_room_test.cpp
               param_live_test.cpp plugin_launch_test.cpp fleet_launch_test.cpp)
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
# On-demand variants (label system): quadsmc start|stop, a swap to a variant that is not running,
# the events' start/stop, against real launches.
add_executable(ondemand_tests ondemand_test.cpp)
target_link_libraries(ondemand_tests PRIVATE nlohmann_json::nlohmann_json GTest::gtest_main quadsmc_warnings)
target_compile_definitions(ondemand_tests PRIVATE
  QUADSMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" QUADSMC_BINARY_DIR="${PROJECT_BINARY_DIR}")
gtest_discover_tests(ondemand_tests PROPERTIES LABELS system RUN_SERIAL TRUE TIMEOUT 300
                     DISCOVERY_TIMEOUT 30)

# The external controller example (examples/external_c, docs/external-controller.md), built as
# an out-of-tree user builds it (its own CMake project, msg.idl from this tree), then joined to
# running launches (label system).
set(QUADSMC_EXTERNAL_C_DIR ${PROJECT_BINARY_DIR}/examples/external_c)
add_test(NAME external_c_configure
         COMMAND ${CMAKE_COMMAND} -S ${PROJECT_SOURCE_DIR}/examples/external_c -B ${QUADSMC_EXTERNAL_C_DIR}
                 -G ${CMAKE_GENERATOR} -DCMAKE_BUILD_TYPE=Release -DCMAKE_C_COMPILER=${CMAKE_C_COMPILER}
                 -DCMAKE_C_COMPILER_LAUNCHER=${CMAKE_C_COMPILER_LAUNCHER})
add_test(NAME external_c_build COMMAND ${CMAKE_COMMAND} --build ${QUADSMC_EXTERNAL_C_DIR})
set_tests_properties(external_c_configure PROPERTIES LABELS system FIXTURES_SETUP external_c_configured)
set_tests_properties(external_c_build PROPERTIES LABELS system FIXTURES_REQUIRED external_c_configured
                     FIXTURES_SETUP external_c_built)
add_executable(external_controller_tests external_controller_test.cpp)
target_link_libraries(external_controller_tests PRIVATE quadsmc::msg nlohmann_json::nlohmann_json
                      GTest::gtest_main quadsmc_warnings)
target_compile_definitions(external_controller_tests PRIVATE
  QUADSMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" QUADSMC_BINARY_DIR="${PROJECT_BINARY_DIR}"
  QUADSMC_EXTERNAL_C="${QUADSMC_EXTERNAL_C_DIR}/quadsmc-external-c")
gtest_discover_tests(external_controller_tests PROPERTIES LABELS system RUN_SERIAL TRUE TIMEOUT 180
                     FIXTURES_REQUIRED external_c_built DISCOVERY_TIMEOUT 30)
# The out-of-tree way to msg.idl: `cmake --install` puts it in PREFIX/share/quadsmc/idl, and the
# example configures against that directory; a directory without it is named.
set(QUADSMC_EXTERNAL_C_PREFIX ${PROJECT_BINARY_DIR}/examples/idl_prefix)
add_test(NAME external_c_install_idl
         COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${QUADSMC_EXTERNAL_C_PREFIX} --component idl)
add_test(NAME external_c_configure_installed_idl
         COMMAND ${CMAKE_COMMAND} -S ${PROJECT_SOURCE_DIR}/examples/external_c
                 -B ${PROJECT_BINARY_DIR}/examples/external_c_installed -G ${CMAKE_GENERATOR}
                 -DQUADSMC_IDL_DIR=${QUADSMC_EXTERNAL_C_PREFIX}/share/quadsmc/idl)
add_test(NAME external_c_configure_missing_idl
         COMMAND ${CMAKE_COMMAND} -S ${PROJECT_SOURCE_DIR}/examples/external_c
                 -B ${PROJECT_BINARY_DIR}/examples/external_c_missing -G ${CMAKE_GENERATOR}
                 -DQUADSMC_IDL_DIR=${PROJECT_BINARY_DIR}/examples/no_such_dir)
set_tests_properties(external_c_install_idl PROPERTIES LABELS system FIXTURES_SETUP external_c_idl_installed)
set_tests_properties(external_c_configure_installed_idl PROPERTIES LABELS system
                     FIXTURES_REQUIRED external_c_idl_installed
                     PASS_REGULAR_EXPRESSION "quadsmc wire contract: ${QUADSMC_EXTERNAL_C_PREFIX}/share/quadsmc/idl/quadsmc/msg.idl")
set_tests_properties(external_c_configure_missing_idl PROPERTIES LABELS system
                     PASS_REGULAR_EXPRESSION "no quadsmc/msg.idl in")
