# DDS round-trip benchmark over the wrapper (plain main, prints one JSON object).
add_executable(bench_dds_roundtrip roundtrip.cpp)
target_link_libraries(bench_dds_roundtrip PRIVATE quadsmc::dds quadsmc_warnings)
