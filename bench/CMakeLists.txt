add_executable(bench_closed_loop closed_loop_bench.cpp)
target_link_libraries(bench_closed_loop PRIVATE quadsmc::sim benchmark::benchmark quadsmc_warnings)
target_compile_definitions(bench_closed_loop PRIVATE QUADSMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_executable(bench_mcap_writer mcap_writer_bench.cpp)
target_link_libraries(bench_mcap_writer PRIVATE quadsmc::mcap benchmark::benchmark quadsmc_warnings)
if(QUADSMC_WITH_DDS)
  add_subdirectory(dds)
endif()

# Where the time of one in-process step goes: each component alone over the paper run's inputs.
add_executable(bench_loop_breakdown loop_breakdown_bench.cpp)
target_link_libraries(bench_loop_breakdown PRIVATE quadsmc::sim benchmark::benchmark quadsmc_warnings)
target_compile_definitions(bench_loop_breakdown PRIVATE QUADSMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Fleets in process: cost per vehicle-step for N = 1, 10, 100, 1000 (docs/fleet.md).
add_executable(bench_fleet fleet_bench.cpp)
target_link_libraries(bench_fleet PRIVATE quadsmc::sim benchmark::benchmark quadsmc_warnings)
target_compile_definitions(bench_fleet PRIVATE QUADSMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
