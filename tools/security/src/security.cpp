// `quadsmc security init DIR` (see quadsmc/security/security.hpp): PKI, governance and permissions
// for DDS Security, made by running the openssl command line tool (no shell involved).
#include "quadsmc/security/security.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "quadsmc/dds/security.hpp"

extern char** environ;

namespace quadsmc::security {

namespace fs = std::filesystem;

namespace {

constexpr const char* kMarker = "quadsmc-security.txt";
constexpr int kBadInput = 2;
constexpr int kRuntime = 3;

// The DDS topic names (quadsmc::dds::TopicTraits<...>::kName).
constexpr const char* kPlantState = "quadsmc_PlantState";
constexpr const char* kReference = "quadsmc_Reference";
constexpr const char* kDisturbance = "quadsmc_Disturbance";
constexpr const char* kCommand = "quadsmc_Command";
constexpr const char* kTelemetry = "quadsmc_Telemetry";
constexpr const char* kStatus = "quadsmc_Status";
constexpr const char* kSwapRequest = "quadsmc_SwapRequest";
constexpr const char* kSwapResult = "quadsmc_SwapResult";
constexpr const char* kParamRequest = "quadsmc_ParamRequest";
constexpr const char* kParamChange = "quadsmc_ParamChange";
constexpr const char* kParamResult = "quadsmc_ParamResult";
constexpr const char* kAgentRequest = "quadsmc_AgentRequest";
constexpr const char* kAgentReport = "quadsmc_AgentReport";
constexpr const char* kControlRequest = "quadsmc_ControlRequest";
constexpr const char* kControlResult = "quadsmc_ControlResult";

// ------------------------------------------------------------------------------ running openssl

struct RunResult {
  int status{-1};      // exit status, or -1 when killed by a signal
  std::string output;  // stdout + stderr
};

/// Runs `argv` (argv[0] looked up on PATH), stdin from /dev/null, capturing stdout + stderr.
/// Returns false (errno_out set) when the program cannot be started at all.
bool Run(const std::vector<std::string>& argv, RunResult* result, int* errno_out) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) {
    *errno_out = errno;
    return false;
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, fds[1], 1);
  posix_spawn_file_actions_adddup2(&actions, fds[1], 2);
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(fds[1]);
  if (rc != 0) {
    close(fds[0]);
    *errno_out = rc;
    return false;
  }
  char buf[4096];
  for (;;) {
    const ssize_t n = read(fds[0], buf, sizeof buf);
    if (n > 0) {
      result->output.append(buf, static_cast<std::size_t>(n));
    } else if (n == 0 || errno != EINTR) {
      break;
    }
  }
  close(fds[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  result->status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return true;
}

std::string LastLines(const std::string& text, std::size_t max_lines) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) {
    if (!l.empty()) lines.push_back(l);
  }
  std::string out;
  const std::size_t from = lines.size() > max_lines ? lines.size() - max_lines : 0;
  for (std::size_t i = from; i < lines.size(); ++i) out += "\n    " + lines[i];
  return out;
}

class OpenSsl {
 public:
  explicit OpenSsl(std::string program) : program_(std::move(program)) {}

  /// `openssl version`; throws SecurityError(3) naming the problem when openssl cannot run.
  std::string Version() {
    std::string v = Trim(Call({"version"}, "openssl version"));
    const std::size_t paren = v.find(" (");
    if (paren != std::string::npos) v.resize(paren);
    return v;
  }

  /// Runs `openssl ARGS...`; returns its output; throws SecurityError(3) on failure.
  std::string Call(std::vector<std::string> args, const std::string& what) {
    args.insert(args.begin(), program_);
    RunResult r;
    int err = 0;
    if (!Run(args, &r, &err)) {
      if (err == ENOENT) {
        throw SecurityError(kRuntime, "openssl not found (" + program_ +
                                          "): install the Debian package openssl "
                                          "(apt-get install openssl) or pass --openssl PATH");
      }
      throw SecurityError(kRuntime, "cannot run " + program_ + ": " + std::strerror(err));
    }
    if (r.status != 0) {
      throw SecurityError(kRuntime, what + " failed (" + program_ + " exit " +
                                        std::to_string(r.status) + "):" + LastLines(r.output, 6));
    }
    return r.output;
  }

