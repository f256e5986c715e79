#pragma once
/// `quadsmc agent --host NAME CONFIG [--tag T]`: the per-machine daemon of multi-host runs
/// (docs/multihost.md). It joins the domain with the host's generated Cyclone configuration and,
/// on AgentRequest samples from a launcher, starts and stops this host's quadsmc processes
/// (the local launcher's argv plus --dds-config FILE) and reports them (AgentReport: pid, exit
/// status) together with a 4 Hz heartbeat. A run whose launcher falls silent for 3 s is stopped.
#include <string>

namespace quadsmc::app {

struct AgentArgs {
  std::string config;
  std::string host;
  std::string tag;  // empty: kMultiHostTag
};

/// Runs until SIGINT/SIGTERM (then stops every process it started): 0; 2 bad input; 3 DDS error.
int RunAgent(const AgentArgs& args);

}  // namespace quadsmc::app
