#pragma once
/// Multi-host runs (docs/multihost.md): the Cyclone configuration generated for each host of the
/// `hosts:` list, and `quadsmc launch` across hosts through one `quadsmc agent` per host.
#include <sys/types.h>

#include <string>
#include <vector>

#include "quadsmc/app/launch.hpp"
#include "quadsmc/app/scenario.hpp"

namespace quadsmc::app {

/// The discovery tag of a multi-host run when --tag is not given (agents and launcher must agree).
inline constexpr const char* kMultiHostTag = "quadsmc";

/// The processes `placement` puts on `host` (controllers count once per variant).
[[nodiscard]] int ProcessesOn(const Scenario& sc, const std::string& host);
/// Discovery/MaxAutoParticipantIndex of every host's config: the busiest host's processes
/// + its agent + a launcher + 6 tools (list/status/swap/...) + 2 spare, minus one (0-based).
[[nodiscard]] int MaxParticipantIndexOf(const Scenario& sc);
/// The Cyclone XML of `host` (a hosts[].name): its interface, unicast peers = every host's
/// address, ParticipantIndex auto, tag, 1.5 s participant lease, fast repair of lost packets.
/// Throws ConfigError for an unknown host.
[[nodiscard]] std::string HostDdsConfigXml(const Scenario& sc, const std::string& host,
                                           const std::string& tag);
/// `launch CONFIG --print-dds-config HOST`: the XML above, readable, with the UDP ports to open.
int PrintDdsConfig(const LaunchArgs& args);
/// The hosts[].name whose address is configured on a local interface ("" if none).
[[nodiscard]] std::string LocalHostName(const Scenario& sc);

/// `launch` with a non-empty `hosts:` list: waits for every placed host's agent, starts every
/// process on its host, streams progress, stops everything on Ctrl-C or failure. Exit codes as
/// Launch (a role that dies, or a host that is lost, is named with its host).
int LaunchAcrossHosts(const Scenario& sc, const LaunchArgs& args);

/// fork + execv with PR_SET_PDEATHSIG(SIGKILL): the child never outlives its parent.
pid_t SpawnChild(const std::string& exe, const std::vector<std::string>& argv);
/// "exited with code N" / "was killed by signal N (Name)".
[[nodiscard]] std::string DescribeWaitStatus(int status);
/// The directory of /proc/self/exe.
[[nodiscard]] std::string ExecutableDir();

}  // namespace quadsmc::app
