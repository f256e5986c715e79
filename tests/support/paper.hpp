#pragma once
// Test helpers: the paper scenario (paper_config.hpp) and its in-process run.
#include <string>
#include <vector>

#include "paper_config.hpp"
#include "quadsmc/sim/runner.hpp"

namespace quadsmc::testing {

inline sim::RunResult RunPaper(const std::vector<std::string>& sets = {}) {
  return sim::RunInProcess(Paper(sets), nullptr);
}

}  // namespace quadsmc::testing
