// Fuzz target: the strict YAML scenario loader, quadsmc::config::LoadScenario(path, overrides).
//
// Input layout: the bytes up to the first NUL are the scenario file (written to a temp file,
// because the loader takes a path); every further NUL-separated chunk is one `--set key=value`
// override. So a plain YAML file is a valid input, and "paper.yaml\0controller.k0=abc" fuzzes
// the override path too.
//
// Oracles (any violation aborts, i.e. is a finding):
//   * the loader returns a Scenario or throws quadsmc::ConfigError; no other exception escapes
//     (anything else makes `quadsmc sim/launch` exit 3 "runtime failure" instead of 2 "bad input");
//   * a ConfigError lists at least one problem and starts with its origin: the file path or
//     "--set ..." (README: FILE:LINE:COL: key.path: message);
//   * a loaded Scenario is usable: every component constructor accepts its validated params, the
//     step count is positive, and the effective YAML loads again to the same config hash.
// Cosmetic deviations are counted and printed at exit as notes, not findings: a message without
// its final newline (the CLI prints what() as is), a problem spread over several lines because
// the loader echoes a key, value or --set text holding a line break.
// QUADSMC_FUZZ_SCENARIO_IGNORE=TEXT (environment) tolerates escaped exceptions whose message
// contains TEXT: to keep fuzzing past a finding that is known and reported but not fixed yet.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "quadsmc/config/scenario.hpp"
#include "quadsmc/config.hpp"

namespace {

std::string g_path;       // the scenario temp file, rewritten for every input
std::string g_reload;     // temp file for the effective-YAML reload check
std::string g_ignore;     // QUADSMC_FUZZ_SCENARIO_IGNORE
std::map<std::string, unsigned long> g_notes;

[[noreturn]] void Finding(const std::string& what) {
  std::fprintf(stderr, "fuzz_scenario: FINDING: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

std::string MakeTemp(const char* what) {
  const char* dir = std::getenv("TMPDIR");
  std::string templ = std::string(dir != nullptr && *dir != '\0' ? dir : "/tmp") +
                      "/quadsmc-fuzz-" + what + "-XXXXXX";
  std::vector<char> buf(templ.begin(), templ.end());
  buf.push_back('\0');
  const int fd = mkstemp(buf.data());
  if (fd < 0) {
    std::perror("fuzz_scenario: mkstemp");
    std::exit(1);
  }
  close(fd);
  return std::string(buf.data());
}

void RemoveTemps() {
  if (!g_path.empty()) std::remove(g_path.c_str());
  if (!g_reload.empty()) std::remove(g_reload.c_str());
}

void WriteFile(const std::string& path, const char* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(data, static_cast<std::streamsize>(size));
  if (!out) Finding("cannot write " + path);
}

void Note(const std::string& what) { ++g_notes[what]; }

void PrintNotes() {
  for (const auto& [what, count] : g_notes) {
    std::fprintf(stderr, "fuzz_scenario: note: %s (%lu inputs)\n", what.c_str(), count);
  }
}

void CheckErrorText(const std::string& text) {
  if (text.empty()) Finding("ConfigError with an empty message");
  if (text.rfind(g_path, 0) != 0 && text.rfind("--set ", 0) != 0) {
    Finding("error names neither the file nor a --set override: '" +
            text.substr(0, text.find('\n')) + "'");
  }
  if (text.back() != '\n') Note("ConfigError message without a final newline");
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(start, end - start);
    if (line.rfind(g_path, 0) != 0 && line.rfind("--set ", 0) != 0) {
      Note("a problem spread over several lines (echoed text with a line break)");
      break;
    }
    start = end + 1;
  }
}

void CheckLoaded(const quadsmc::config::Scenario& s) {
  if (!(s.dt() > 0.0) || s.last_tick() <= 0) Finding("loaded scenario has no steps");
  if (s.config_hash.size() != 16) Finding("config hash is not 16 hex digits");
  try {
    const quadsmc::plant::Plant plant(s.plant);
    const quadsmc::guidance::Guidance guidance(s.guidance);
    const quadsmc::disturbance::Disturbance disturbance(s.disturbance);
    const quadsmc::controller::AmsmcController controller(s.controller, s.vehicle());
    const quadsmc::monitor::Monitor monitor(s.monitor);
    (void)s.InitialPlantState();
  } catch (const std::exception& e) {
    Finding(std::string("a validated scenario is rejected by a component: ") + e.what());
  }
  // The effective YAML is what summary.json records and what --print-config shows: it must
  // describe the same scenario.
  WriteFile(g_reload, s.effective_yaml.data(), s.effective_yaml.size());
  try {
    const quadsmc::config::Scenario again = quadsmc::config::LoadScenario(g_reload);
    if (again.config_hash != s.config_hash) Finding("effective YAML reloads to another hash");
  } catch (const std::exception& e) {
    Finding(std::string("effective YAML does not load again: ") + e.what());
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  g_path = MakeTemp("scenario");
  g_reload = MakeTemp("reload");
  if (const char* ignore = std::getenv("QUADSMC_FUZZ_SCENARIO_IGNORE")) g_ignore = ignore;
  std::atexit(RemoveTemps);
  std::atexit(PrintNotes);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const char* text = reinterpret_cast<const char*>(data);
  std::size_t yaml_size = 0;
  while (yaml_size < size && text[yaml_size] != '\0') ++yaml_size;
  std::vector<std::string> overrides;
  for (std::size_t i = yaml_size + 1; i < size;) {
    std::size_t j = i;
    while (j < size && text[j] != '\0') ++j;
    overrides.emplace_back(text + i, j - i);
    i = j + 1;
  }
  WriteFile(g_path, text, yaml_size);
  try {
    const quadsmc::config::Scenario s = quadsmc::config::LoadScenario(g_path, overrides);
    CheckLoaded(s);
  } catch (const quadsmc::ConfigError& e) {
    CheckErrorText(e.what());
  } catch (const std::exception& e) {
    if (!g_ignore.empty() && std::string(e.what()).find(g_ignore) != std::string::npos) return 0;
    Finding(std::string("LoadScenario threw a non-ConfigError exception: ") + e.what());
  } catch (...) {
    Finding("LoadScenario threw a non-std::exception");
  }
  return 0;
}
