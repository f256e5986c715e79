# The in-process simulation (quadsmc sim, the tests, the benchmarks) and what every run shares:
# the controller lineup, summary.json, the printed report and the figures.
add_library(quadsmc_sim STATIC src/runner.cpp src/stepper.cpp src/lineup.cpp src/output.cpp
  src/uncertainty.cpp src/fleet.cpp src/fleet_distributed.cpp)
add_library(quadsmc::sim ALIAS quadsmc_sim)
target_include_directories(quadsmc_sim PUBLIC include)
target_link_libraries(quadsmc_sim
  PUBLIC quadsmc::config
  PRIVATE quadsmc_warnings nlohmann_json::nlohmann_json)
target_compile_definitions(quadsmc_sim PRIVATE
  QUADSMC_VERSION="${PROJECT_VERSION}"
  QUADSMC_FIGURES_SCRIPT="${PROJECT_SOURCE_DIR}/monitor/scripts/figures.py"
  QUADSMC_FLEET_SCRIPT="${PROJECT_SOURCE_DIR}/monitor/scripts/fleet_top.py")
