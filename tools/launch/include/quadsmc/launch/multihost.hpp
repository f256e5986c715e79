#pragma once
/// Multi-host runs (docs/multihost.md): the Cyclone configuration generated for each host of the
/// `hosts:` list, and `quadsmc launch` across hosts through one `quadsmc agent` per host.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "quadsmc/launch/launch.hpp"
#include "quadsmc/config/scenario.hpp"
#include "quadsmc/msg/codec.hpp"

namespace quadsmc::launch {

/// The discovery tag of a multi-host run when --tag is not given (agents and launcher must agree).
inline constexpr const char* kMultiHostTag = "quadsmc";

/// The processes `placement` puts on `host` (controllers count once per variant).
[[nodiscard]] int ProcessesOn(const config::Scenario& sc, const std::string& host);
/// Discovery/MaxAutoParticipantIndex of every host's config: the busiest host's processes
/// + its agent + a launcher + 6 tools (list/status/swap/...) + 2 spare, minus one (0-based).
[[nodiscard]] int MaxParticipantIndexOf(const config::Scenario& sc);
/// The Cyclone XML of `host` (a hosts[].name): its interface, unicast peers = every host's
/// address (or multicast participant discovery with dds.discovery: multicast), ParticipantIndex
/// auto, tag, 1.5 s participant lease, fast repair of lost packets; with security.dir the
/// <Security> element of `identity` (a dds::kSecurityIdentities name: the role of the process,
/// `tool` for the launcher, the agents and the health tools). Throws ConfigError for an unknown
/// host or identity, std::runtime_error for an incomplete security directory.
[[nodiscard]] std::string HostDdsConfigXml(const config::Scenario& sc, const std::string& host,
                                           const std::string& tag,
                                           const std::string& identity = "tool",
                                           const std::string& verbosity = "warning");
/// The inbound UDP ports every host of the run must accept from the others (participant
/// indices 0..MaxParticipantIndexOf on sc.dds.domain; from 7400 + 250 * domain with
/// dds.discovery: multicast). The one source of the range that --print-dds-config, --firewall
/// and the launcher's hints print.
struct FirewallPorts {
  int first;
  int last;
};
[[nodiscard]] FirewallPorts FirewallPortsOf(const config::Scenario& sc);
/// `--print-dds-config HOST --firewall nft`: a shell script of nft commands for `host` that work
/// on a bare Debian 12 (they create table inet quadsmc and its input chain when missing, then
/// accept FirewallPortsOf from every host's address). `config` is the path as the user gave it.
[[nodiscard]] std::string NftFirewallScript(const config::Scenario& sc, const std::string& config,
                                            const std::string& host);
/// `launch CONFIG --print-dds-config HOST[:IDENTITY]`: the XML above, readable, with the UDP
/// ports to open (IDENTITY only matters with security.dir; default `tool`).
int PrintDdsConfig(const LaunchArgs& args);
/// The hosts[].name whose address is configured on a local interface ("" if none).
[[nodiscard]] std::string LocalHostName(const config::Scenario& sc);
/// Why the host named `host` cannot be this machine: its `interface` (when named) does not
/// exist here, or its address is not on any local interface; each message also says which
/// configured hosts' addresses this machine has. "" when it can be this machine.
[[nodiscard]] std::string HostNotHereReason(const config::Scenario& sc, const std::string& host);

/// How a tool (status, top, doctor, list, echo, hz, swap) joins a multi-host run from the run's
/// own config file, as `--print-dds-config HOST` would print it: no hand-made CYCLONEDDS_URI.
struct MultiHostJoin {
  std::string xml;       // the Cyclone config of `host`, identity `tool` (quiet tracing)
  std::int32_t domain{0};
  std::string host;
  std::string tag;
  std::string option;    // the options that find this run, for hints: "--config F --host H"
};
/// nullopt when `sc` has hosts: [] (a local run: --tag or CYCLONEDDS_URI as before). `host` ""
/// = the host whose address is on this machine. Throws ConfigError (exit 2) naming the option
/// when the host is unknown or not this machine.
[[nodiscard]] std::optional<MultiHostJoin> JoinOfConfig(const config::Scenario& sc, const std::string& config,
                                                        const std::string& host,
                                                        const std::string& tag);

/// `launch` with a non-empty `hosts:` list: waits for every placed host's agent, starts every
/// process on its host, streams progress, stops everything on Ctrl-C or failure. Exit codes as
/// Launch (a role that dies, or a host that is lost, is named with its host).
int LaunchAcrossHosts(const config::Scenario& sc, const LaunchArgs& args);

/// The options of the health tools and of swap that find a run: "--tag T" for a local launch,
/// "--config FILE" (+ " --tag T" when not the default) for a multi-host one.
[[nodiscard]] std::string WatchOptions(const config::Scenario& sc, const std::string& config,
                                       const std::string& tag);

/// The launchers' progress line on stderr: the plant's step and rate, or how long discovery has
/// taken while the plant is not running yet (`plant` may be null).
void PrintProgress(const quadsmc_msg_Status* plant, Tick last, double wall_s);

}  // namespace quadsmc::launch
