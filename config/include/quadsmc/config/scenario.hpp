#pragma once
/// The scenario: one YAML file describes the whole system, the simulation config
/// (config/sim_config.hpp) and the deployment config (config/deployment.hpp). Loading it reads
/// every block strictly (config/yaml_reader.hpp: FILE:LINE:COL errors, --set overrides) and
/// checks what spans both (every hot variant placed on a host).
#include <string>
#include <vector>

#include "quadsmc/config/deployment.hpp"
#include "quadsmc/config/fleet.hpp"
#include "quadsmc/config/sim_config.hpp"
#include "quadsmc/config/yaml_reader.hpp"

namespace quadsmc::config {

struct Scenario : SimConfig, Deployment {
  FleetBlock fleet;          // the `fleet:` block (docs/fleet.md); count 1: one vehicle
  std::string source;        // file path
  std::string config_hash;   // FNV-1a 64 of the effective YAML (after --set), hex
  std::string effective_yaml;
};

/// Loads, applies "key.path=value" overrides, decodes strictly and validates.
/// Throws ConfigError whose what() holds every problem, one per line.
Scenario LoadScenario(const std::string& path, const std::vector<std::string>& overrides = {});

/// A scenario file read and parsed once (config/yaml_reader.hpp: ParsedFile), for loading it
/// many times with different overrides (a batch's cells). Parsing throws the ConfigError
/// LoadScenario throws for an unreadable file or a YAML syntax error.
using ParsedScenario = ParsedFile;
inline ParsedScenario ParseScenario(const std::string& path) { return ParsedFile::Parse(path); }

/// Exactly LoadScenario(parsed.path(), overrides) (the same Scenario, config hash and effective
/// YAML; the same errors, FILE:LINE:COL and key) without reading or parsing the file again.
/// Safe to call from several threads on one ParsedScenario.
Scenario LoadScenarioReusingParse(const ParsedScenario& parsed,
                                  const std::vector<std::string>& overrides = {});

}  // namespace quadsmc::config
