#pragma once
// Test helpers: the paper scenario as shipped in configs/paper.yaml, with overrides.
#include <string>
#include <vector>

#include "quadsmc/sim/runner.hpp"
#include "quadsmc/config/scenario.hpp"

namespace quadsmc::testing {

inline std::string PaperConfig() { return std::string(QUADSMC_SOURCE_DIR) + "/configs/paper.yaml"; }

inline app::Scenario Paper(const std::vector<std::string>& sets = {}) {
  return app::LoadScenario(PaperConfig(), sets);
}

inline app::RunResult RunPaper(const std::vector<std::string>& sets = {}) {
  return app::RunInProcess(Paper(sets), nullptr);
}

}  // namespace quadsmc::testing
