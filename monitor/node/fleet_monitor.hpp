#pragma once
#include "quadsmc/config/scenario.hpp"
#include "quadsmc/runtime/node.hpp"

namespace quadsmc::monitor_node {
/// The monitor of a fleet: every vehicle's rows and the fleet's outputs (fleet_monitor.cpp,
/// docs/fleet.md).
int RunFleet(const config::Scenario& base, const runtime::NodeArgs& args);
}  // namespace quadsmc::monitor_node
