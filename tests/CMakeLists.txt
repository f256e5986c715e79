# unit/ (label unit), integration/ (label integration, in-process), dds/ (label dds, processes).
# quadsmc_test(NAME LABEL LIBS lib... SOURCES file...): each suite links only what it tests.
function(quadsmc_test name label)
  cmake_parse_arguments(T "" "" "LIBS;SOURCES" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main GTest::gmock quadsmc_warnings)
  target_compile_definitions(${name} PRIVATE
    QUADSMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" QUADSMC_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 30)
endfunction()

quadsmc_test(unit_tests unit LIBS quadsmc::config SOURCES
  unit/controller/ssosm_test.cpp
  unit/controller/amsmc_test.cpp
  unit/controller/variants_test.cpp
  unit/plant/plant_test.cpp
  unit/plant/step_protocol_test.cpp
  unit/guidance/guidance_test.cpp
  unit/disturbance/disturbance_test.cpp
  unit/monitor/monitor_test.cpp
  unit/config/scenario_test.cpp)

# Its own executable: it replaces the global operator new to count allocations.
quadsmc_test(allocation_tests unit LIBS quadsmc::sim SOURCES unit/alloc/step_allocation_test.cpp)

quadsmc_test(integration_tests integration LIBS quadsmc::sim SOURCES
  integration/paper_scenario_test.cpp
  integration/variants_test.cpp
  integration/robustness_test.cpp
  integration/cli_test.cpp
  integration/guidance_test.cpp)

if(QUADSMC_WITH_DDS)
  add_subdirectory(dds)
  add_subdirectory(system)
  add_subdirectory(security)
  add_subdirectory(netns)
endif()

# The suite's rule: no test bounds a wall-clock figure from above (tests/lint/wallclock_bounds.sh).
add_test(NAME Lint.NoWallClockUpperBoundsInTests
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lint/wallclock_bounds.sh ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(Lint.NoWallClockUpperBoundsInTests PROPERTIES LABELS unit TIMEOUT 60)

# The layer diagram of docs/architecture.md: no include from a lower layer to a higher one.
add_test(NAME Lint.LayersIncludeOnlyDownwards
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/lint/layers.py ${PROJECT_SOURCE_DIR})
set_tests_properties(Lint.LayersIncludeOnlyDownwards PROPERTIES LABELS unit TIMEOUT 60)

# The wire contract read by standard tools other than Cyclone's idlc (label external): the
# strict fastddsgen (Debian) and Foxglove's OMG IDL parser (npm, tests/external/package-lock.json).
add_test(NAME External.IdlPassesFastddsgen
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/external/fastddsgen_check.sh
                 ${PROJECT_SOURCE_DIR}/idl/quadsmc/msg.idl)
add_test(NAME External.IdlPassesFoxgloveOmgidlParser
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/external/run_node_check.sh idl_check.mjs
                 ${PROJECT_SOURCE_DIR}/idl/quadsmc/msg.idl)
set_tests_properties(External.IdlPassesFastddsgen External.IdlPassesFoxgloveOmgidlParser PROPERTIES
                     LABELS external SKIP_RETURN_CODE 77 TIMEOUT 120)