  static std::string Trim(std::string s) {
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
    return s;
  }

 private:
  std::string program_;
};

// ----------------------------------------------------------------------------------- documents

std::string Xml(const std::string& text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

/// ISO 8601 UTC without zone ("2025-12-14T11:03:00"), the form DDS-Security permissions use.
std::string IsoUtc(std::time_t t) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

/// `years` calendar years after `now` (29 February -> 1 March), as a time_t.
std::time_t AddYears(std::time_t now, int years) {
  std::tm tm{};
  gmtime_r(&now, &tm);
  tm.tm_year += years;
  return timegm(&tm);
}

std::string Governance() {
  return R"(<?xml version="1.0" encoding="UTF-8"?>
<!-- quadsmc DDS-Security governance (written by `quadsmc security init`): strict. Only
     authenticated participants with valid permissions join; discovery, liveliness, submessages
     and payloads are encrypted; every topic is under read and write access control. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>230</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
)";
}

std::string TopicList(const std::vector<std::string>& topics) {
  std::string out = "<topics>";
  for (const std::string& t : topics) out += "<topic>" + Xml(t) + "</topic>";
  return out + "</topics>";
}

std::string Permissions(const SecurityGrant& g, const std::string& subject,
                        const std::string& not_before, const std::string& not_after) {
  // <partitions><partition>*</partition></partitions>: without it a grant covers only the
  // default (empty) partition, and a process using partitions is then denied.
  const std::string partitions = "<partitions><partition>*</partition></partitions>";
  std::string x = R"(<?xml version="1.0" encoding="UTF-8"?>
<!-- quadsmc DDS-Security permissions of ')" + Xml(g.identity) +
                  R"(' (written by `quadsmc security init`): least privilege, default DENY. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name=")" + Xml(g.identity) + R"(_grant">
      <subject_name>)" + Xml(subject) + R"(</subject_name>
      <validity><not_before>)" + not_before + "</not_before><not_after>" + not_after +
                  R"(</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>230</max></id_range></domains>
)";
  if (!g.publish.empty()) {
    x += "        <publish>" + TopicList(g.publish) + partitions + "</publish>\n";
  }
  if (!g.subscribe.empty()) {
    x += "        <subscribe>" + TopicList(g.subscribe) + partitions + "</subscribe>\n";
  }
  x += R"(      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
)";
  return x;
}

// The openssl config: no dependency on the system openssl.cnf for extensions. The CAs need
// digitalSignature too: the Permissions CA signs the S/MIME documents itself (S/MIME purpose).
constexpr const char* kOpenSslConfig = R"([ req ]
distinguished_name = dn
prompt = no
[ dn ]
[ v3_ca ]
basicConstraints = critical, CA:TRUE
keyUsage = critical, digitalSignature, keyCertSign, cRLSign
subjectKeyIdentifier = hash
[ v3_identity ]
basicConstraints = critical, CA:FALSE
keyUsage = critical, digitalSignature, keyAgreement
subjectKeyIdentifier = hash
authorityKeyIdentifier = keyid
)";

// ---------------------------------------------------------------------------------- filesystem

void WriteText(const fs::path& path, const std::string& text, fs::perms mode) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw SecurityError(kRuntime, "cannot write " + path.string());
  std::error_code ec;
  fs::permissions(path, mode, ec);
}

void MakeDir(const fs::path& path, fs::perms mode) {
  std::error_code ec;
  fs::create_directory(path, ec);
  if (ec) throw SecurityError(kRuntime, "cannot create " + path.string() + ": " + ec.message());
  fs::permissions(path, mode, ec);
}

void Chmod(const fs::path& path, fs::perms mode) {
  std::error_code ec;
  fs::permissions(path, mode, ec);
  if (ec) throw SecurityError(kRuntime, "cannot chmod " + path.string() + ": " + ec.message());
}

