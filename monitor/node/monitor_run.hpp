#pragma once
/// The monitor role of a distributed run (the body of quadsmc-monitor), as a library.
#include "quadsmc/runtime/node.hpp"

namespace quadsmc::monitor_node {

/// Runs the monitor; returns the exit code (the verdict: 0 pass, 1 fail).
int Run(const config::Scenario& sc, const runtime::NodeArgs& args);

}  // namespace quadsmc::monitor_node
