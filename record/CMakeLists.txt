# MCAP recording files (docs/recording.md): the writer and the validating reader. Standard library
# and libzstd only; below every layer that records (sim's run.mcap, record, inspect).
find_package(zstd REQUIRED)
add_library(quadsmc_mcap STATIC src/writer.cpp src/reader.cpp src/crc32.cpp src/parts.cpp)
add_library(quadsmc::mcap ALIAS quadsmc_mcap)
target_include_directories(quadsmc_mcap PUBLIC include)
target_link_libraries(quadsmc_mcap PRIVATE quadsmc_warnings zstd::libzstd_shared)
