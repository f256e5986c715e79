#pragma once
/// DDS Security (OMG DDS-Security 1.1 builtin plugins, as shipped by Debian's libddsc0debian)
/// for a directory written by `quadsmc security init DIR`:
///
///   DIR/identity_ca.pem            Identity CA certificate (trust anchor for authentication)
///   DIR/permissions_ca.pem         Permissions CA certificate (signs governance + permissions)
///   DIR/governance.p7s             the domain governance, S/MIME signed (governance.xml: source)
///   DIR/<identity>/cert.pem        the identity's certificate, signed by the Identity CA
///   DIR/<identity>/key.pem         its private key (mode 0600)
///   DIR/<identity>/permissions.p7s its grant, S/MIME signed (permissions.xml: source)
///   DIR/ca/                        the two CA private keys (mode 0700; keep offline in production)
///
/// Identities: one per role (plant, guidance, disturbance, controller, monitor) plus `tool` for
/// the CLI tools. This header includes no Cyclone header.
#include <array>
#include <string>

namespace quadsmc::dds {

/// The identities `quadsmc security init` creates, in this order.
inline constexpr std::array<const char*, 6> kSecurityIdentities = {
    "plant", "guidance", "disturbance", "controller", "monitor", "tool"};

/// Absolute paths of the files one identity of DIR uses (not checked for existence).
struct SecurityFiles {
  std::string identity_ca;     // DIR/identity_ca.pem
  std::string permissions_ca;  // DIR/permissions_ca.pem
  std::string governance;      // DIR/governance.p7s
  std::string certificate;     // DIR/<identity>/cert.pem
  std::string private_key;     // DIR/<identity>/key.pem
  std::string permissions;     // DIR/<identity>/permissions.p7s
};

/// The layout above for `identity` in `dir` (made absolute against the working directory).
/// Throws std::invalid_argument when `identity` is not a plain name ([A-Za-z0-9_-]+).
[[nodiscard]] SecurityFiles SecurityFilesFor(const std::string& dir, const std::string& identity);

/// The Cyclone DDS 0.10 `<Security>` element (child of `<Domain>`) that makes every participant
/// of the domain authenticate as `identity` of `dir`, with the builtin authentication, access
/// control and cryptographic plugins (loaded by name: dds_security_auth, dds_security_ac,
/// dds_security_crypto). Use it as LoopbackOptions::security_xml, or put it inside <Domain> of any
/// Cyclone configuration. Every file is checked first: throws std::runtime_error naming the
/// missing ones ("... run `quadsmc security init DIR`"), std::invalid_argument for a bad name.
[[nodiscard]] std::string SecurityConfigXml(const std::string& dir, const std::string& identity);

}  // namespace quadsmc::dds
