#include "quadsmc/dds/participant.hpp"

#include <dds/dds.h>

#include <stdexcept>
#include <string>

namespace quadsmc::dds {

std::string XmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

namespace {
/// Sizing/ReceiveBufferSize: each receive thread fills a buffer of this size message by message
/// before it takes a new one, so its resident memory rises until the buffer is full. With the
/// 1 MiB default, a thread that receives little (discovery) takes minutes to fill its buffer:
/// every process's RSS rose steadily through a 10-minute soak (bench/soak.sh). 256 KiB bounds
/// that; ReceiveBufferChunkSize keeps its default (128 KiB: room for any UDP datagram, e.g. Fast
/// DDS's 64 kB ones), and the buffer must be a little larger than one chunk.
constexpr const char* kSizingXml = "<Sizing><ReceiveBufferSize>256 KiB</ReceiveBufferSize></Sizing>";
}  // namespace

std::string LoopbackConfigXml(const std::string& tag, const LoopbackOptions& options) {
  // Element names as in docs/manual/options.md of Cyclone DDS 0.10.2. ParticipantIndex must be
  // explicit: without multicast, unicast discovery needs predictable ports (the 0.10.2 default
  // is "none"), and peers at 127.0.0.1 are probed on indices 0..MaxAutoParticipantIndex.
  std::string xml;
  xml += "<CycloneDDS xmlns=\"https://cdds.io/config\"><Domain id=\"any\">";
  xml += "<General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>";
  xml += "<AllowMulticast>false</AllowMulticast></General>";
  xml += "<Discovery><ParticipantIndex>auto</ParticipantIndex>";
  xml += "<MaxAutoParticipantIndex>" + std::to_string(options.max_auto_participant_index) +
         "</MaxAutoParticipantIndex>";
  xml += "<Peers><Peer Address=\"127.0.0.1\"/></Peers>";
  if (!tag.empty()) xml += "<Tag>" + XmlEscape(tag) + "</Tag>";
  xml += "<LeaseDuration>" + std::to_string(options.lease.count()) + " ms</LeaseDuration>";
  if (options.external_domain_id >= 0) {
    xml +=
        "<ExternalDomainId>" + std::to_string(options.external_domain_id) + "</ExternalDomainId>";
  }
  xml += "</Discovery>";
  xml += kSizingXml;
  xml += options.security_xml;
  xml += "<Tracing><Verbosity>" + XmlEscape(options.verbosity) +
         "</Verbosity><OutputFile>stderr</OutputFile></Tracing>";
  xml += "</Domain></CycloneDDS>";
  return xml;
}

std::string UnicastConfigXml(const UnicastOptions& o) {
  if (o.interface_name.empty() && o.interface_address.empty()) {
    throw std::invalid_argument("UnicastConfigXml: no interface name or address");
  }
  if (o.peers.empty() && !o.multicast_discovery) {
    throw std::invalid_argument("UnicastConfigXml: no peers");
  }
  std::string xml;
  xml += "<CycloneDDS xmlns=\"https://cdds.io/config\"><Domain id=\"any\">";
  xml += "<General><Interfaces><NetworkInterface ";
  xml += o.interface_name.empty() ? "address=\"" + XmlEscape(o.interface_address) + "\""
                                  : "name=\"" + XmlEscape(o.interface_name) + "\"";
  if (o.multicast_discovery) {
    // multicast="true": use it even where Cyclone would not by default (e.g. a Wi-Fi link).
    xml += " multicast=\"true\"/></Interfaces><AllowMulticast>spdp</AllowMulticast></General>";
  } else {
    xml += "/></Interfaces><AllowMulticast>false</AllowMulticast></General>";
  }
  xml += "<Discovery><ParticipantIndex>auto</ParticipantIndex>";
  xml += "<MaxAutoParticipantIndex>" + std::to_string(o.max_auto_participant_index) +
         "</MaxAutoParticipantIndex>";
  if (!o.multicast_discovery) {
    xml += "<Peers>";
    for (const std::string& p : o.peers) xml += "<Peer Address=\"" + XmlEscape(p) + "\"/>";
    xml += "</Peers>";
  }
  if (!o.tag.empty()) xml += "<Tag>" + XmlEscape(o.tag) + "</Tag>";
  xml += "<LeaseDuration>" + std::to_string(o.lease.count()) + " ms</LeaseDuration></Discovery>";
  xml += kSizingXml;
  xml += o.security_xml;
  if (o.fast_repair) {
    xml += "<Internal><NackDelay>1 ms</NackDelay><HeartbeatInterval min=\"1 ms\" "
           "minsched=\"1 ms\" max=\"100 ms\">2 ms</HeartbeatInterval></Internal>";
  }
  xml += "<Tracing><Verbosity>" + XmlEscape(o.verbosity) +
         "</Verbosity><OutputFile>stderr</OutputFile></Tracing>";
  xml += "</Domain></CycloneDDS>";
  return xml;
}

ParticipantPorts PortsOf(int domain, int index) {
  const int base = 7400 + 250 * domain;
  return {base + 10 + 2 * index, base + 11 + 2 * index};
}

Participant::Participant(std::uint32_t domain_id, const std::string& config_xml, const Qos& qos)
    : domain_id_(domain_id) {
  const std::string where = "domain " + std::to_string(domain_id);
  if (!config_xml.empty()) {
    const dds_entity_t domain = dds_create_domain(domain_id, config_xml.c_str());
    if (domain == DDS_RETCODE_PRECONDITION_NOT_MET) {
      throw Error("dds_create_domain", domain,
                  where +
                      " already exists in this process; further participants on it must "
                      "pass an empty config");
    }
    domain_ = Entity(Check(domain, "dds_create_domain", where + " (check the XML config)"));
  }
  participant_ = Entity(Check(dds_create_participant(domain_id, qos.get(), nullptr),
                              "dds_create_participant", where));
}

void Participant::Close() noexcept {
  participant_.Reset();
  domain_.Reset();
}

}  // namespace quadsmc::dds
