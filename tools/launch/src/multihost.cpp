// quadsmc launch across hosts (docs/multihost.md): generated Cyclone configuration per host and
// the launcher side of the agent protocol (AgentRequest / AgentReport, idl/quadsmc/msg.idl).
#include "quadsmc/launch/multihost.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <iostream>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <thread>

#include "quadsmc/sim/lineup.hpp"
#include "quadsmc/sim/runner.hpp"
#include "quadsmc/launch/control_desk.hpp"
#include "quadsmc/launch/subprocess.hpp"
#include "quadsmc/controller/variants.hpp"
#include "quadsmc/msg/codec.hpp"
#include "quadsmc/dds/security.hpp"
#include "quadsmc/liveness.hpp"
#include "quadsmc/runtime/node.hpp"

namespace quadsmc::launch {

int ProcessesOn(const config::Scenario& sc, const std::string& host) {
  const config::PlacementBlock& p = sc.placement;
  int n = 0;
  for (const std::string* r : {&p.plant, &p.guidance, &p.disturbance, &p.monitor}) {
    n += *r == host ? 1 : 0;
  }
  for (const config::ControllerPlacement& c : p.controllers) n += c.host == host ? 1 : 0;
  return n;
}

int MaxParticipantIndexOf(const config::Scenario& sc) {
  int busiest = 0;
  for (const config::HostEntry& h : sc.hosts) busiest = std::max(busiest, ProcessesOn(sc, h.name));
  return busiest + 1 /*agent*/ + 1 /*launcher*/ + 6 /*tools*/ + 2 /*spare*/ - 1;
}

std::string HostDdsConfigXml(const config::Scenario& sc, const std::string& host, const std::string& tag,
                             const std::string& identity, const std::string& verbosity) {
  const config::HostEntry* me = sc.HostNamed(host);
  if (me == nullptr) {
    std::string list;
    for (const config::HostEntry& h : sc.hosts) list += (list.empty() ? "" : ", ") + h.name;
    throw ConfigError(sc.source + ": hosts: no host named '" + host + "' (" +
                      (list.empty() ? std::string("the config has hosts: [], a single machine")
                                    : "hosts: " + list) + ")\n");
  }
  dds::UnicastOptions o;
  // dds.isolation: domain: no tag, the run is isolated by dds.domain alone.
  o.tag = sc.dds.isolation == "domain" ? "" : tag.empty() ? kMultiHostTag : tag;
  o.interface_name = me->interface;
  o.interface_address = me->address;
  for (const config::HostEntry& h : sc.hosts) o.peers.push_back(h.address);
  o.max_auto_participant_index = MaxParticipantIndexOf(sc);
  o.multicast_discovery = sc.dds.discovery == "multicast";
  o.verbosity = verbosity;
  if (!sc.security.dir.empty()) {
    const auto& ids = dds::kSecurityIdentities;
    if (std::find(ids.begin(), ids.end(), identity) == ids.end()) {
      std::string list;
      for (const char* id : ids) list += (list.empty() ? "" : ", ") + std::string(id);
      throw ConfigError(sc.source + ": security: no identity '" + identity + "' (" + list + ")\n");
    }
    o.security_xml = dds::SecurityConfigXml(sc.security.dir, identity);
  }
  return dds::UnicastConfigXml(o);
}

FirewallPorts FirewallPortsOf(const config::Scenario& sc) {
  const int max_index = MaxParticipantIndexOf(sc);
  const int first = sc.dds.discovery == "multicast" ? 7400 + 250 * sc.dds.domain
                                                    : dds::PortsOf(sc.dds.domain, 0).discovery;
  return {first, dds::PortsOf(sc.dds.domain, max_index).data};
}

std::string NftFirewallScript(const config::Scenario& sc, const std::string& config, const std::string& host) {
  const config::HostEntry* me = sc.HostNamed(host);
  const FirewallPorts ports = FirewallPortsOf(sc);
  std::string peers;
  for (const config::HostEntry& h : sc.hosts) peers += (peers.empty() ? "" : ", ") + h.address;
  const bool multicast = sc.dds.discovery == "multicast";
  std::string s;
  s += "# quadsmc: nftables rules for host " + host + " (" + me->address + ") of " + config +
       ", DDS domain " + std::to_string(sc.dds.domain) + ":\n";
  s += "# accept UDP " + std::to_string(ports.first) + "-" + std::to_string(ports.last) +
       " (participant indices 0.." + std::to_string(MaxParticipantIndexOf(sc)) +
       ") from every host of the run" + (multicast ? ", and IGMP (multicast discovery)" : "") + ".\n";
  s += "# Run as root on " + host + ", e.g.: quadsmc launch " + config + " --print-dds-config " +
       host + " --firewall nft | sudo sh\n";
  s += "# Creates table inet quadsmc and its input chain when missing (policy accept: it opens, it\n"
       "# never closes anything); running it again replaces the rule. nftables accepts a packet\n"
       "# only if every input chain accepts it: if another table drops by default (e.g. inet filter\n"
       "# of /etc/nftables.conf), add the same rule to that table's input chain too.\n";
  s += "nft add table inet quadsmc\n";
  s += "nft add chain inet quadsmc input '{ type filter hook input priority 0; policy accept; }'\n";
  s += "nft flush chain inet quadsmc input\n";
  s += "nft add rule inet quadsmc input ip saddr '{ " + peers + " }' udp dport " +
       std::to_string(ports.first) + "-" + std::to_string(ports.last) + " accept\n";
  if (multicast) {
    s += "nft add rule inet quadsmc input ip saddr '{ " + peers + " }' ip protocol igmp accept\n";
  }
  return s;
}

int PrintDdsConfig(const LaunchArgs& a) {
  const config::Scenario sc = config::LoadScenario(a.config, a.sets);
  // HOST or HOST:IDENTITY (the identity of a secured run: a role, tool or agent).
  const std::size_t colon = a.print_dds_config.find(':');
  const std::string host = a.print_dds_config.substr(0, colon);
  const std::string identity = colon == std::string::npos ? "tool" : a.print_dds_config.substr(colon + 1);
  if (!a.firewall.empty() && a.firewall != "nft") {
    std::fprintf(stderr, "launch: error: --firewall %s: unknown firewall (known: nft)\n", a.firewall.c_str());
    return 2;
  }
  const std::string xml = HostDdsConfigXml(sc, host, a.tag, identity);
  if (a.firewall == "nft") {
    std::fputs(NftFirewallScript(sc, a.config, host).c_str(), stdout);
    return 0;
  }
  const int max_index = MaxParticipantIndexOf(sc);
  const FirewallPorts ports = FirewallPortsOf(sc);
  const bool multicast = sc.dds.discovery == "multicast";
  std::string pretty;
  for (std::size_t i = 0; i < xml.size(); ++i) {
    pretty += xml[i];
    if (xml[i] == '>' && i + 1 < xml.size() && xml[i + 1] == '<') pretty += '\n';
  }
  std::string discovery = "unicast discovery 7400+250*domain+10+2*index, data +11+2*index; no multicast";
  if (multicast) {
    discovery = "data 7400+250*domain+11+2*index; multicast discovery: UDP " +
                std::to_string(7400 + 250 * sc.dds.domain) + " to 239.255.0.1";
  }
  std::string secured = "no DDS Security (security.dir: \"\")";
  if (!sc.security.dir.empty()) {
    secured = "DDS Security as identity '" + identity + "' of " + sc.security.dir +
              "; each process uses its own\n     (the agent writes them): --print-dds-config " +
              host + ":ROLE, ROLE = plant, guidance, disturbance,\n     controller, monitor, tool " +
              "(launcher, agents, health tools)";
  }
  std::printf("<!-- quadsmc: Cyclone DDS config of host %s (%s) for %s, domain %d, tag %s.\n"
              "     Use: quadsmc-ROLE %s --dds-config FILE, or CYCLONEDDS_URI=file://FILE.\n"
              "     The tools need no file: quadsmc status|swap|... --config %s [--host %s].\n"
              "     %d process(es) placed here; participant indices 0..%d on every host.\n"
              "     Firewall: accept UDP %d-%d from the other hosts (%s);\n"
              "     the nft commands: add --firewall nft.\n"
              "     %s. -->\n%s\n",
              host.c_str(), sc.HostNamed(host)->address.c_str(), a.config.c_str(), sc.dds.domain,
              a.tag.empty() ? kMultiHostTag : a.tag.c_str(), a.config.c_str(), a.config.c_str(),
              host.c_str(), ProcessesOn(sc, host), max_index, ports.first, ports.last,
              discovery.c_str(), secured.c_str(), pretty.c_str());
  return 0;
}

namespace {

/// IPv4 addresses of this machine's interfaces: (interface, address), and the interface names.
struct LocalNet {
  std::vector<std::pair<std::string, std::string>> addresses;
  std::set<std::string> interfaces;
};

LocalNet LocalNetwork() {
  LocalNet net;
  ifaddrs* list = nullptr;
  if (::getifaddrs(&list) != 0) return net;
  for (ifaddrs* i = list; i != nullptr; i = i->ifa_next) {
    if (i->ifa_name != nullptr) net.interfaces.insert(i->ifa_name);
    if (i->ifa_addr == nullptr || i->ifa_addr->sa_family != AF_INET) continue;
    char buf[INET_ADDRSTRLEN];
    const auto* sin = reinterpret_cast<const sockaddr_in*>(i->ifa_addr);
    if (::inet_ntop(AF_INET, &sin->sin_addr, buf, sizeof buf) != nullptr) {
      net.addresses.emplace_back(i->ifa_name, buf);
    }
  }
  ::freeifaddrs(list);
  return net;
}

}  // namespace

std::string LocalHostName(const config::Scenario& sc) {
  const LocalNet net = LocalNetwork();
  for (const config::HostEntry& h : sc.hosts) {
    for (const auto& [ifname, address] : net.addresses) {
      if (address == h.address) return h.name;
    }
  }
  return "";
}

std::string HostNotHereReason(const config::Scenario& sc, const std::string& host) {
  const config::HostEntry* me = sc.HostNamed(host);
  if (me == nullptr) return "no host named '" + host + "' in " + sc.source;
  const LocalNet net = LocalNetwork();
  std::string why;
  std::string on;  // the interface that carries the address
  for (const auto& [ifname, address] : net.addresses) {
    if (address == me->address) on = ifname;
  }
  if (!me->interface.empty() && net.interfaces.count(me->interface) == 0) {
    std::string names;
    for (const std::string& n : net.interfaces) names += (names.empty() ? "" : ", ") + n;
    why = "interface " + me->interface + " of host " + host + " is not on this machine (its interfaces: " +
          names + ")";
  } else if (on.empty()) {
    std::string here;
    for (const auto& [ifname, address] : net.addresses) {
      here += (here.empty() ? "" : ", ") + address + " on " + ifname;
    }
    why = "address " + me->address + " of host " + host + " is not on this machine (its IPv4 addresses: " +
          (here.empty() ? std::string("none") : here) + ")";
  }
  if (why.empty()) return "";
  std::string mine;
  for (const config::HostEntry& h : sc.hosts) {
    for (const auto& [ifname, address] : net.addresses) {
      if (address == h.address) mine += (mine.empty() ? "" : ", ") + h.name + " (" + h.address + " on " + ifname + ")";
    }
  }
  return why + "; " +
         (mine.empty() ? "this machine has none of the configured hosts' addresses (hosts: in " + sc.source +
                             ")"
                       : "this machine has the address of host " + mine);
}

std::optional<MultiHostJoin> JoinOfConfig(const config::Scenario& sc, const std::string& config,
                                          const std::string& host, const std::string& tag) {
  if (sc.hosts.empty()) return std::nullopt;
  MultiHostJoin j;
  j.host = host.empty() ? LocalHostName(sc) : host;
  if (j.host.empty()) {
    std::string list;
    for (const config::HostEntry& h : sc.hosts) list += (list.empty() ? "" : ", ") + h.name + " (" + h.address + ")";
    throw ConfigError("--config " + config + ": this machine has none of the addresses of its hosts (" +
                      list + "): run the tool on a host of the run, or fix the addresses in hosts: (`ip -4 "
                      "addr` shows this machine's)\n");
  }
  if (sc.HostNamed(j.host) == nullptr) {
    std::string list;
    for (const config::HostEntry& h : sc.hosts) list += (list.empty() ? "" : ", ") + h.name;
    throw ConfigError("--host " + j.host + ": no such host in " + config + " (hosts: " + list + ")\n");
  }
  const std::string why = HostNotHereReason(sc, j.host);
  if (!why.empty()) throw ConfigError("--host " + j.host + ": " + why + "\n");
  j.tag = tag.empty() ? kMultiHostTag : tag;
  j.domain = sc.dds.domain;
  j.xml = HostDdsConfigXml(sc, j.host, j.tag, "tool", "severe");
  j.option = "--config " + config + (host.empty() ? "" : " --host " + host) +
             (j.tag == kMultiHostTag ? "" : " --tag " + j.tag);
  return j;
}

std::string WatchOptions(const config::Scenario& sc, const std::string& config, const std::string& tag) {
  if (sc.hosts.empty()) return "--tag " + tag;
  return "--config " + config + (tag.empty() || tag == kMultiHostTag ? "" : " --tag " + tag);
}

namespace {

struct RemoteProc {
  runtime::Role role;
  std::string variant;  // controllers
  std::string host;
  std::string name;     // quadsmc-controller[hover]
  int pid{-1};
  bool started{false};
  bool alive{false};
  bool reported{false};  // a tolerated loss (a controller with others left)
  int status{0};
};

struct AgentSeen {
  std::chrono::steady_clock::time_point last;
  int pid{0};
  std::string hash;
  int running{0};  // processes the agent runs (of any run)
  bool lost{false};
};

double Since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

constexpr double kHostLostS = liveness::kLostAfterS;  // agents beat every kHeartbeatS

class Remote {
 public:
  Remote(runtime::Bus* bus, std::int64_t run_id, const config::Scenario* sc)
      : sc_(sc),
        run_id_(run_id),
        req_topic_(bus->participant),
        rep_topic_(bus->participant),
        req_(bus->participant, req_topic_, runtime::Bus::DataQos()),
        rep_(bus->participant, rep_topic_, runtime::Bus::DataQos()) {}