constexpr fs::perms kPrivateFile = fs::perms::owner_read | fs::perms::owner_write;
constexpr fs::perms kPrivateDir = fs::perms::owner_all;
constexpr fs::perms kPublicFile =
    fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read | fs::perms::others_read;
constexpr fs::perms kPublicDir = fs::perms::owner_all | fs::perms::group_read |
                                 fs::perms::group_exec | fs::perms::others_read |
                                 fs::perms::others_exec;

/// Removes a staging directory on scope exit unless released.
class Staging {
 public:
  explicit Staging(fs::path path) : path_(std::move(path)) {}
  ~Staging() {
    if (!path_.empty()) {
      std::error_code ec;
      fs::remove_all(path_, ec);
    }
  }
  Staging(const Staging&) = delete;
  Staging& operator=(const Staging&) = delete;
  [[nodiscard]] const fs::path& path() const { return path_; }
  void Release() { path_.clear(); }

 private:
  fs::path path_;
};

std::string RandomSerial() {
  std::random_device rd;
  std::uint64_t v = (static_cast<std::uint64_t>(rd()) << 32) ^ rd();
  v &= 0x7fffffffffffffffULL;  // positive
  if (v == 0) v = 1;
  char buf[24];
  std::snprintf(buf, sizeof buf, "0x%016llx", static_cast<unsigned long long>(v));
  return buf;
}

}  // namespace

const std::vector<SecurityGrant>& SecurityGrants() {
  static const std::vector<SecurityGrant> grants = {
      {"plant", {kPlantState, kSwapResult, kParamChange, kParamResult, kStatus},
       {kCommand, kDisturbance, kSwapRequest, kParamRequest, kStatus}},
      // Guidance and disturbance follow the live changes of their blocks (ParamChange).
      {"guidance", {kReference, kStatus}, {kParamChange, kStatus}},
      {"disturbance", {kDisturbance, kStatus}, {kParamChange, kStatus}},
      {"controller", {kCommand, kTelemetry, kStatus}, {kPlantState, kReference, kParamChange, kStatus}},
      {"monitor", {kStatus}, {kPlantState, kTelemetry, kDisturbance, kParamChange, kStatus}},
      // Also the multi-host launcher and `quadsmc agent` (docs/multihost.md): the launcher asks
      // the agents to start and stop processes (AgentRequest), they answer (AgentReport); the
      // tools ask the launcher to start and stop variants (ControlRequest, ControlResult).
      {"tool",
       {kSwapRequest, kParamRequest, kStatus, kAgentRequest, kAgentReport, kControlRequest, kControlResult},
       {kPlantState, kReference, kDisturbance, kCommand, kTelemetry, kSwapResult, kParamChange,
        kParamResult, kStatus, kAgentRequest, kAgentReport, kControlRequest, kControlResult}},
  };
  return grants;
}

