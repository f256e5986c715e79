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

#include "quadsmc/dds/entity.hpp"
#include "quadsmc/dds/qos.hpp"

namespace quadsmc::dds {

/// Knobs of LoopbackConfigXml beyond the discovery tag.
struct LoopbackOptions {
  /// Discovery/LeaseDuration: how long peers wait before declaring this process dead.
  std::chrono::milliseconds lease{2000};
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
/// `tag` (only participants with the same tag discover each other), participant lease 2 s and
/// warnings to stderr. `tag` is XML-escaped.
[[nodiscard]] std::string LoopbackConfigXml(const std::string& tag,
                                            const LoopbackOptions& options = {});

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