  void Send(int kind, const std::string& host, int proc = -1, const RemoteProc* p = nullptr,
            const std::string& out = "", const std::vector<std::string>& sets = {}) {
    quadsmc_msg_AgentRequest r{};
    r.run_id = run_id_;
    r.kind = kind;
    r.proc = proc;
    r.role = p ? p->role : -1;
    r.variant = -1;
    if (p != nullptr && !p->variant.empty()) {
      const auto id = sc_->KindOf(p->variant);  // validated placement: always known
      if (id) r.variant = controller::VariantId(*id);
    }
    msg::SetText(r.host, host);
    msg::SetText(r.out_dir, out);
    std::string joined;
    for (const std::string& s : sets) joined += s + "\n";
    if (joined.size() >= sizeof r.sets) throw std::runtime_error("--set overrides too long for AgentRequest");
    msg::SetText(r.sets, joined);
    req_.Write(r);
  }
  std::vector<quadsmc_msg_AgentReport>& Take() {
    buf_.clear();
    rep_.Take(&buf_, 64);
    return buf_;
  }
  const dds::Writer<quadsmc_msg_AgentRequest>& writer() const { return req_; }

 private:
  const config::Scenario* sc_;
  std::int64_t run_id_;
  dds::Topic<quadsmc_msg_AgentRequest> req_topic_;
  dds::Topic<quadsmc_msg_AgentReport> rep_topic_;
  dds::Writer<quadsmc_msg_AgentRequest> req_;
  dds::Reader<quadsmc_msg_AgentReport> rep_;
  std::vector<quadsmc_msg_AgentReport> buf_;
};

}  // namespace

int LaunchAcrossHosts(const config::Scenario& sc, const LaunchArgs& a) {
  // The events' start: a local launch's (its launcher starts the process ahead of its step);
  // here the variant is placed as a standby, or started live (`quadsmc start VARIANT --on HOST`).
  for (std::size_t i = 0; i < sc.events.size(); ++i) {
    std::string name;
    if (config::ParseStartAction(sc.events[i].action, &name)) {
      throw ConfigError(sc.source + ": events." + std::to_string(i) + ".action: '" + sc.events[i].action +
                        "': start events need a local launch (hosts: []); in a multi-host run place the "
                        "variant as a standby, or start it live (quadsmc start " + name + " --on HOST)\n");
    }
  }
  const std::string host = a.host.empty() ? LocalHostName(sc) : a.host;
  if (!host.empty() && sc.HostNamed(host) == nullptr) {
    std::string list;
    for (const config::HostEntry& h : sc.hosts) list += (list.empty() ? "" : ", ") + h.name;
    std::fprintf(stderr, "launch: error: --host %s: no such host in %s (hosts: %s)\n", host.c_str(),
                 a.config.c_str(), list.c_str());
    return 2;
  }
  if (host.empty()) {
    std::fprintf(stderr,
                 "launch: error: this machine is none of the hosts of %s (no local interface "
                 "has one of their addresses): launch on a host of the run, or fix the addresses in "
                 "hosts: (`ip -4 addr` shows this machine's)\n",
                 a.config.c_str());
    return 2;
  }
  const std::string tag = a.tag.empty() ? kMultiHostTag : a.tag;
  const config::Scenario base = config::LoadScenario(a.config);  // what the agents load
  const std::string base_hash = base.config_hash;
  // The agents build every process's DDS config from the file: overrides of it would split
  // the run into participants that cannot meet.
  for (const auto& [key, differs] : {std::make_pair("dds.discovery", sc.dds.discovery != base.dds.discovery),
                                     std::make_pair("security.dir", sc.security.dir != base.security.dir)}) {
    if (differs) {
      std::fprintf(stderr,
                   "launch: error: --set %s: across hosts the agents take it from %s itself; "
                   "change it there on every host\n",
                   key, a.config.c_str());
      return 2;
    }
  }
  if (!a.host.empty()) {
    const std::string why = HostNotHereReason(sc, host);
    if (!why.empty()) {
      std::fprintf(stderr, "launch: error: --host %s: %s\n", host.c_str(), why.c_str());
      return 2;
    }
  }
  sim::MakeDirs(a.out);
  std::string out = a.out;
  if (char* abs = ::realpath(a.out.c_str(), nullptr)) {
    out = abs;
    std::free(abs);
  }
  ::setenv("CYCLONEDDS_URI", HostDdsConfigXml(sc, host, tag).c_str(), 1);
  dds::InstallSignalHandlers();
  runtime::NodeArgs watch_args;  // no tag: CYCLONEDDS_URI above
  runtime::Bus bus(sc, watch_args, runtime::kTool);
  std::random_device rd;
  const std::int64_t run_id =
      (static_cast<std::int64_t>(::getpid()) << 32) | static_cast<std::int64_t>(rd() & 0x7fffffffu);
  Remote remote(&bus, run_id, &sc);
  dds::Reader<quadsmc_msg_SwapResult> swaps(bus.participant, bus.swap_result_topic(),
                                            runtime::Bus::DataQos());
  // On-demand variants (docs/control-room.md): start / stop requests of the tools.
  ControlDesk desk(&bus);

  // The processes, in the local launcher's order: consumers first, the clock owner last.
  std::vector<RemoteProc> procs;
  auto add = [&](runtime::Role r, const std::string& variant, const std::string& on) {
    RemoteProc p;
    p.role = r;
    p.variant = variant;
    p.host = on;
    const std::string exe = std::string("quadsmc-") + runtime::RoleName(r);
    p.name = variant.empty() ? exe : exe + "[" + variant + "]";
    procs.push_back(p);
  };
  add(runtime::kMonitor, "", sc.placement.monitor);
  for (const std::string& v : sim::LineupOf(sc).names) {
    for (const config::ControllerPlacement& c : sc.placement.controllers) {
      if (sc.KindOf(c.variant) == sc.KindOf(v)) {
        add(runtime::kController, v, c.host);
      }
    }
  }
  add(runtime::kGuidance, "", sc.placement.guidance);
  add(runtime::kDisturbance, "", sc.placement.disturbance);
  add(runtime::kPlant, "", sc.placement.plant);
  std::set<std::string> needed;
  for (const RemoteProc& p : procs) needed.insert(p.host);

  std::fprintf(stderr, "launch: across hosts from %s (run %llx, the agents' --tag %s): waiting for the agents of",
               host.c_str(), static_cast<unsigned long long>(run_id), tag.c_str());
  for (const std::string& h : needed) std::fprintf(stderr, " %s", h.c_str());
  std::fprintf(stderr, "\n");

  std::map<std::string, AgentSeen> agents;
  auto poll_reports = [&](const std::function<void(const quadsmc_msg_AgentReport&)>& on_event) {
    for (const quadsmc_msg_AgentReport& r : remote.Take()) {
      const std::string h = msg::GetText(r.host);
      if (r.kind == 0) {
        AgentSeen& s = agents[h];
        const bool first = s.pid == 0 || s.lost;
        s.last = std::chrono::steady_clock::now();
        s.pid = r.pid;
        s.hash = msg::GetText(r.config_hash);
        s.running = r.running;
        if (first && s.lost) std::fprintf(stderr, "launch: host %s is reachable again\n", h.c_str());
        s.lost = false;
        continue;
      }
      if (r.run_id == run_id && on_event) on_event(r);
    }
  };
  auto stop_everything = [&](double grace_s) {
    remote.Send(2, "*");
    const runtime::Stopwatch sw;
    runtime::Stopwatch resend;
    while (sw.seconds() < grace_s) {
      bool any = false;
      for (const RemoteProc& p : procs) {
        any = any || (p.alive && !agents[p.host].lost);
      }
      if (!any) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      poll_reports([&](const quadsmc_msg_AgentReport& r) {
        if (r.kind == 2 && r.proc >= 0 && r.proc < static_cast<int>(procs.size())) {
          procs[static_cast<std::size_t>(r.proc)].alive = false;
        }
      });
      if (resend.seconds() > 0.5) {
        resend.Reset();
        remote.Send(2, "*");
      }
    }
  };

  // 1. Agents: every placed host's heartbeat, with the same config.
  const runtime::Stopwatch wall;
  while (true) {
    if (dds::ShutdownRequested()) return 130;
    poll_reports(nullptr);
    bool all = true;
    bool idle = true;  // one run per tag: the agents' processes of an earlier run must be gone
    for (const std::string& h : needed) {
      all = all && agents.count(h) != 0;
      idle = idle && (agents.count(h) == 0 || agents[h].running == 0);
    }
    if (all && idle) break;
    if (all && wall.seconds() > 5.0) {
      std::string busy;
      for (const std::string& h : needed) {
        if (agents[h].running > 0) busy += " " + h + " (" + std::to_string(agents[h].running) + ")";
      }
      std::fprintf(stderr,
                   "launch: error: the agents still run processes of another run on:%s; one run "
                   "per tag at a time (wait for it, or use another --tag for both agents and launch)\n",
                   busy.c_str());
      return 3;
    }
    if (wall.seconds() > sc.dds.discovery_timeout_s) {
      std::string missing;
      for (const std::string& h : needed) {
        if (agents.count(h) == 0) {
          missing += " " + h + " (" + sc.HostNamed(h)->address + ")";
        }
      }
      const FirewallPorts ports = FirewallPortsOf(sc);
      std::fprintf(stderr,
                   "launch: error: no agent answered within %.0f s (dds.discovery_timeout_s) on:%s; "
                   "start `quadsmc agent --host NAME %s --tag %s` there and check that UDP %d-%d "
                   "is open between the hosts (`quadsmc launch %s --print-dds-config NAME "
                   "--firewall nft` prints the commands)\n",
                   sc.dds.discovery_timeout_s, missing.c_str(), a.config.c_str(), tag.c_str(),
                   ports.first, ports.last, a.config.c_str());
      return 3;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  for (const std::string& h : needed) {
    const AgentSeen& s = agents[h];
    std::fprintf(stderr, "launch: agent on %s (pid %d) ready\n", h.c_str(), s.pid);
    if (s.hash != base_hash) {
      std::fprintf(stderr,
                   "launch: error: the agent on %s loaded a different config (hash %s, here %s): "
                   "every host needs the same %s\n",
                   h.c_str(), s.hash.c_str(), base_hash.c_str(), a.config.c_str());
      return 2;
    }
  }
  if (!remote.writer().WaitForReaders(static_cast<std::uint32_t>(needed.size()),
                                      std::chrono::seconds(5))) {
    std::fprintf(stderr, "launch: error: the agents' request readers did not match within 5 s\n");
    return 3;
  }

  // --record: `quadsmc record` on this host, joined with this host's generated DDS config,
  // into OUT/run.mcap here (the monitor's outputs are on its own host). Started before the
  // roles, as by a local launch; it stops itself once the plant is done.
  std::optional<Subprocess> recorder;
  if (a.record) {
    std::vector<std::string> argv = {"quadsmc", "record", "--config", a.config, "--host", host,
                                     "--out", out + "/run.mcap", "--launch-recorder"};
    if (!a.tag.empty()) {
      argv.push_back("--tag");
      argv.push_back(a.tag);
    }
    for (const std::string& s : a.sets) {
      argv.push_back("--set");
      argv.push_back(s);
    }
    recorder = Subprocess::Start(ExecutableDir() + "/quadsmc", argv, "launch: ");
    std::fprintf(stderr, "launch: started quadsmc record pid %d on %s (%s/run.mcap on this host)\n",
                 static_cast<int>(recorder->pid()), host.c_str(), out.c_str());
  }
  auto finish_recorder = [&](double wait_s) {
    if (recorder) FinishThenStop(&*recorder, wait_s);
  };
  // Every return below stops it first (a finished run lets it drain, the others do not).
  struct StopRecorder {
    std::function<void()> f;
    ~StopRecorder() { f(); }
  } stop_recorder{[&] { finish_recorder(0); }};

  // 2. Start every process on its host.
  for (std::size_t i = 0; i < procs.size(); ++i) {
    std::vector<std::string> sets = a.sets;
    // A line "@recorders 1" is a node option, not an override (agent.cpp): the data writers
    // wait for the recorder's readers.
    if (recorder && procs[i].role != runtime::kMonitor) sets.push_back("@recorders 1");
    remote.Send(1, procs[i].host, static_cast<int>(i), &procs[i],
                procs[i].role == runtime::kMonitor ? out : "", sets);
  }
  std::string failure;
  auto on_event = [&](const quadsmc_msg_AgentReport& r) {
    if (r.proc < 0 || r.proc >= static_cast<int>(procs.size())) return;
    RemoteProc& p = procs[static_cast<std::size_t>(r.proc)];
    if (r.kind == 1) {
      p.pid = r.pid;
      p.started = true;
      p.alive = true;
      std::fprintf(stderr, "launch: started %s on %s pid %d\n", p.name.c_str(), p.host.c_str(),
                   p.pid);
    } else if (r.kind == 2) {
      p.alive = false;
      p.status = r.wait_status;
    } else if (r.kind == 3) {
      failure = p.name + " could not be started on " + p.host + ": " + msg::GetText(r.detail);
    }
  };
  runtime::Stopwatch keepalive;
  {
    const runtime::Stopwatch sw;
    while (true) {
      poll_reports(on_event);
      if (!failure.empty()) break;
      bool all = true;
      for (const RemoteProc& p : procs) all = all && p.started;
      if (all) break;
      if (dds::ShutdownRequested()) {
        stop_everything(3.0);
        return 130;
      }
      if (sw.seconds() > 10.0) {
        failure = "no start confirmation within 10 s from:";
        for (const RemoteProc& p : procs) {
          if (!p.started) failure += " " + p.name + " on " + p.host;
        }
        break;
      }
      if (keepalive.seconds() > liveness::kHeartbeatS) {
        keepalive.Reset();
        remote.Send(0, "*");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  if (!failure.empty()) {
    std::fprintf(stderr, "launch: error: %s\n", failure.c_str());
    stop_everything(3.0);
    return 3;
  }
  {
    const std::string opts = WatchOptions(sc, a.config, tag);
    std::fprintf(stderr,
                 "launch: watch it from any host of the run: quadsmc status %s (or top, doctor, list, "
                 "echo, hz); swap: quadsmc swap VARIANT %s (the tools find their host by address; "
                 "--host NAME otherwise)\n",
                 opts.c_str(), opts.c_str());
  }

  // 3. Run: progress, deaths, lost hosts, failovers.
  auto unreachable = [&]() {
    std::string s;
    for (const auto& [h, seen] : agents) {
      if (needed.count(h) != 0 && Since(seen.last) > 0.5) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "; host %s (%s) unreachable: agent silent for %.1f s", h.c_str(),
                      sc.HostNamed(h) ? sc.HostNamed(h)->address.c_str() : "?", Since(seen.last));
        s += buf;
      }
    }
    return s;
  };
  const Tick last = sc.last_tick();
  const runtime::Stopwatch run_wall;
  runtime::Stopwatch progress;
  std::vector<quadsmc_msg_SwapResult> swap_buf;
  while (true) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (keepalive.seconds() > liveness::kHeartbeatS) {
      keepalive.Reset();
      remote.Send(0, "*");
    }
    if (dds::ShutdownRequested()) {
      std::fprintf(stderr, "launch: interrupted; stopping every role on every host\n");
      stop_everything(3.0);
      return 130;
    }
    poll_reports(on_event);
    swaps.Take(&swap_buf, 16);
    for (const quadsmc_msg_SwapResult& s : swap_buf) {
      if (s.request_id != -1 || s.ok != 1) continue;
      const auto from = controller::VariantFromId(s.from_variant);
      const auto to = controller::VariantFromId(s.to_variant);
      std::fprintf(stderr, "launch: failover %s -> %s at step %lld (detection %.0f ms)\n",
                   from ? sc.NameOf(*from).c_str() : "?", to ? sc.NameOf(*to).c_str() : "?",
                   static_cast<long long>(s.effective_step), s.detection_s * 1e3);
    }
    {
      for (const quadsmc_msg_ControlRequest& rq : desk.TakeRequests()) {
        quadsmc_msg_ControlResult res{};
        const quadsmc_msg_Status* plant = bus.PeerOf(runtime::kPlant);
        res.step = plant != nullptr ? plant->tick : -1;
        const std::string name = msg::GetText(rq.variant);
        res.variant_id = sim::VariantIdOf(sc, name);
        auto answer = [&](bool ok, const std::string& why) {
          desk.Answer(rq, res, ok, why);
          std::fprintf(stderr, "launch: %s %s: %s%s\n", rq.verb == 2 ? "stop" : "start", name.c_str(),
                       ok ? "" : "refused: ", why.c_str());
        };
        if (res.variant_id < 0) {
          answer(false, "unknown variant '" + name + "' (known: " + sim::VariantNamesOf(sc) + ")");
          continue;
        }
        if (rq.verb < 1 || rq.verb > 3) {
          answer(false, "unknown verb " + std::to_string(rq.verb));
          continue;
        }
        RemoteProc* kid = nullptr;
        int alive_controllers = 0;
        for (RemoteProc& p : procs) {
          const bool up = p.role == runtime::kController && (p.alive || !p.started) && !p.reported;
          alive_controllers += up ? 1 : 0;
          if (up && p.variant == name) kid = &p;
        }
        if (rq.verb == 2) {
          if (kid == nullptr) {
            answer(false, name + " is not running");
            continue;
          }
          const auto& peers = bus.Peers();
          const auto st = peers.find({runtime::kController, kid->pid});
          if (st != peers.end() && st->second.active == 1) {
            answer(false, name + " is the active variant: swap to another one first");
            continue;
          }
          if (alive_controllers <= 1) {
            answer(false, name + " is the only controller left");
            continue;
          }
          res.pid = kid->pid;
          kid->reported = true;  // its exit is the end asked for
          remote.Send(3, kid->host, static_cast<int>(kid - procs.data()));
          answer(true, "stopping " + kid->name + " pid " + std::to_string(kid->pid) + " on " + kid->host);
          continue;
        }
        if (kid != nullptr) {
          answer(rq.verb == 3, name + " is already running (pid " + std::to_string(kid->pid) + " on " + kid->host + ")");
          continue;
        }
        // The host: the one asked for, else the host of the lineup's first controller.
        std::string on = msg::GetText(rq.host);
        if (on.empty()) {
          for (const RemoteProc& p : procs) {
            if (on.empty() && p.role == runtime::kController) on = p.host;
          }
        }
        const auto ag = agents.find(on);
        if (sc.HostNamed(on) == nullptr) {
          answer(false, "--on " + on + ": not a host of this run's config");
          continue;
        }
        if (ag == agents.end() || ag->second.lost || Since(ag->second.last) > kHostLostS) {
          answer(false, "--on " + on + ": its agent is not answering");
          continue;
        }
        if (plant != nullptr && (plant->state >= runtime::kDone || plant->tick >= last)) {
          answer(false, "the run is over (the plant has stepped its last step)");
          continue;
        }
        add(runtime::kController, name, on);
        needed.insert(on);
        std::vector<std::string> sets = a.sets;
        const std::string list = desk.ReplaySwaps();
        if (!list.empty()) sets.push_back("@replay-swaps " + list);
        remote.Send(1, on, static_cast<int>(procs.size() - 1), &procs.back(), "", sets);
        res.pid = -1;  // started; its pid comes with the agent's report
        answer(true, "starting " + procs.back().name + " on " + on +
                         " through its agent; it joins as a standby (re-sync by replay)");
      }
    }
    // Lost hosts: a host of controllers only may go while another controller runs.
    for (auto& [h, seen] : agents) {
      if (needed.count(h) == 0 || seen.lost || Since(seen.last) < kHostLostS) continue;
      seen.lost = true;
      bool only_controllers = true;
      std::string names;
      for (const RemoteProc& p : procs) {
        if (p.host != h || !p.alive || p.reported) continue;
        only_controllers = only_controllers && p.role == runtime::kController;
        names += " " + p.name;
      }
      int left = 0;
      for (const RemoteProc& p : procs) {
        left += (p.role == runtime::kController && p.alive && !p.reported && p.host != h) ? 1 : 0;
      }
      if (names.empty()) continue;
      if (only_controllers && left > 0) {
        std::fprintf(stderr,
                     "launch: host %s (%s) lost: agent silent for %.1f s; treating%s as lost; %d "
                     "controller(s) left on other hosts, the plant fails over\n",
                     h.c_str(), sc.HostNamed(h)->address.c_str(), Since(seen.last), names.c_str(),
                     left);
        for (RemoteProc& p : procs) {
          if (p.host == h && p.alive) p.reported = true;
        }
        continue;
      }
      const quadsmc_msg_Status* plant = bus.PeerOf(runtime::kPlant);
      std::fprintf(stderr, "launch: error: host %s (%s) lost: agent silent for %.1f s; lost with it:%s%s\n",
                   h.c_str(), sc.HostNamed(h)->address.c_str(), Since(seen.last), names.c_str(),
                   plant ? (" at step " + std::to_string(plant->tick)).c_str() : "");
      stop_everything(3.0);
      return 3;
    }
    for (RemoteProc& p : procs) {
      if (p.alive || !p.started) continue;
      if (p.role == runtime::kMonitor && WIFEXITED(p.status) && WEXITSTATUS(p.status) <= 1) {
        const runtime::Stopwatch sw;
        while (sw.seconds() < 3.0) {
          bool any = false;
          for (const RemoteProc& o : procs) any = any || (o.alive && !o.reported);
          if (!any) break;
          std::this_thread::sleep_for(std::chrono::milliseconds(10));
          poll_reports(on_event);
        }
        stop_everything(2.0);
        finish_recorder(10.0);
        // The verdict and where the outputs are, as a local launch shows them (the monitor's
        // own report goes to the stderr of its host's agent).
        const int code = WEXITSTATUS(p.status);
        const config::HostEntry* mh = sc.HostNamed(p.host);
        const std::string where = " (on host " + p.host + ")";
        std::printf("verdict: %s (judged by quadsmc-monitor on host %s, %s; its full report is in "
                    "that host's agent log)\n",
                    code == 0 ? "PASS" : "FAIL", p.host.c_str(), mh ? mh->address.c_str() : "?");
        const quadsmc_msg_Status* mon = bus.PeerOf(runtime::kMonitor);
        if (code != 0 && mon != nullptr && !msg::GetText(mon->detail).empty()) {
          std::printf("  %s\n", msg::GetText(mon->detail).c_str());
        }
        std::printf("telemetry: %s/telemetry.csv%s\nsummary: %s/summary.json%s\nfigures: %s/*.png%s\n",
                    out.c_str(), where.c_str(), out.c_str(), where.c_str(), out.c_str(), where.c_str());
        std::fflush(stdout);
        if (a.progress) {
          const quadsmc_msg_Status* plant = bus.PeerOf(runtime::kPlant);
          std::fprintf(stderr, "launch: finished in %.2f s wall", run_wall.seconds());
          if (plant != nullptr) {
            std::fprintf(stderr,
                         "; plant: %lld steps, stepping rate %.0f steps/s (%.1f us per step), %lld misses",
                         static_cast<long long>(plant->tick + 1), plant->wall_rate_hz,
                         plant->wall_rate_hz > 0 ? 1e6 / plant->wall_rate_hz : 0.0,
                         static_cast<long long>(plant->misses));
          }
          std::fprintf(stderr, "; exit %d (the verdict)\n", code);
        }
        return code;
      }
      if (WIFEXITED(p.status) && WEXITSTATUS(p.status) == 0) continue;
      if (p.reported) continue;
      if (p.role == runtime::kController) {
        int left = 0;
        for (const RemoteProc& o : procs) {
          left += (o.role == runtime::kController && o.alive && !o.reported) ? 1 : 0;
        }
        if (left > 0) {
          std::fprintf(stderr, "launch: %s on %s (pid %d) %s; %d controller(s) left, the plant fails over\n",
                       p.name.c_str(), p.host.c_str(), p.pid, DescribeWaitStatus(p.status).c_str(), left);
          p.reported = true;
          continue;
        }
      }
      const quadsmc_msg_Status* plant = bus.PeerOf(runtime::kPlant);
      const std::string where = plant ? " at step " + std::to_string(plant->tick) : "";
      std::string reason;
      if (plant != nullptr && plant->state == runtime::kFailed) {
        reason = "; plant: " + msg::GetText(plant->detail);
      }
      std::fprintf(stderr, "launch: error: %s on %s (pid %d) %s%s%s%s\n", p.name.c_str(),
                   p.host.c_str(), p.pid, DescribeWaitStatus(p.status).c_str(), where.c_str(),
                   reason.c_str(), unreachable().c_str());
      stop_everything(3.0);
      return 3;
    }
    if (a.progress && progress.seconds() >= 1.0) {
      progress.Reset();
      PrintProgress(bus.PeerOf(runtime::kPlant), last, run_wall.seconds());
    }
  }
}

}  // namespace quadsmc::launch
