#pragma once
/// A DomainParticipant, optionally on a domain of its own configured from XML.
///
/// With a config, Participant first calls dds_create_domain(domain_id, xml), so a launch (or a
/// test) is isolated by its own <Discovery><Tag> and loopback-only interface without touching
/// CYCLONEDDS_URI; the participant then lives in that domain and both are deleted together.
/// Cyclone allows one domain object per id per process: a second Participant on the same id in
/// the same process must pass an empty config and joins the existing domain (it then must not
/// outlive the first). Without a config, the domain comes from CYCLONEDDS_URI / defaults.
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "quadsmc/dds/entity.hpp"
#include "quadsmc/dds/qos.hpp"
#include "quadsmc/liveness.hpp"

namespace quadsmc::dds {

/// `text` with & < > " ' as XML entities: safe inside element text and attribute values of the
/// Cyclone XML config (the one escaper of the generated configs, security included).
[[nodiscard]] std::string XmlEscape(const std::string& text);

/// Knobs of LoopbackConfigXml beyond the discovery tag.
struct LoopbackOptions {
  /// Discovery/LeaseDuration: how long peers wait before declaring this process dead.
  std::chrono::milliseconds lease{liveness::kLoopbackLease};
  /// Discovery/MaxAutoParticipantIndex: unicast discovery probes indices 0..this per host.
  int max_auto_participant_index{30};
  /// Discovery/ExternalDomainId when >= 0: two domains with different ids in one process then
  /// talk over the loopback network as if they were two processes (tests, benchmarks).
  std::int32_t external_domain_id{-1};
  /// Tracing/Verbosity (none, severe, warning, info, config, fine, finer, finest), to stderr.
  std::string verbosity{"warning"};
  /// Inserted verbatim inside <Domain>: e.g. SecurityConfigXml(dir, identity) (dds/security.hpp)
  /// for a DDS-Security domain. Empty: no security.
  std::string security_xml;
};

/// Cyclone DDS 0.10 XML for an isolated, loopback-only domain: interface lo, no multicast,
/// ParticipantIndex auto (MaxAutoParticipantIndex 30), unicast peer 127.0.0.1, Discovery Tag
/// `tag` (only participants with the same tag discover each other; "" = no tag, as every other
/// DDS implementation: then the domain id alone isolates), participant lease 2 s and warnings to
/// stderr. `tag` is XML-escaped.
[[nodiscard]] std::string LoopbackConfigXml(const std::string& tag,
                                            const LoopbackOptions& options = {});

/// Knobs of UnicastConfigXml: one host of a multi-host run (docs/multihost.md).
struct UnicastOptions {
  /// Discovery/Tag: only participants with the same tag discover each other ("" = no tag).
  std::string tag;
  /// The interface DDS uses: by name when set, else by `interface_address` (one of the two).
  std::string interface_name;
  std::string interface_address;
  /// Discovery/Peers: every host's address, this host's included (processes on one host
  /// discover each other through it too). Probed on participant indices 0..max below.
  std::vector<std::string> peers;
  /// Discovery/MaxAutoParticipantIndex: at least the participants of the busiest host - 1.
  int max_auto_participant_index{20};
  /// Discovery/LeaseDuration: a silent (killed, cut off) process is dropped after this.
  std::chrono::milliseconds lease{liveness::kMultiHostLease};
  /// Internal/NackDelay 2 ms and a 10 ms HeartbeatInterval (min 1 ms): lost packets are
  /// repaired in milliseconds instead of the defaults' 100 ms (the lockstep streams are
  /// reliable KEEP_ALL, so every loss stalls a step until its repair).
  bool fast_repair{true};
  std::string verbosity{"warning"};
  /// Participant discovery (SPDP) by multicast instead of the unicast peer list: AllowMulticast
  /// `spdp` (data stays unicast) on a multicast-capable interface, no Peers. Needs a network
  /// that carries multicast between the hosts (UDP 7400 + 250 * domain to 239.255.0.1).
  bool multicast_discovery{false};
  /// Inserted verbatim inside <Domain>: SecurityConfigXml(dir, identity) (dds/security.hpp) for
  /// a DDS-Security domain. Empty: no security.
  std::string security_xml;
};

/// Cyclone DDS 0.10 XML for one host of a multi-host domain: the given interface, no
/// multicast (or multicast participant discovery only), ParticipantIndex auto, unicast peers,
/// Discovery Tag, lease and repair timing and security as in `options`. Throws
/// std::invalid_argument without an interface, or without peers for unicast discovery.
[[nodiscard]] std::string UnicastConfigXml(const UnicastOptions& options);

/// UDP ports of participant index `index` on `domain` (the 0.10 defaults PB 7400, DG 250,
/// PG 2, d1 10, d3 11): unicast discovery and unicast data.
struct ParticipantPorts {
  int discovery;
  int data;
};
[[nodiscard]] ParticipantPorts PortsOf(int domain, int index);

class Participant {
 public:
  /// `config_xml` empty: join domain `domain_id` as configured by the environment.
  /// Throws Error (dds_create_domain / dds_create_participant).
  explicit Participant(std::uint32_t domain_id, const std::string& config_xml = {},
                       const Qos& qos = Qos());

  [[nodiscard]] Handle handle() const noexcept { return participant_.handle(); }
  /// The domain entity this Participant created, 0 when it joined an existing domain.
  [[nodiscard]] Handle domain_handle() const noexcept { return domain_.handle(); }
  [[nodiscard]] std::uint32_t domain_id() const noexcept { return domain_id_; }

  /// Deletes the participant (and its own domain, with every child) now; handle() becomes 0.
  void Close() noexcept;

 private:
  std::uint32_t domain_id_;
  Entity domain_;       // parent: declared first, destroyed last
  Entity participant_;  // child of domain_
};

}  // namespace quadsmc::dds
