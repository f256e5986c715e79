#pragma once
// Test helper: configs/paper.yaml with a variants.plugins block, written into a folder of its
// own with the plugin libraries copied under DIR/plugins/ (so `library:` is relative to the
// scenario file, as a user writes it).
#include <sys/stat.h>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

namespace quadsmc::testing {

/// The plugins the tests build (tests/plugin/CMakeLists.txt).
inline std::string TestPlugin(const std::string& file) {
  return std::string(QUADSMC_BINARY_DIR) + "/test-plugins/" + file;
}

/// my_pd with the builtin pid's parameters of configs/paper.yaml.
inline const char* kMyPdParams =
    "{heading_kp: 5.0, heading_kd: 0.02, derivative_tau_s: 0.01, lateral_gain: 1.0, "
    "yaw_rate_limit: 10.0, speed_kp: 20.0, speed_ki: 100.0, integral_limit: 5.0, accel_limit: 50.0}";

inline std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Writes DIR/scenario.yaml: paper.yaml with its `plugins: []` line replaced by `plugins_yaml`
/// (the lines of the list, indented as under variants:), and copies each of `libraries` (files
/// of TestPlugin) to DIR/plugins/. Returns the scenario's path.
inline std::string WritePluginScenario(const std::string& dir, const std::string& plugins_yaml,
                                       const std::vector<std::string>& libraries) {
  ::mkdir(dir.c_str(), 0755);
  ::mkdir((dir + "/plugins").c_str(), 0755);
  for (const std::string& lib : libraries) {
    std::ofstream(dir + "/plugins/" + lib, std::ios::binary) << ReadAll(TestPlugin(lib));
  }
  const std::string paper = ReadAll(std::string(QUADSMC_SOURCE_DIR) + "/configs/paper.yaml");
  const std::size_t at = paper.find("\n  plugins: []");
  if (at == std::string::npos) throw std::runtime_error("paper.yaml has no 'plugins: []' line");
  const std::size_t end = paper.find('\n', at + 1);
  const std::string text = paper.substr(0, at + 1) + plugins_yaml + paper.substr(end);
  const std::string path = dir + "/scenario.yaml";
  std::ofstream(path) << text;
  return path;
}

}  // namespace quadsmc::testing
