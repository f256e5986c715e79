add_subdirectory(plugin)  # the plugins the plugin tests load (examples/plugin in tree, faulty ones)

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
  unit/guidance/waypoints_test.cpp
  unit/disturbance/disturbance_test.cpp
  unit/monitor/monitor_test.cpp
  unit/monitor/shadow_test.cpp
  unit/config/scenario_test.cpp
  unit/config/yaml_reader_test.cpp
  unit/common/memo_math_test.cpp)

# Its own executable: it replaces the global operator new to count allocations.
quadsmc_test(allocation_tests unit LIBS quadsmc::sim SOURCES unit/alloc/step_allocation_test.cpp)

quadsmc_test(mcap_tests unit LIBS quadsmc::mcap SOURCES unit/record/mcap_test.cpp unit/record/parts_test.cpp)

quadsmc_test(integration_tests integration LIBS quadsmc::sim SOURCES
  integration/paper_scenario_test.cpp
  integration/variants_test.cpp
  integration/events_test.cpp
  integration/robustness_test.cpp
  integration/cli_test.cpp
  integration/guidance_test.cpp
  integration/uncertainty_test.cpp
  integration/resync_test.cpp
  integration/fleet_test.cpp)

# Controller plugins (docs/control-room.md): `quadsmc sim` with the example and the faulty
# test plugins (tests/plugin), and the install + out-of-tree build of examples/plugin.
quadsmc_test(plugin_tests integration LIBS quadsmc::sim nlohmann_json::nlohmann_json SOURCES
  integration/plugin_test.cpp)
add_dependencies(plugin_tests test_plugins quadsmc_cli)
if(TARGET quadsmc-controller)
  add_dependencies(plugin_tests quadsmc-controller)  # APluginNameIsKnownOnlyThroughItsScenario
endif()
set(plugin_prefix ${PROJECT_BINARY_DIR}/test-plugin-prefix)
add_test(NAME Plugin.InstallsHeaderAndPackageConfig
         COMMAND bash -c "rm -rf '${plugin_prefix}' && ${CMAKE_COMMAND} --install '${PROJECT_BINARY_DIR}' --prefix '${plugin_prefix}' && test -f '${plugin_prefix}/include/quadsmc/plugin/plugin.hpp' && test -f '${plugin_prefix}/${CMAKE_INSTALL_LIBDIR}/cmake/quadsmc/quadsmcConfig.cmake'")
add_test(NAME Plugin.ExampleBuildsOutOfTreeAndFlies
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/plugin/out_of_tree.sh ${PROJECT_SOURCE_DIR}
                 ${PROJECT_BINARY_DIR} ${plugin_prefix})
set_tests_properties(Plugin.InstallsHeaderAndPackageConfig PROPERTIES LABELS integration TIMEOUT 120
                     FIXTURES_SETUP plugin_prefix)
set_tests_properties(Plugin.ExampleBuildsOutOfTreeAndFlies PROPERTIES LABELS integration TIMEOUT 300
                     FIXTURES_REQUIRED plugin_prefix)

# quadsmc batch (tools/batch): the grid, and the command run as a user runs it (GNU parallel).
quadsmc_test(batch_tests integration LIBS quadsmc::batch nlohmann_json::nlohmann_json SOURCES
  integration/batch_test.cpp)

if(QUADSMC_WITH_DDS)
  add_subdirectory(dds)
  add_subdirectory(system)
  add_subdirectory(security)
  add_subdirectory(netns)
  add_subdirectory(external)  # the Fast DDS program (needs a launch)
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

if(QUADSMC_WITH_DDS)
  # The recordings the tests make, read by the official MCAP readers (docs/recording.md):
  # `sim` of the paper scenario (zstd chunks) and of a planned swap (uncompressed chunks), then
  # tests/external/mcap_check.mjs on both run directories.
  set(rec_dir ${PROJECT_BINARY_DIR}/test-recordings)
  add_test(NAME External.Recordings.SimPaper
           COMMAND $<TARGET_FILE:quadsmc_cli> sim ${PROJECT_SOURCE_DIR}/configs/paper.yaml
                   --out ${rec_dir}/sim-paper --no-figures)
  add_test(NAME External.Recordings.SimSwapUncompressed
           COMMAND $<TARGET_FILE:quadsmc_cli> sim ${PROJECT_SOURCE_DIR}/configs/paper.yaml
                   --out ${rec_dir}/sim-swap --no-figures --mcap-compression none
                   "--set=variants.schedule=[{t_s: 10.0, variant: amsmc-fosm}]")
  set_tests_properties(External.Recordings.SimPaper External.Recordings.SimSwapUncompressed PROPERTIES
                       LABELS external TIMEOUT 300 FIXTURES_SETUP mcap_recordings)
  add_test(NAME External.McapReadByOfficialReaders
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/external/run_node_check.sh mcap_check.mjs
                   ${rec_dir}/sim-paper ${rec_dir}/sim-swap)
  set_tests_properties(External.McapReadByOfficialReaders PROPERTIES
                       LABELS external SKIP_RETURN_CODE 77 TIMEOUT 300 FIXTURES_REQUIRED mcap_recordings)
endif()
