#include "quadsmc/dds/security.hpp"

#include "quadsmc/dds/participant.hpp"  // XmlEscape

#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

namespace quadsmc::dds {

namespace {

bool PlainName(const std::string& name) {
  if (name.empty()) return false;
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

}  // namespace

SecurityFiles SecurityFilesFor(const std::string& dir, const std::string& identity) {
  if (!PlainName(identity)) {
    throw std::invalid_argument("security identity '" + identity +
                                "': expected a plain name (letters, digits, '_', '-')");
  }
  if (dir.empty()) throw std::invalid_argument("security directory: empty path");
  std::error_code ec;
  std::filesystem::path base = std::filesystem::absolute(dir, ec);
  if (ec) base = dir;
  base = base.lexically_normal();
  const std::filesystem::path own = base / identity;
  SecurityFiles f;
  f.identity_ca = (base / "identity_ca.pem").string();
  f.permissions_ca = (base / "permissions_ca.pem").string();
  f.governance = (base / "governance.p7s").string();
  f.certificate = (own / "cert.pem").string();
  f.private_key = (own / "key.pem").string();
  f.permissions = (own / "permissions.p7s").string();
  return f;
}

std::string SecurityConfigXml(const std::string& dir, const std::string& identity) {
  const SecurityFiles f = SecurityFilesFor(dir, identity);
  std::vector<std::string> missing;
  for (const std::string* p : {&f.identity_ca, &f.permissions_ca, &f.governance, &f.certificate,
                               &f.private_key, &f.permissions}) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(*p, ec)) missing.push_back(*p);
  }
  if (!missing.empty()) {
    std::string text = "security: identity '" + identity + "' of " + dir + " is incomplete, missing:";
    for (const std::string& m : missing) text += " " + m;
    text += " (run `quadsmc security init " + dir + "`)";
    throw std::runtime_error(text);
  }
  // Element names of Cyclone DDS 0.10.2 (docs/manual/options.md, //CycloneDDS/Domain/Security);
  // the plugin libraries are found by name (Debian patched the path to libddsc0debian/).
  std::string xml;
  xml += "<Security><Authentication>";
  xml += "<Library initFunction=\"init_authentication\" finalizeFunction=\"finalize_authentication\""
         " path=\"dds_security_auth\"/>";
  xml += "<IdentityCA>file:" + XmlEscape(f.identity_ca) + "</IdentityCA>";
  xml += "<IdentityCertificate>file:" + XmlEscape(f.certificate) + "</IdentityCertificate>";
  xml += "<PrivateKey>file:" + XmlEscape(f.private_key) + "</PrivateKey>";
  xml += "</Authentication><Cryptographic>";
  xml += "<Library initFunction=\"init_crypto\" finalizeFunction=\"finalize_crypto\""
         " path=\"dds_security_crypto\"/>";
  xml += "</Cryptographic><AccessControl>";
  xml += "<Library initFunction=\"init_access_control\" finalizeFunction=\"finalize_access_control\""
         " path=\"dds_security_ac\"/>";
  xml += "<PermissionsCA>file:" + XmlEscape(f.permissions_ca) + "</PermissionsCA>";
  xml += "<Governance>file:" + XmlEscape(f.governance) + "</Governance>";
  xml += "<Permissions>file:" + XmlEscape(f.permissions) + "</Permissions>";
  xml += "</AccessControl></Security>";
  return xml;
}

}  // namespace quadsmc::dds
