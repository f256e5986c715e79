# Scenario loading and in-process running: shared by the CLI and the DDS nodes.
add_library(quadsmc_app STATIC src/scenario.cpp src/runner.cpp src/output.cpp src/lineup.cpp)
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
  target_sources(quadsmc_cli PRIVATE src/launch.cpp src/swap.cpp src/multihost.cpp src/agent.cpp
                 src/subprocess.cpp)
  target_compile_definitions(quadsmc_cli PRIVATE QUADSMC_HAVE_DDS=1)
  target_link_libraries(quadsmc_cli PRIVATE quadsmc::node)
  # quadsmc list/status/top/echo/hz/doctor (cli/src/health*.cpp)
  target_sources(quadsmc_cli PRIVATE src/health.cpp src/health_observer.cpp src/health_assess.cpp
                 src/health_fields.cpp src/health_echo_hz.cpp src/health_top.cpp)
  target_link_libraries(quadsmc_cli PRIVATE nlohmann_json::nlohmann_json)
endif()
if(QUADSMC_WITH_DDS)
  # quadsmc security init (cli/src/security.cpp); a library so tests/security can call it too.
  add_library(quadsmc_security STATIC src/security.cpp)
  add_library(quadsmc::security ALIAS quadsmc_security)
  target_include_directories(quadsmc_security PUBLIC include)
  target_link_libraries(quadsmc_security PUBLIC quadsmc::dds CLI11::CLI11 PRIVATE quadsmc_warnings)
  target_link_libraries(quadsmc_cli PRIVATE quadsmc::security)
endif()
