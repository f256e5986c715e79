#pragma once
/// The controllers of a run: which variants run (the initial one first, then the standbys in
/// failover priority order) and the scheduled swaps, as variant ids and steps.
#include <cstdint>
#include <string>
#include <vector>

#include "quadsmc/config/scenario.hpp"
#include "quadsmc/plant/arbiter.hpp"

namespace quadsmc::app {

struct ControllerLineup {
  std::vector<std::int32_t> variants;      // ids; [0] is active at t0
  std::vector<std::string> names;          // the same, by name
  std::vector<std::pair<Tick, std::int32_t>> schedule;
};

ControllerLineup LineupOf(const Scenario& sc);
plant::ArbiterConfig ArbiterConfigOf(const Scenario& sc);

}  // namespace quadsmc::app
