#pragma once
/// The monitor role of a distributed run (the body of quadsmc-monitor), as a library.
#include "quadsmc/runtime/node.hpp"
#include "quadsmc/sim/runner.hpp"

namespace quadsmc::monitor_node {

/// Runs the monitor; returns the exit code (the verdict: 0 pass, 1 fail).
int Run(const config::Scenario& sc, const runtime::NodeArgs& args);

/// The run's statistics for summary.json, "distributed": the plant's misses and achieved rate
/// from its Status once it has published the last step (misses -1 when that never comes).
sim::RunStats DistributedStats(runtime::Bus* bus, const config::Scenario& sc);

}  // namespace quadsmc::monitor_node
