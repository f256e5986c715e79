# Recordings of a run's DDS topics as MCAP (docs/recording.md): the topic channels, sim's
# run.mcap (an observer of the in-process run); the record and inspect verbs build on it.
add_library(quadsmc_recorder STATIC src/recorder.cpp src/inspect.cpp src/record.cpp
            src/replay.cpp src/play.cpp)
add_library(quadsmc::recorder ALIAS quadsmc_recorder)
target_include_directories(quadsmc_recorder PUBLIC include)
target_link_libraries(quadsmc_recorder PUBLIC quadsmc::mcap quadsmc::sim quadsmc::msg quadsmc::health
                      PRIVATE quadsmc_warnings)
target_compile_definitions(quadsmc_recorder PRIVATE
  QUADSMC_REPLAY_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/scripts/replay_plot.py")