void InitSecurity(const SecurityInitOptions& options, std::ostream* progress) {
  auto say = [&](const std::string& line) {
    if (progress != nullptr) *progress << "security: " << line << std::endl;
  };
  if (options.dir.empty()) throw SecurityError(kBadInput, "DIR is empty");
  if (options.years < 1 || options.years > 100) {
    throw SecurityError(kBadInput, "--years must be in 1..100 (got " +
                                       std::to_string(options.years) + ")");
  }
  std::error_code ec;
  fs::path dir = fs::absolute(options.dir, ec);
  if (ec) throw SecurityError(kRuntime, "cannot resolve " + options.dir + ": " + ec.message());
  dir = dir.lexically_normal();
  if (dir.filename().empty()) dir = dir.parent_path();  // "x/" -> "x"

  // DIR: absent, an empty directory, or (with --force) a previous quadsmc security directory.
  bool replace = false;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) {
      throw SecurityError(kBadInput, dir.string() + " exists and is not a directory");
    }
    if (!fs::is_empty(dir, ec)) {
      if (!fs::exists(dir / kMarker, ec)) {
        throw SecurityError(kBadInput, dir.string() +
                                           " is not empty and is not a quadsmc security "
                                           "directory: refusing to touch it");
      }
      if (!options.force) {
        throw SecurityError(kBadInput, dir.string() +
                                           " already holds a quadsmc security directory "
                                           "(--force replaces it)");
      }
    }
    replace = true;
  }
  const fs::path parent = dir.parent_path();
  if (!fs::is_directory(parent, ec)) {
    throw SecurityError(kRuntime, "parent directory " + parent.string() + " does not exist");
  }
  if (access(parent.c_str(), W_OK | X_OK) != 0) {
    throw SecurityError(kRuntime, "cannot write in " + parent.string() + ": " +
                                      std::strerror(errno));
  }

  OpenSsl ssl(options.openssl);
  const std::string version = ssl.Version();

  std::string templ = (parent / ("." + dir.filename().string() + ".staging-XXXXXX")).string();
  std::vector<char> tbuf(templ.begin(), templ.end());
  tbuf.push_back('\0');
  if (mkdtemp(tbuf.data()) == nullptr) {
    throw SecurityError(kRuntime, "cannot create a staging directory in " + parent.string() + ": " +
                                      std::strerror(errno));
  }
  Staging staging{fs::path(tbuf.data())};
  const fs::path s = staging.path();
  Chmod(s, kPublicDir);

  const std::time_t now = std::time(nullptr);
  const std::time_t until = AddYears(now, options.years);
  const long days = static_cast<long>((until - now + 86399) / 86400);
  const std::string not_before = IsoUtc(now);
  const std::string not_after = IsoUtc(until);
  const std::string days_text = std::to_string(days);
  const std::size_t steps = 4 + dds::kSecurityIdentities.size();
  std::size_t step = 0;
  auto stepline = [&](const std::string& what) {
    say("[" + std::to_string(++step) + "/" + std::to_string(steps) + "] " + what);
  };
  say("creating " + dir.string() + " with " + version + ", valid " + not_before + "Z .. " +
      not_after + "Z (" + days_text + " days)");

  const fs::path cnf = s / ".openssl.cnf";
  WriteText(cnf, kOpenSslConfig, kPrivateFile);
  MakeDir(s / "ca", kPrivateDir);

  auto make_key = [&](const fs::path& key) {
    ssl.Call({"genpkey", "-algorithm", "EC", "-pkeyopt", "ec_paramgen_curve:P-256", "-out",
              key.string()},
             "key generation for " + key.filename().string());
    Chmod(key, kPrivateFile);
  };
  auto make_ca = [&](const std::string& name, const std::string& cn) {
    const fs::path key = s / "ca" / (name + "_key.pem");
    make_key(key);
    ssl.Call({"req", "-config", cnf.string(), "-x509", "-new", "-sha256", "-extensions", "v3_ca",
              "-key", key.string(), "-subj", "/O=quadsmc/CN=" + cn, "-days", days_text,
              "-set_serial", RandomSerial(), "-out", (s / (name + ".pem")).string()},
             "self-signing the " + cn);
    Chmod(s / (name + ".pem"), kPublicFile);
  };

  stepline("Identity CA (identity_ca.pem)");
  make_ca("identity_ca", "quadsmc Identity CA");
  stepline("Permissions CA (permissions_ca.pem)");
  make_ca("permissions_ca", "quadsmc Permissions CA");

  auto sign_smime = [&](const fs::path& xml, const fs::path& p7s) {
    ssl.Call({"smime", "-sign", "-text", "-in", xml.string(), "-out", p7s.string(), "-signer",
              (s / "permissions_ca.pem").string(), "-inkey",
              (s / "ca" / "permissions_ca_key.pem").string()},
             "signing " + xml.filename().string());
    Chmod(p7s, kPublicFile);
    // What the access-control plugin checks: a valid signature by the Permissions CA.
    ssl.Call({"smime", "-verify", "-in", p7s.string(), "-CAfile",
              (s / "permissions_ca.pem").string(), "-out", "/dev/null"},
             "verifying " + p7s.filename().string());
  };

  stepline("governance (governance.xml, governance.p7s): strict, everything encrypted");
  WriteText(s / "governance.xml", Governance(), kPublicFile);
  sign_smime(s / "governance.xml", s / "governance.p7s");

  for (const SecurityGrant& g : SecurityGrants()) {
    const fs::path own = s / g.identity;
    std::string pubs;
    for (const std::string& t : g.publish) pubs += (pubs.empty() ? "" : ",") + t.substr(8);
    std::string subs;
    for (const std::string& t : g.subscribe) subs += (subs.empty() ? "" : ",") + t.substr(8);
    stepline("identity '" + g.identity + "': publishes " + pubs + "; subscribes " + subs);
    MakeDir(own, kPublicDir);
    make_key(own / "key.pem");
    ssl.Call({"req", "-config", cnf.string(), "-new", "-sha256", "-key", (own / "key.pem").string(),
              "-subj", "/O=quadsmc/CN=" + g.identity, "-out", (own / "cert.csr").string()},
             "certificate request for " + g.identity);
    ssl.Call({"x509", "-req", "-sha256", "-in", (own / "cert.csr").string(), "-CA",
              (s / "identity_ca.pem").string(), "-CAkey",
              (s / "ca" / "identity_ca_key.pem").string(), "-set_serial", RandomSerial(), "-days",
              days_text, "-extfile", cnf.string(), "-extensions", "v3_identity", "-out",
              (own / "cert.pem").string()},
             "signing the certificate of " + g.identity);
    fs::remove(own / "cert.csr", ec);
    Chmod(own / "cert.pem", kPublicFile);
    ssl.Call({"verify", "-CAfile", (s / "identity_ca.pem").string(), (own / "cert.pem").string()},
             "verifying the certificate of " + g.identity);
    // The grant's subject must equal the certificate's, as the plugin reads it (RFC 2253).
    std::string subject = OpenSsl::Trim(ssl.Call({"x509", "-noout", "-subject", "-nameopt",
                                                  "RFC2253", "-in", (own / "cert.pem").string()},
                                                 "reading the subject of " + g.identity));
    if (subject.rfind("subject=", 0) == 0) subject = subject.substr(8);
    while (!subject.empty() && subject.front() == ' ') subject.erase(subject.begin());
    WriteText(own / "permissions.xml", Permissions(g, subject, not_before, not_after), kPublicFile);
    sign_smime(own / "permissions.xml", own / "permissions.p7s");
  }

  stepline("checking the layout and moving it into place");
  for (const char* id : dds::kSecurityIdentities) {
    const dds::SecurityFiles f = dds::SecurityFilesFor(s.string(), id);
    for (const std::string* p : {&f.identity_ca, &f.permissions_ca, &f.governance, &f.certificate,
                                 &f.private_key, &f.permissions}) {
      if (!fs::is_regular_file(*p, ec)) throw SecurityError(kRuntime, "missing after init: " + *p);
    }
  }
  fs::remove(cnf, ec);
  std::string marker = "quadsmc DDS-Security directory, written by `quadsmc security init` (" +
                       version + ")\n";
  marker += "valid " + not_before + "Z .. " + not_after + "Z (UTC)\n";
  marker += "identities:";
  for (const char* id : dds::kSecurityIdentities) marker += std::string(" ") + id;
  marker += "\nca/ holds the CA private keys: whoever has them can mint identities and grants.\n";
  WriteText(s / kMarker, marker, kPublicFile);

  if (replace) {
    fs::remove_all(dir, ec);
    if (ec) throw SecurityError(kRuntime, "cannot replace " + dir.string() + ": " + ec.message());
  }
  fs::rename(s, dir, ec);
  if (ec) throw SecurityError(kRuntime, "cannot move the result to " + dir.string() + ": " + ec.message());
  staging.Release();
  say("done: " + dir.string() + " (" + std::to_string(dds::kSecurityIdentities.size()) +
      " identities; keep " + (dir / "ca").string() + " private)");
}

}  // namespace quadsmc::security
