# quadsmc batch: many in-process runs over a grid of sweeps x seeds x variants, sharded and
# merged (docs/batch.md). No DDS: the runs are `sim`'s closed loop, without its outputs.
add_library(quadsmc_batch STATIC src/grid.cpp src/run.cpp src/batch_io.cpp src/merge_plot.cpp)
add_library(quadsmc::batch ALIAS quadsmc_batch)
target_include_directories(quadsmc_batch PUBLIC include)
find_package(Threads REQUIRED)
target_link_libraries(quadsmc_batch PUBLIC quadsmc::sim
                      PRIVATE quadsmc_warnings nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(quadsmc_batch PRIVATE
  QUADSMC_BATCH_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/scripts/batch_plot.py")
