# An out-of-tree controller plugin for quadsmc: only the installed package is needed.
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=<quadsmc install prefix> && cmake --build build
# gives build/libmy_pd.so; name it in a scenario's variants.plugins (docs/control-room.md).
cmake_minimum_required(VERSION 3.22)
project(my_pd LANGUAGES CXX)

find_package(quadsmc REQUIRED)

add_library(my_pd MODULE my_pd.cpp)
target_link_libraries(my_pd PRIVATE quadsmc::plugin)
set_target_properties(my_pd PROPERTIES PREFIX "lib" CXX_VISIBILITY_PRESET hidden)
