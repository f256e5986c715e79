# DDS round-trip benchmark over the wrapper (plain main, prints one JSON object).
add_executable(bench_dds_roundtrip roundtrip.cpp)
target_link_libraries(bench_dds_roundtrip PRIVATE quadsmc::msg quadsmc_warnings)
# Secured versus plain lockstep hop (plain main, prints one JSON object; needs a PKI directory).
add_executable(bench_security_roundtrip security_roundtrip.cpp)
target_link_libraries(bench_security_roundtrip PRIVATE quadsmc::msg quadsmc_warnings)
