#pragma once
/// `quadsmc security init DIR`: a complete DDS-Security setup for the quadsmc roles, made with
/// the openssl command line tool (Debian package openssl). Layout of DIR: quadsmc/dds/security.hpp.
///
/// What it creates (EC P-256 keys, SHA-256 signatures, valid from now for `years` years):
///   * an Identity CA and a Permissions CA (self-signed);
///   * one identity per role plus `tool` (subject "CN=<identity>,O=quadsmc"), signed by the
///     Identity CA;
///   * governance.xml, strict: no unauthenticated participants, join access control, encrypted
///     discovery, liveliness, submessages and payloads, read and write access control on every
///     topic (domains 0..230);
///   * permissions.xml per identity, least privilege (SecurityGrants()), default DENY;
///   * every XML document S/MIME-signed by the Permissions CA (.p7s) and checked with
///     `openssl smime -verify` / `openssl verify` before DIR appears.
/// DIR is built in a staging directory next to it and renamed into place at the end, so a failed
/// init leaves nothing behind.
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace quadsmc::security {

/// Who may publish / subscribe what: DDS topic names ("quadsmc_Command", ...).
struct SecurityGrant {
  std::string identity;
  std::vector<std::string> publish;
  std::vector<std::string> subscribe;
};

/// The least-privilege policy, one grant per identity (docs/distributed.md): only the controller
/// publishes Command, only the plant PlantState (and SwapResult, reading SwapRequest); guidance
/// Reference, disturbance Disturbance, the controller Telemetry; every identity publishes and
/// subscribes Status; `tool` (echo, hz, swap, ...) reads every topic and publishes only
/// SwapRequest and Status.
[[nodiscard]] const std::vector<SecurityGrant>& SecurityGrants();

struct SecurityInitOptions {
  std::string dir;
  /// Replace DIR when it already holds a quadsmc security directory.
  bool force{false};
  /// Validity of every certificate and grant, from now.
  int years{10};
  /// The openssl executable (looked up on PATH when it has no '/').
  std::string openssl{"openssl"};
};

/// A failed init. exit_code(): 2 bad input (arguments, DIR not empty), 3 runtime failure
/// (openssl missing or failing, DIR not writable).
class SecurityError : public std::runtime_error {
 public:
  SecurityError(int exit_code, const std::string& what)
      : std::runtime_error(what), exit_code_(exit_code) {}
  [[nodiscard]] int exit_code() const noexcept { return exit_code_; }

 private:
  int exit_code_;
};

/// Creates DIR as described above; progress lines ("security: ...") go to *progress when not
/// null. Throws SecurityError.
void InitSecurity(const SecurityInitOptions& options, std::ostream* progress);

}  // namespace quadsmc::security
