#pragma once
/// `quadsmc agent --host NAME CONFIG [--tag T]`: the per-machine daemon of multi-host runs
/// (docs/multihost.md). It joins the domain with the host's generated Cyclone configuration and,
/// on AgentRequest samples from a launcher, starts and stops this host's quadsmc processes
/// (the local launcher's argv plus --dds-config FILE) and reports them (AgentReport: pid, exit
/// status) together with a 4 Hz heartbeat. A run whose launcher falls silent for 3 s is stopped.
#include <string>

namespace quadsmc::launch {

struct AgentArgs {
  std::string config;
  std::string host;
  std::string tag;  // empty: kMultiHostTag
};

/// The token an agent puts in its heartbeat's detail: when it started (ns since the epoch) and
/// its pid, so that two agents of one host tell which came first.
[[nodiscard]] std::string AgentToken(long long started_ns, int pid);
/// Whether the agent (`started_ns`, `pid`) must give way to another agent of its host whose
/// heartbeat carried `theirs`: always while it still listens before its
/// first heartbeat (`probing`: the other was there first), else when the other started earlier
/// (same time: the lower pid wins). A heartbeat without a token is an older agent's: it wins.
[[nodiscard]] bool AgentGivesWay(long long started_ns, int pid, const std::string& theirs,
                                 bool probing);

/// Runs until SIGINT/SIGTERM (then stops every process it started): 0; 2 bad input; 3 DDS error.
int RunAgent(const AgentArgs& args);

}  // namespace quadsmc::launch
