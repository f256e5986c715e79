#pragma once
#include "quadsmc/config/scenario.hpp"
#include "quadsmc/runtime/node.hpp"

namespace quadsmc::plant_node {
/// The plant of a fleet: every vehicle in one process (fleet_plant.cpp, docs/fleet.md).
int RunFleet(const config::Scenario& base, const runtime::NodeArgs& args);
}  // namespace quadsmc::plant_node
