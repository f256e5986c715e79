#pragma once
// Test helpers: the paper scenario as shipped in configs/paper.yaml, with overrides (config only:
// the unit tests link quadsmc::config, not the simulation).
#include <string>
#include <vector>

#include "quadsmc/config/scenario.hpp"

namespace quadsmc::testing {

inline std::string PaperConfig() { return std::string(QUADSMC_SOURCE_DIR) + "/configs/paper.yaml"; }

inline config::Scenario Paper(const std::vector<std::string>& sets = {}) {
  return config::LoadScenario(PaperConfig(), sets);
}

}  // namespace quadsmc::testing
