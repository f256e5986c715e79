# DDS tests (label dds): the wrapper and codecs. Each test builds its own loopback-only domain
# with a unique Discovery Tag (pid + counter), so concurrent ctest runs never see each other.
add_executable(dds_tests
  codec_test.cpp
  cdr_test.cpp
  wrapper_test.cpp
  pubsub_test.cpp
  waitset_test.cpp)
target_link_libraries(dds_tests PRIVATE quadsmc::msg GTest::gtest_main quadsmc_warnings)
target_compile_definitions(dds_tests PRIVATE QUADSMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(dds_tests PROPERTIES LABELS dds TIMEOUT 120 DISCOVERY_TIMEOUT 30)
