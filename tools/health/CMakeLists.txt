# The health tools (quadsmc list/status/top/echo/hz/doctor): the DDS observer, the assessment of
# what it sees, the field tables and the reports. Compiled once, for the command and the tests.
add_library(quadsmc_health STATIC
  src/health_reports.cpp
  src/health_observer.cpp
  src/health_assess.cpp
  src/health_fields.cpp
  src/health_echo_hz.cpp
  src/health_top.cpp)
add_library(quadsmc::health ALIAS quadsmc_health)
target_include_directories(quadsmc_health PUBLIC include)
target_link_libraries(quadsmc_health PUBLIC quadsmc::msg
                      PRIVATE quadsmc::config quadsmc_warnings nlohmann_json::nlohmann_json)
