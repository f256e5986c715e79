#include "quadsmc/config/deployment.hpp"

#include <map>

namespace quadsmc::config {
namespace {

bool IsIpv4(const std::string& text) {
  int parts = 0;
  std::size_t i = 0;
  while (i <= text.size()) {
    std::size_t j = i;
    while (j < text.size() && text[j] >= '0' && text[j] <= '9') ++j;
    if (j == i || j - i > 3 || std::stoi(text.substr(i, j - i)) > 255) return false;
    ++parts;
    if (j == text.size()) break;
    if (text[j] != '.') return false;
    i = j + 1;
  }
  return parts == 4;
}

void ValidateDds(const DdsBlock& d, std::vector<FieldError>* e) {
  Require(e, d.domain >= 0 && d.domain <= 230, "dds.domain", "in [0, 230]", d.domain);
  Require(e, d.window >= 256 && d.window <= 100000, "dds.window", "in [256, 100000]", d.window);
  Require(e, d.watchdog_s > 0, "dds.watchdog_s", "> 0", d.watchdog_s);
  Require(e, d.discovery_timeout_s > 0, "dds.discovery_timeout_s", "> 0", d.discovery_timeout_s);
  if (d.discovery != "unicast" && d.discovery != "multicast") {
    e->push_back({"dds.discovery", "must be unicast or multicast (got '" + d.discovery + "')"});
  }
  if (d.isolation != "tag" && d.isolation != "domain") {
    e->push_back({"dds.isolation", "must be tag or domain (got '" + d.isolation + "')"});
  }
  Require(e, d.failover_timeout_s > 0 && d.failover_timeout_s < d.watchdog_s,
          "dds.failover_timeout_s", "in (0, dds.watchdog_s)", d.failover_timeout_s);
  Require(e, d.invalid_hold_steps >= 0, "dds.invalid_hold_steps", ">= 0", d.invalid_hold_steps);
}

void ValidateSupervision(const SupervisionBlock& s, std::vector<FieldError>* e) {
  const std::pair<const char*, const std::string*> fixed[] = {
      {"plant", &s.plant}, {"guidance", &s.guidance}, {"disturbance", &s.disturbance},
      {"monitor", &s.monitor}};
  for (const auto& [key, value] : fixed) {
    if (*value == "never") continue;
    e->push_back({std::string("supervision.") + key,
                  *value == "on-failure"
                      ? "must be never: only a controller can rejoin a running run (the " +
                            std::string(key) + " holds the run's state from step 0)"
                      : "must be never (got '" + *value + "')"});
  }
  if (s.controller != "never" && s.controller != "on-failure") {
    e->push_back({"supervision.controller", "must be never or on-failure (got '" + s.controller + "')"});
  }
  Require(e, s.restart_limit >= 0, "supervision.restart_limit", ">= 0", s.restart_limit);
  Require(e, s.backoff_s >= 0, "supervision.backoff_s", ">= 0", s.backoff_s);
  Require(e, s.backoff_max_s >= s.backoff_s, "supervision.backoff_max_s", ">= supervision.backoff_s",
          s.backoff_max_s);
  Require(e, s.stop_grace_s > 0, "supervision.stop_grace_s", "> 0", s.stop_grace_s);
}

/// hosts: names and addresses unique, addresses IPv4; placement: known hosts. With hosts: []
/// the placement must be empty.
void ValidateHosts(const Deployment& s, std::vector<FieldError>* e) {
  const PlacementBlock& p = s.placement;
  const std::pair<const char*, const std::string*> roles[] = {
      {"plant", &p.plant}, {"guidance", &p.guidance}, {"disturbance", &p.disturbance},
      {"monitor", &p.monitor}};
  if (s.hosts.empty()) {
    for (const auto& [key, value] : roles) {
      if (!value->empty()) {
        e->push_back({std::string("placement.") + key,
                      "must be \"\" with hosts: [] (everything runs on this machine); got '" +
                          *value + "'"});
      }
    }
    if (!p.controllers.empty()) {
      e->push_back({"placement.controllers", "must be [] with hosts: [] (got " +
                                                 std::to_string(p.controllers.size()) +
                                                 " entries)"});
    }
    return;
  }
  std::map<std::string, std::string> names;      // name -> path
  std::map<std::string, std::string> addresses;  // address -> path
  for (std::size_t i = 0; i < s.hosts.size(); ++i) {
    const HostEntry& h = s.hosts[i];
    const std::string path = "hosts." + std::to_string(i);
    if (h.name.empty() || h.name.size() > 31 ||
        h.name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") !=
            std::string::npos) {
      e->push_back({path + ".name", "1 to 31 characters of [A-Za-z0-9_-] (got '" + h.name + "')"});
    } else if (names.count(h.name) != 0) {
      e->push_back({path + ".name", "duplicate host name '" + h.name + "' (" + names[h.name] + ")"});
    } else {
      names[h.name] = path;
    }
    if (!IsIpv4(h.address)) {
      e->push_back({path + ".address", "an IPv4 address like 192.168.1.10 (got '" + h.address + "')"});
    } else if (addresses.count(h.address) != 0) {
      e->push_back({path + ".address", "duplicate address " + h.address + " (" +
                                           addresses[h.address] + ")"});
    } else {
      addresses[h.address] = path;
    }
    if (h.interface.size() > 15 || h.interface.find_first_of(" \t<>&\"'/") != std::string::npos) {
      e->push_back({path + ".interface", "a network interface name of at most 15 characters, or \"\" "
                                         "(got '" + h.interface + "')"});
    }
  }
  auto known = [&](const std::string& path, const std::string& host) {
    if (names.count(host) != 0) return;
    std::string list;
    for (const auto& [n, unused] : names) list += (list.empty() ? "" : ", ") + n;
    e->push_back({path, "unknown host '" + host + "' (hosts: " + list + ")"});
  };
  for (const auto& [key, value] : roles) known(std::string("placement.") + key, *value);
  for (std::size_t i = 0; i < p.controllers.size(); ++i) {
    known("placement.controllers." + std::to_string(i) + ".host", p.controllers[i].host);
  }
}

}  // namespace

const HostEntry* Deployment::HostNamed(const std::string& name) const {
  for (const HostEntry& h : hosts) {
    if (h.name == name) return &h;
  }
  return nullptr;
}

void ReadDeploymentBlocks(config::Document* doc, Deployment* out) {
  doc->Read("dds", out->dds);
  doc->Read("security", out->security);
  doc->Read("supervision", out->supervision);
  doc->Read("hosts", out->hosts);
  doc->Read("placement", out->placement);
}

std::vector<FieldError> ValidateDeployment(const Deployment& d) {
  std::vector<FieldError> e;
  ValidateDds(d.dds, &e);
  ValidateSupervision(d.supervision, &e);
  ValidateHosts(d, &e);
  return e;
}

Deployment LoadDeployment(const std::string& path, const std::vector<std::string>& overrides) {
  config::Document doc = config::Document::Load(path, overrides);
  Deployment d;
  ReadDeploymentBlocks(&doc, &d);
  doc.ThrowIfErrors();
  doc.Check(ValidateDeployment(d));
  doc.ThrowIfErrors();
  return d;
}

}  // namespace quadsmc::config
