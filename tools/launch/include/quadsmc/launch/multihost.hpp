#pragma once
/// Multi-host runs (docs/multihost.md): the Cyclone configuration generated for each host of the
/// `hosts:` list, and `quadsmc launch` across hosts through one `quadsmc agent` per host.
#include <string>
#include <vector>

#include "quadsmc/launch/launch.hpp"
#include "quadsmc/config/scenario.hpp"
#include "quadsmc/dds/codec.hpp"

namespace quadsmc::app {

/// The discovery tag of a multi-host run when --tag is not given (agents and launcher must agree).
inline constexpr const char* kMultiHostTag = "quadsmc";

/// The processes `placement` puts on `host` (controllers count once per variant).
[[nodiscard]] int ProcessesOn(const Scenario& sc, const std::string& host);
/// Discovery/MaxAutoParticipantIndex of every host's config: the busiest host's processes
/// + its agent + a launcher + 6 tools (list/status/swap/...) + 2 spare, minus one (0-based).
[[nodiscard]] int MaxParticipantIndexOf(const Scenario& sc);
/// The Cyclone XML of `host` (a hosts[].name): its interface, unicast peers = every host's
/// address (or multicast participant discovery with dds.discovery: multicast), ParticipantIndex
/// auto, tag, 1.5 s participant lease, fast repair of lost packets; with security.dir the
/// <Security> element of `identity` (a dds::kSecurityIdentities name: the role of the process,
/// `tool` for the launcher, the agents and the health tools). Throws ConfigError for an unknown
/// host or identity, std::runtime_error for an incomplete security directory.
[[nodiscard]] std::string HostDdsConfigXml(const Scenario& sc, const std::string& host,
                                           const std::string& tag,
                                           const std::string& identity = "tool");
/// `launch CONFIG --print-dds-config HOST[:IDENTITY]`: the XML above, readable, with the UDP
/// ports to open (IDENTITY only matters with security.dir; default `tool`).
int PrintDdsConfig(const LaunchArgs& args);
/// The hosts[].name whose address is configured on a local interface ("" if none).
[[nodiscard]] std::string LocalHostName(const Scenario& sc);

/// `launch` with a non-empty `hosts:` list: waits for every placed host's agent, starts every
/// process on its host, streams progress, stops everything on Ctrl-C or failure. Exit codes as
/// Launch (a role that dies, or a host that is lost, is named with its host).
int LaunchAcrossHosts(const Scenario& sc, const LaunchArgs& args);

/// The launchers' progress line on stderr: the plant's step and rate, or how long discovery has
/// taken while the plant is not running yet (`plant` may be null).
void PrintProgress(const quadsmc_msg_Status* plant, Tick last, double wall_s);

}  // namespace quadsmc::app
