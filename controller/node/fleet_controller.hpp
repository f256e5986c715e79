#pragma once
#include "quadsmc/config/scenario.hpp"
#include "quadsmc/runtime/node.hpp"

namespace quadsmc::controller_node {
/// The controller of a fleet: one shard of its vehicles (fleet_controller.cpp, docs/fleet.md).
int RunFleet(const config::Scenario& base, const runtime::NodeArgs& args);
}  // namespace quadsmc::controller_node
