#pragma once
/// The controllers of a run: which variants run (the initial one first, then the standbys in
/// failover priority order) and the scheduled swaps, as variant ids and steps.
#include <cstdint>
#include <string>
#include <vector>

#include "quadsmc/config/scenario.hpp"
#include "quadsmc/plant/arbiter.hpp"

namespace quadsmc::sim {

struct ControllerLineup {
  std::vector<std::int32_t> variants;      // ids; [0] is active at t0
  std::vector<std::string> names;          // the same, by name
  std::vector<std::pair<Tick, std::int32_t>> schedule;
};

ControllerLineup LineupOf(const config::Scenario& sc);
plant::ArbiterConfig ArbiterConfigOf(const config::Scenario& sc);

}  // namespace quadsmc::sim
