# A second DDS implementation against a running launch (label external): Fast DDS 2.9 (Debian's
# libfastrtps-dev), its types generated at build time by fastddsgen from the project's IDL.
# Built only where both are found; otherwise the test reports "Skipped" with the reason.
find_program(QUADSMC_FASTDDSGEN fastddsgen)
find_package(fastrtps QUIET)
find_package(fastcdr QUIET)
if(QUADSMC_FASTDDSGEN AND fastrtps_FOUND AND fastcdr_FOUND)
  set(gen ${CMAKE_CURRENT_BINARY_DIR}/fastdds_gen)
  set(idl ${PROJECT_SOURCE_DIR}/idl/quadsmc/msg.idl)
  add_custom_command(
    OUTPUT ${gen}/msg.h ${gen}/msg.cxx ${gen}/msgPubSubTypes.h ${gen}/msgPubSubTypes.cxx
    COMMAND ${CMAKE_COMMAND} -E make_directory ${gen}
    COMMAND ${CMAKE_COMMAND} -E copy ${idl} ${gen}/msg.idl
    COMMAND ${QUADSMC_FASTDDSGEN} -replace msg.idl
    WORKING_DIRECTORY ${gen}
    DEPENDS ${idl}
    COMMENT "fastddsgen: Fast DDS types from idl/quadsmc/msg.idl"
    VERBATIM)
  # The generated code keeps its own warnings: no quadsmc_warnings here.
  add_executable(quadsmc-fastdds-probe fastdds_probe.cpp ${gen}/msg.cxx ${gen}/msgPubSubTypes.cxx)
  target_include_directories(quadsmc-fastdds-probe PRIVATE ${gen})
  target_link_libraries(quadsmc-fastdds-probe PRIVATE fastrtps fastcdr)
  set_target_properties(quadsmc-fastdds-probe PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

  add_executable(fastdds_interop_tests fastdds_interop_test.cpp)
  target_link_libraries(fastdds_interop_tests PRIVATE quadsmc::controller GTest::gtest_main quadsmc_warnings)
  target_compile_definitions(fastdds_interop_tests PRIVATE
    QUADSMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" QUADSMC_BINARY_DIR="${PROJECT_BINARY_DIR}"
    QUADSMC_FASTDDS_PROBE="$<TARGET_FILE:quadsmc-fastdds-probe>")
  add_dependencies(fastdds_interop_tests quadsmc-fastdds-probe)
  add_test(NAME External.FastDdsJoinsADomainIsolatedLaunchReadsAndSwaps COMMAND fastdds_interop_tests)
else()
  add_test(NAME External.FastDdsJoinsADomainIsolatedLaunchReadsAndSwaps
           COMMAND sh -c "echo 'SKIP: Fast DDS not found (fastddsgen: ${QUADSMC_FASTDDSGEN}, fastrtps: ${fastrtps_FOUND}, fastcdr: ${fastcdr_FOUND}); apt-get install -y fastddsgen libfastrtps-dev (./quadsmc build installs them as root), then reconfigure'; exit 77")
endif()
set_tests_properties(External.FastDdsJoinsADomainIsolatedLaunchReadsAndSwaps PROPERTIES
                     LABELS external RUN_SERIAL TRUE SKIP_RETURN_CODE 77 TIMEOUT 300)
