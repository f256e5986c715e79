# DDS Security tests (label security): `quadsmc security init`, and the wrapper with real Cyclone
# DDS under the strict governance (loopback only, own Discovery Tags). The fixtures
# security.pki_a / security.pki_b run the real CLI into two directories (B = a foreign CA).
set(QUADSMC_SECURITY_PKI ${CMAKE_CURRENT_BINARY_DIR}/pki)
file(MAKE_DIRECTORY ${QUADSMC_SECURITY_PKI})

add_executable(security_tests security_test.cpp)
target_link_libraries(security_tests PRIVATE quadsmc::security quadsmc::msg GTest::gtest_main
                      quadsmc_warnings)
target_compile_definitions(security_tests PRIVATE
  QUADSMC_BINARY_DIR="${PROJECT_BINARY_DIR}" QUADSMC_SECURITY_PKI="${QUADSMC_SECURITY_PKI}")
add_dependencies(security_tests quadsmc_cli)

foreach(pki a b)
  add_test(NAME security.pki_${pki}
           COMMAND quadsmc_cli security init --force ${QUADSMC_SECURITY_PKI}/${pki})
  set_tests_properties(security.pki_${pki} PROPERTIES LABELS security FIXTURES_SETUP security_pki
                       TIMEOUT 60)
endforeach()
gtest_discover_tests(security_tests
                     PROPERTIES LABELS security FIXTURES_REQUIRED security_pki TIMEOUT 120
                     DISCOVERY_TIMEOUT 30)
# The secured-versus-plain round-trip figures are bench/dds/security_roundtrip.cpp's.
