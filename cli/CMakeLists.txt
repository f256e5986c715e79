# Scenario loading and in-process running: shared by the CLI and the DDS nodes.
add_library(quadsmc_app STATIC src/scenario.cpp src/runner.cpp src/output.cpp)
add_library(quadsmc::app ALIAS quadsmc_app)
target_include_directories(quadsmc_app PUBLIC include)
target_link_libraries(quadsmc_app
  PUBLIC quadsmc::plant quadsmc::guidance quadsmc::disturbance quadsmc::controller quadsmc::monitor
  PRIVATE quadsmc_warnings yaml-cpp nlohmann_json::nlohmann_json)
target_compile_definitions(quadsmc_app PRIVATE
  QUADSMC_VERSION="${PROJECT_VERSION}"
  QUADSMC_FIGURES_SCRIPT="${PROJECT_SOURCE_DIR}/monitor/scripts/figures.py")

add_executable(quadsmc_cli src/main.cpp)
set_target_properties(quadsmc_cli PROPERTIES OUTPUT_NAME quadsmc RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(quadsmc_cli PRIVATE quadsmc::app quadsmc_warnings CLI11::CLI11)
if(QUADSMC_WITH_DDS)
  target_sources(quadsmc_cli PRIVATE src/launch.cpp)
  target_compile_definitions(quadsmc_cli PRIVATE QUADSMC_HAVE_DDS=1)
  target_link_libraries(quadsmc_cli PRIVATE quadsmc::node)
endif()
