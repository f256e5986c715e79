# The one user command: main() and the registration of its verbs. Linked by nothing.
add_executable(quadsmc_cli src/main.cpp src/batch_verbs.cpp)
set_target_properties(quadsmc_cli PROPERTIES OUTPUT_NAME quadsmc RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(quadsmc_cli PRIVATE quadsmc::sim quadsmc::batch quadsmc_warnings CLI11::CLI11)
if(QUADSMC_WITH_DDS)
  target_sources(quadsmc_cli PRIVATE src/health_verbs.cpp src/security_command.cpp)
  target_compile_definitions(quadsmc_cli PRIVATE QUADSMC_HAVE_DDS=1)
  target_link_libraries(quadsmc_cli PRIVATE quadsmc::launch quadsmc::health quadsmc::security
                        quadsmc::recorder)
endif()
