#pragma once
/// The plant role of a distributed run (the body of quadsmc-plant): the start-up handshake, the
/// PlantStepper (sim/stepper.hpp) over DDS, the end of the run. A library so that a test can run
/// the real node loop in its own process (the allocation test counts around each step).
#include <functional>

#include "quadsmc/plant/step_protocol.hpp"
#include "quadsmc/runtime/node.hpp"

namespace quadsmc::plant_node {

struct Hooks {
  std::function<void(Tick)> on_step;  // after each integrated step
};

/// The SwapResult of a swap (or failover, request_id -1) that took effect or was refused.
quadsmc_msg_SwapResult SwapResultOf(std::int32_t vehicle, const plant::SwapEvent& e, bool ok,
                                    const std::string& reason);

/// Runs the plant; returns the exit code (throws std::runtime_error on a stopped run).
int Run(const config::Scenario& sc, const runtime::NodeArgs& args, const Hooks& hooks = {});

}  // namespace quadsmc::plant_node
