// Multi-host runs over real network namespaces (docs/multihost.md): hosts a (plant), b (the
// active controller), c (monitor, guidance, disturbance, the hover standby, the launcher), each
// a namespace with a veth to a bridge in a namespace of its own, addresses 10.231.77.0/24 that
// exist only inside those namespaces. Every traffic stays inside them. Needs root.
// Names are unique per test process (qs<pid>-a, -b, -c, -br; veths qs<pid>a, qs<pid>ap), so
// concurrent test runs (several build directories) never touch each other's namespaces.
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../support/resync_check.hpp"
#include "quadsmc/dds/participant.hpp"
#include "quadsmc/launch/agent.hpp"

namespace {

const std::string kBin = std::string(QUADSMC_BINARY_DIR) + "/bin/quadsmc";
const std::string kPaper = std::string(QUADSMC_SOURCE_DIR) + "/configs/paper.yaml";
const char* const kHosts[] = {"a", "b", "c"};

std::string Read(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

int Sh(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : 128;
}

std::string Out(const std::string& cmd) {
  std::string out;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return out;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  ::pclose(p);
  return out;
}

/// This test process's namespace prefix.
const std::string& Prefix() {
  static const std::string p = "qs" + std::to_string(::getpid());
  return p;
}
std::string Ns(const std::string& h) { return Prefix() + "-" + h; }
std::string Veth(const std::string& h) { return Prefix() + h; }

/// Removes this process's namespaces, and those of dead test processes (a crashed run), after
/// killing what runs in them (only ever processes such a test started).
void CleanStale() {
  const std::string names = Out("ip netns list 2>/dev/null | awk '{print $1}' | grep -E '^qs[0-9]+-'");
  std::istringstream ss(names);
  for (std::string ns; std::getline(ss, ns);) {
    const int owner = std::stoi(ns.substr(2));
    if (owner != ::getpid() && (::kill(owner, 0) == 0 || errno != ESRCH)) continue;  // alive
    Sh("ip netns pids " + ns + " 2>/dev/null | xargs -r kill -9 2>/dev/null");
    Sh("ip netns del " + ns + " 2>/dev/null");
  }
}

/// Why the lab cannot run here, or "".
std::string Unavailable() {
  if (::geteuid() != 0) return "needs root (network namespaces); CI runs these as root";
  if (Sh("ip netns list >/dev/null 2>&1") != 0) return "`ip netns` is unavailable";
  return "";
}

pid_t SpawnLogged(const std::vector<std::string>& argv, const std::string& log) {
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);
    if (std::freopen(log.c_str(), "w", stderr) == nullptr) ::_exit(127);
    ::dup2(STDERR_FILENO, STDOUT_FILENO);
    std::vector<char*> args;
    for (const std::string& s : argv) args.push_back(const_cast<char*>(s.c_str()));
    args.push_back(nullptr);
    ::execvp(args[0], args.data());
    ::_exit(127);
  }
  return pid;
}

/// Replaces the first `from` after `block` in *text (fails the test when absent).
void Replace(std::string* text, const std::string& block, const std::string& from, const std::string& to) {
  const std::size_t b = text->find(block);
  const std::size_t at = b == std::string::npos ? b : text->find(from, b);
  ASSERT_NE(at, std::string::npos) << block << " / " << from;
  text->replace(at, from.size(), to);
}

/// The three hosts, their agents and the config naming them. RAII: the destructor stops the
/// agents (by pid) and deletes the namespaces.
class Lab {
 public:
  /// `security_dir`: security.dir of the config (a `quadsmc security init` directory);
  /// `discovery`: dds.discovery (unicast or multicast); "" keeps paper.yaml's;
  /// `domain` >= 0: dds.isolation: domain on that DDS domain id (no discovery tag).
  explicit Lab(const std::string& extra_placement = "", const std::string& security_dir = "",
               const std::string& discovery = "", int domain = -1) {
    MakeNamespaces();
    std::string y = Read(kPaper);
    if (domain >= 0) {
      Replace(&y, "\ndds:", "  isolation: tag", "  isolation: domain");
      Replace(&y, "\ndds:", "  domain: 0", "  domain: " + std::to_string(domain));
    }
    if (!security_dir.empty()) Replace(&y, "\nsecurity:", "  dir: \"\"", "  dir: " + security_dir);
    if (!discovery.empty()) Replace(&y, "\ndds:", "  discovery: unicast", "  discovery: " + discovery);
    const std::size_t p = y.find("\nhosts: []");
    config_ = dir_ + "/hosts.yaml";
    std::ofstream(config_) << y.substr(0, p + 1)
                           << "hosts:\n"
                           << "  - {name: a, address: 10.231.77.1, interface: " << Veth("a") << "}\n"
                           << "  - {name: b, address: 10.231.77.2, interface: " << Veth("b") << "}\n"
                              "  - {name: c, address: 10.231.77.3, interface: \"\"}\n"
                              "placement:\n  plant: a\n  guidance: c\n  disturbance: c\n"
                              "  monitor: c\n  controllers: [{variant: amsmc-ssosm, host: b}, "
                              "{variant: hover, host: c}"
                           << extra_placement << "]\n";
    tag_ = Prefix();
    if (!ok_) return;
    for (const char* h : kHosts) {
      agents_.push_back(SpawnLogged({"ip", "netns", "exec", Ns(h), kBin, "agent",
                                     "--host", h, config_, "--tag", tag_},
                                    AgentLog(h)));
    }
  }
  /// The namespaces only, with `config_text` as the config (no agent started: see Agent).
  struct Bare {};
  Lab(Bare, const std::string& config_text) {
    MakeNamespaces();
    config_ = dir_ + "/config.yaml";
    std::ofstream(config_) << config_text;
  }
  /// Starts `argv` in namespace `ns` (a, b, c) like the agents: stopped with the lab.
  pid_t Start(const std::string& ns, const std::vector<std::string>& argv, const std::string& log) {
    std::vector<std::string> full = {"ip", "netns", "exec", Ns(ns)};
    full.insert(full.end(), argv.begin(), argv.end());
    agents_.push_back(SpawnLogged(full, log));
    return agents_.back();
  }

 private:
  void MakeNamespaces() {
    CleanStale();
    dir_ = ::testing::TempDir() + "/" + Prefix();
    Sh("rm -rf " + dir_ + " && mkdir -p " + dir_);
    std::string script =
        "set -e; ip netns add " + Ns("br") + "; ip -n " + Ns("br") + " link set lo up;" +
        "ip -n " + Ns("br") + " link add br0 type bridge; ip -n " + Ns("br") + " link set br0 up;";
    int i = 1;
    for (const char* h : kHosts) {
      const std::string ns = Ns(h);
      const std::string br = Ns("br");
      const std::string v = Veth(h);
      script += "ip netns add " + ns + ";ip link add " + v + " netns " + ns +
                " type veth peer name " + v + "p netns " + br + ";" + "ip -n " + br + " link set " +
                v + "p master br0; ip -n " + br + " link set " + v + "p up;" + "ip -n " + ns +
                " addr add 10.231.77." + std::to_string(i++) + "/24 dev " + v + ";" + "ip -n " +
                ns + " link set lo up; ip -n " + ns + " link set " + v + " up;";
    }
    ok_ = Sh(script) == 0;
  }

 public:
  ~Lab() {
    for (const pid_t p : agents_) ::kill(p, SIGTERM);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(3);
    for (const pid_t p : agents_) {
      int st = 0;
      while (::waitpid(p, &st, WNOHANG) != p) {
        if (std::chrono::steady_clock::now() > deadline) {
          ::kill(p, SIGKILL);
          ::waitpid(p, &st, 0);
          break;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    }
    CleanStale();
  }
  Lab(const Lab&) = delete;
  Lab& operator=(const Lab&) = delete;

  [[nodiscard]] bool ok() const { return ok_; }
  [[nodiscard]] const std::string& config() const { return config_; }
  [[nodiscard]] const std::string& dir() const { return dir_; }
  [[nodiscard]] const std::string& tag() const { return tag_; }
  [[nodiscard]] std::string AgentLog(const std::string& h) const { return dir_ + "/agent-" + h + ".log"; }

  /// `launch` in namespace c; returns its exit code, its stderr in *log.
  int Launch(const std::string& out, const std::vector<std::string>& sets, std::string* log,
             int timeout_s = 90, const std::string& extra = "") const {
    const std::string file = dir_ + "/launch.log";
    int rc = Sh("ip netns exec " + Ns("c") + " timeout " + std::to_string(timeout_s) + " " + kBin +
                " launch " + config_ + " --out " + out + " --tag " + tag_ + SetArgs(sets) + extra +
                " >" + file + " 2>&1");
    *log = Read(file);
    return rc;
  }
  /// The same, in the background (for faults during the run).
  pid_t LaunchAsync(const std::string& out, const std::vector<std::string>& sets) const {
    std::vector<std::string> argv = {"ip", "netns", "exec", Ns("c"), kBin, "launch", config_,
                                     "--out", out, "--tag", tag_};
    for (const std::string& s : sets) {
      argv.push_back("--set");
      argv.push_back(s);
    }
    ::unlink((dir_ + "/launch.log").c_str());  // no stale progress line from a previous launch
    return SpawnLogged(argv, dir_ + "/launch.log");
  }
  [[nodiscard]] std::string LaunchLog() const { return Read(dir_ + "/launch.log"); }

  /// Processes left in the host namespaces besides the agents, after up to 4 s.
  [[nodiscard]] int Leftovers() const {
    int n = 0;
    for (int i = 0; i < 40; ++i) {
      n = 0;
      for (const char* h : kHosts) {
        n += std::stoi("0" + Out("ip netns pids " + Ns(h) + " | wc -l | tr -d ' \n'")) - 1;
      }
      if (n == 0) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return n;
  }

  static std::string SetArgs(const std::vector<std::string>& sets) {
    std::string s;
    for (const std::string& v : sets) s += " --set '" + v + "'";
    return s;
  }

 private:
  bool ok_{false};
  std::string dir_;
  std::string config_;
  std::string tag_;
  std::vector<pid_t> agents_;
};

/// The plant's closing line: steps, wall seconds, misses.
struct PlantLine {
  long long steps{-1};
  double wall_s{0};
  long long misses{-1};
};
PlantLine PlantOf(const std::string& log) {
  static const std::regex re(
      "quadsmc-plant: ([0-9]+) steps in ([0-9.]+) s of stepping \\(stepping rate [0-9]+ steps/s, "
      "first to last step\\), ([0-9]+) misses");
  PlantLine p;
  for (std::sregex_iterator it(log.begin(), log.end(), re), end; it != end; ++it) {
    p.steps = std::stoll((*it)[1]);
    p.wall_s = std::stod((*it)[2]);
    p.misses = std::stoll((*it)[3]);
  }
  return p;
}

std::string Sim(const std::string& config, const std::string& out, const std::vector<std::string>& sets) {
  EXPECT_EQ(Sh(kBin + " sim " + config + " --out " + out + " --no-figures" + Lab::SetArgs(sets) +
               " >/dev/null 2>&1"),
            0);
  return Read(out + "/telemetry.csv");
}

void AddLoss(int percent) {
  for (const char* h : kHosts) {
    const std::string nft = "ip netns exec " + Ns(h) + " nft ";
    ASSERT_EQ(Sh(nft + "add table netdev qsmh && " + nft + "add chain netdev qsmh in '{ type filter hook ingress device " +
                 Veth(h) + " priority 0; policy accept; }' && " + nft +
                 "add rule netdev qsmh in numgen random mod 100 '<' " + std::to_string(percent) +
                 " counter drop"),
              0);
  }
}

long long Dropped() {
  long long n = 0;
  for (const char* h : kHosts) {
    const std::string t = Out("ip netns exec " + Ns(h) + " nft list table netdev qsmh");
    std::smatch m;
    if (std::regex_search(t, m, std::regex("packets ([0-9]+)"))) n += std::stoll(m[1]);
  }
  return n;
}

bool WaitFor(const std::function<bool()>& f, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (f()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

int Reap(pid_t pid, double seconds) {
  int st = 0;
  if (!WaitFor([&] { return ::waitpid(pid, &st, WNOHANG) == pid; }, seconds)) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &st, 0);
    return -1;
  }
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128;
}

#define REQUIRE_LAB(lab)                                    \
  do {                                                      \
    const std::string why = Unavailable();                  \
    if (!why.empty()) GTEST_SKIP() << why;                  \
  } while (0)

// ------------------------------------------------------------------------ without root

TEST(MultiHostConfig, GeneratedXmlIsAcceptedByCyclone) {
  quadsmc::dds::UnicastOptions o;
  o.tag = "qsmh-xml-" + std::to_string(::getpid());
  o.interface_name = "lo";
  o.peers = {"127.0.0.1"};
  const std::string xml = quadsmc::dds::UnicastConfigXml(o);
  EXPECT_NE(xml.find("<NetworkInterface name=\"lo\"/>"), std::string::npos);
  EXPECT_NE(xml.find("<LeaseDuration>1500 ms</LeaseDuration>"), std::string::npos);
  EXPECT_NE(xml.find("<NackDelay>1 ms</NackDelay>"), std::string::npos);
  quadsmc::dds::Participant p(7, xml);
  EXPECT_NE(p.handle(), 0);
  EXPECT_EQ(quadsmc::dds::PortsOf(0, 0).discovery, 7410);
  EXPECT_EQ(quadsmc::dds::PortsOf(0, 13).data, 7437);
  EXPECT_EQ(quadsmc::dds::PortsOf(1, 0).discovery, 7660);
  EXPECT_THROW((void)quadsmc::dds::UnicastConfigXml({}), std::invalid_argument);
}

TEST(MultiHostConfig, LoopbackConfigIsUnchanged) {
  EXPECT_EQ(quadsmc::dds::LoopbackConfigXml("t"),
            "<CycloneDDS xmlns=\"https://cdds.io/config\"><Domain id=\"any\"><General><Interfaces>"
            "<NetworkInterface name=\"lo\"/></Interfaces><AllowMulticast>false</AllowMulticast>"
            "</General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
            "<MaxAutoParticipantIndex>30</MaxAutoParticipantIndex><Peers><Peer "
            "Address=\"127.0.0.1\"/></Peers><Tag>t</Tag><LeaseDuration>2000 ms</LeaseDuration>"
            "</Discovery><Sizing><ReceiveBufferSize>256 KiB</ReceiveBufferSize></Sizing>"
            "<Tracing><Verbosity>warning</Verbosity><OutputFile>stderr</OutputFile>"
            "</Tracing></Domain></CycloneDDS>");
}

/// paper.yaml (`yaml`) with two hosts, sim and sbc (addresses that need not exist), in a file.
std::string TwoHostConfig(const std::string& yaml, const std::string& name) {
  const std::string path = ::testing::TempDir() + "/" + Prefix() + "-" + name + ".yaml";
  std::ofstream(path) << yaml.substr(0, yaml.find("\nhosts: []") + 1)
                      << "hosts: [{name: sim, address: 192.168.50.10, interface: eth0}, "
                         "{name: sbc, address: 192.168.50.20, interface: \"\"}]\n"
                         "placement: {plant: sim, guidance: sim, disturbance: sim, monitor: sim, "
                         "controllers: [{variant: amsmc-ssosm, host: sbc}, {variant: hover, host: sim}]}\n";
  return path;
}

TEST(MultiHostConfig, PrintDdsConfigAndUnknownHost) {
  const std::string path = TwoHostConfig(Read(kPaper), "print");
  const std::string out = Out(kBin + " launch " + path + " --print-dds-config sbc 2>&1");
  EXPECT_NE(out.find("<NetworkInterface address=\"192.168.50.20\"/>"), std::string::npos) << out;
  EXPECT_NE(out.find("<Peer Address=\"192.168.50.10\"/>"), std::string::npos) << out;
  EXPECT_NE(out.find("<MaxAutoParticipantIndex>14</MaxAutoParticipantIndex>"), std::string::npos) << out;
  EXPECT_NE(out.find("accept UDP 7410-7439"), std::string::npos) << out;
  EXPECT_EQ(Sh(kBin + " launch " + path + " --print-dds-config nope >/dev/null 2>&1"), 2);
  EXPECT_EQ(Sh(kBin + " agent --host nope " + path + " >/dev/null 2>&1"), 2);
  EXPECT_EQ(Sh(kBin + " agent --host a " + kPaper + " >/dev/null 2>&1"), 2);  // hosts: []
}

TEST(MultiHostConfig, MulticastDiscoveryOptionAndSecurityInThePrintedConfig) {
  std::string y = Read(kPaper);
  Replace(&y, "\ndds:", "  discovery: unicast", "  discovery: multicast");
  const std::string path = TwoHostConfig(y, "mc");
  const std::string out = Out(kBin + " launch " + path + " --print-dds-config sim 2>&1");
  EXPECT_NE(out.find("<NetworkInterface name=\"eth0\" multicast=\"true\"/>"), std::string::npos) << out;
  EXPECT_NE(out.find("<AllowMulticast>spdp</AllowMulticast>"), std::string::npos) << out;
  EXPECT_EQ(out.find("<Peer "), std::string::npos) << out;
  EXPECT_NE(out.find("<ParticipantIndex>auto</ParticipantIndex>"), std::string::npos) << out;
  EXPECT_NE(out.find("accept UDP 7400-7439"), std::string::npos) << out;
  EXPECT_NE(out.find("multicast discovery: UDP 7400 to 239.255.0.1"), std::string::npos) << out;
  EXPECT_NE(out.find("no DDS Security"), std::string::npos) << out;
  // Cyclone accepts it (on lo, which is not multicast-capable, multicast="true" forces it).
  quadsmc::dds::UnicastOptions o;
  o.tag = "qsmh-mc-" + std::to_string(::getpid());
  o.interface_name = "lo";
  o.multicast_discovery = true;
  quadsmc::dds::Participant p(7, quadsmc::dds::UnicastConfigXml(o));
  EXPECT_NE(p.handle(), 0);
  // Security: an unknown identity and a missing directory are named.
  std::ofstream(path + ".sec.yaml") << Read(path).replace(Read(path).find("  dir: \"\""), 9,
                                                           "  dir: /nonexistent/pki");
  const std::string bad_id = Out(kBin + " launch " + path + ".sec.yaml --print-dds-config sim:root 2>&1");
  EXPECT_NE(bad_id.find("security: no identity 'root'"), std::string::npos) << bad_id;
  const std::string no_pki = Out(kBin + " launch " + path + ".sec.yaml --print-dds-config sim:plant 2>&1");
  EXPECT_NE(no_pki.find("/nonexistent/pki/plant/cert.pem"), std::string::npos) << no_pki;
  EXPECT_NE(no_pki.find("quadsmc security init"), std::string::npos) << no_pki;
  EXPECT_NE(Sh(kBin + " launch " + path + ".sec.yaml --print-dds-config sim:plant >/dev/null 2>&1"), 0);
  // The agents read both from the file: launch refuses overrides of them.
  const std::string set = Out(kBin + " launch " + path + " --host sim --out " + ::testing::TempDir() +
                              "/" + Prefix() + "-x --set dds.discovery=unicast 2>&1; echo rc=$?");
  EXPECT_NE(set.find("--set dds.discovery: across hosts the agents take it from"), std::string::npos) << set;
  EXPECT_NE(set.find("rc=2"), std::string::npos) << set;
}

// ------------------------------------------------------------------------ network namespaces

TEST(Netns, PaperRunsAcrossThreeHostsByteIdenticalToInProcess) {
  REQUIRE_LAB(lab);
  Lab lab;
  ASSERT_TRUE(lab.ok());
  const std::vector<std::string> sets = {"scenario.duration_s=5"};
  std::string log;
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(lab.Launch(lab.dir() + "/out", sets, &log), 0) << log;
  const double launch_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_NE(log.find("started quadsmc-plant on a"), std::string::npos) << log;
  EXPECT_NE(log.find("started quadsmc-controller[amsmc-ssosm] on b"), std::string::npos) << log;
  EXPECT_NE(log.find("started quadsmc-monitor on c"), std::string::npos) << log;
  const std::string dist = Read(lab.dir() + "/out/telemetry.csv");
  const std::string sim = Sim(lab.config(), lab.dir() + "/sim", sets);
  EXPECT_FALSE(dist.empty());
  EXPECT_TRUE(dist == sim) << "telemetry differs from quadsmc sim";
  EXPECT_EQ(lab.Leftovers(), 0);
  const PlantLine across = PlantOf(Read(lab.AgentLog("a")));
  // The loopback figure on this machine, same scenario, the local launcher.
  const std::string loop = Out(kBin + " launch " + kPaper + " --out " + lab.dir() + "/loop" +
                               Lab::SetArgs(sets) + " 2>&1");
  const PlantLine local = PlantOf(loop);
  ASSERT_GT(across.steps, 0);
  ASSERT_GT(local.steps, 0) << loop;
  std::printf("[ wall/step ] across 3 netns: %.1f us (%lld steps in %.3f s; launch %.2f s); "
              "loopback: %.1f us (%.3f s)\n",
              1e6 * across.wall_s / static_cast<double>(across.steps), across.steps, across.wall_s,
              launch_s, 1e6 * local.wall_s / static_cast<double>(local.steps), local.wall_s);
}

TEST(Netns, SecuredPaperRunsAcrossThreeHostsByteIdenticalToInProcess) {
  REQUIRE_LAB(lab);
  std::string pki = ::testing::TempDir();  // "/tmp/": the XML has normalised absolute paths
  while (pki.size() > 1 && pki.back() == '/') pki.pop_back();
  pki += "/" + Prefix() + "-pki";
  Sh("rm -rf " + pki);
  ASSERT_EQ(Sh(kBin + " security init " + pki + " >/dev/null 2>&1"), 0);
  Lab lab("", pki);
  ASSERT_TRUE(lab.ok());
  // Every process authenticates as its role; the per-host config carries its <Security>.
  const std::string xml = Out(kBin + " launch " + lab.config() + " --print-dds-config b:controller 2>&1");
  EXPECT_NE(xml.find("<IdentityCertificate>file:" + pki + "/controller/cert.pem</IdentityCertificate>"),
            std::string::npos) << xml;
  EXPECT_NE(xml.find("<Peer Address=\"10.231.77.1\"/>"), std::string::npos) << xml;
  EXPECT_NE(Out(kBin + " launch " + lab.config() + " --print-dds-config a 2>&1").find(pki + "/tool/cert.pem"),
            std::string::npos);
  const std::vector<std::string> sets = {"scenario.duration_s=5"};
  std::string log;
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(lab.Launch(lab.dir() + "/sec", sets, &log), 0) << log << Read(lab.AgentLog("a"));
  const double launch_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_NE(Read(lab.AgentLog("b")).find("DDS Security: " + pki), std::string::npos);
  EXPECT_TRUE(Read(lab.dir() + "/sec/telemetry.csv") == Sim(lab.config(), lab.dir() + "/sim", sets))
      << "secured telemetry across hosts differs from quadsmc sim";
  EXPECT_EQ(lab.Leftovers(), 0);
  const PlantLine secured = PlantOf(Read(lab.AgentLog("a")));
  // While a secured run goes on, the tool identity sees its processes; a participant of the
  // same domain and tag without <Security> sees none of them.
  const std::string tool_xml = Out(kBin + " launch " + lab.config() + " --tag " + Prefix() +
                                   " --print-dds-config c:tool 2>/dev/null");
  std::string plain_xml = tool_xml;
  const std::size_t s0 = plain_xml.find("<Security>");
  const std::size_t s1 = plain_xml.find("</Security>");
  ASSERT_TRUE(s0 != std::string::npos && s1 != std::string::npos) << tool_xml;
  plain_xml.erase(s0, s1 + std::strlen("</Security>") - s0);
  auto file = [&](const std::string& name, const std::string& text) {
    const std::string path = lab.dir() + "/" + name;
    std::ofstream(path) << text.substr(text.find("<CycloneDDS"));
    return path;
  };
  const std::string with = file("tool.xml", tool_xml);
  const std::string without = file("plain.xml", plain_xml);
  const pid_t run = lab.LaunchAsync(lab.dir() + "/sec2", {"scenario.duration_s=60"});
  ASSERT_TRUE(WaitFor([&] { return lab.LaunchLog().find("launch: step") != std::string::npos; }, 90))
      << lab.LaunchLog();
  auto list = [&](const std::string& cfg, std::string* out) {
    const std::string f = lab.dir() + "/list.out";
    const int rc = Sh("ip netns exec " + Ns("c") + " env CYCLONEDDS_URI=file://" + cfg + " " + kBin +
                      " list --timeout 3 >" + f + " 2>&1");
    *out = Read(f);
    return rc;
  };
  std::string seen;
  EXPECT_EQ(list(with, &seen), 0) << seen;
  EXPECT_NE(seen.find("plant"), std::string::npos) << seen;
  std::string outsider;
  EXPECT_NE(list(without, &outsider), 0) << outsider;
  EXPECT_EQ(outsider.find("controller"), std::string::npos) << outsider;
  ::kill(run, SIGINT);
  EXPECT_EQ(Reap(run, 90), 130) << lab.LaunchLog();
  EXPECT_EQ(lab.Leftovers(), 0);
  ASSERT_GT(secured.steps, 0);
  std::printf("[ secured   ] across 3 netns: %.1f us/step (%lld steps in %.3f s; launch %.2f s)\n",
              1e6 * secured.wall_s / static_cast<double>(secured.steps), secured.steps,
              secured.wall_s, launch_s);
  Sh("rm -rf " + pki);
}

TEST(Netns, MulticastDiscoveryAcrossTheBridgeByteIdenticalToInProcess) {
  REQUIRE_LAB(lab);
  Lab lab("", "", "multicast");
  ASSERT_TRUE(lab.ok());
  const std::string xml = Out(kBin + " launch " + lab.config() + " --print-dds-config a 2>&1");
  ASSERT_EQ(xml.find("<Peer "), std::string::npos) << xml;  // nothing but multicast finds a host
  const std::vector<std::string> sets = {"scenario.duration_s=5"};
  std::string log;
  ASSERT_EQ(lab.Launch(lab.dir() + "/mc", sets, &log), 0) << log << Read(lab.AgentLog("a"));
  EXPECT_NE(log.find("started quadsmc-controller[amsmc-ssosm] on b"), std::string::npos) << log;
  EXPECT_TRUE(Read(lab.dir() + "/mc/telemetry.csv") == Sim(lab.config(), lab.dir() + "/sim", sets))
      << "telemetry with multicast discovery differs from quadsmc sim";
  EXPECT_EQ(lab.Leftovers(), 0);
  const PlantLine p = PlantOf(Read(lab.AgentLog("a")));
  ASSERT_GT(p.steps, 0);
  std::printf("[ multicast ] across 3 netns: %.1f us/step (%lld steps in %.3f s)\n",
              1e6 * p.wall_s / static_cast<double>(p.steps), p.steps, p.wall_s);
}

// dds.isolation: domain across hosts: the generated host configs carry no discovery tag, the run
// meets on the configured domain id alone, and it is still byte-identical to the in-process run.
TEST(Netns, DomainIsolationAcrossThreeHostsByteIdenticalToInProcess) {
  REQUIRE_LAB(lab);
  Lab lab("", "", "", 17);
  ASSERT_TRUE(lab.ok());
  const std::string xml = Out(kBin + " launch " + lab.config() + " --print-dds-config a 2>&1");
  EXPECT_EQ(xml.find("<Tag>"), std::string::npos) << xml;
  EXPECT_NE(xml.find("domain 17"), std::string::npos) << xml;
  const std::vector<std::string> sets = {"scenario.duration_s=5"};
  // `quadsmc record` on host c joins the run through the config, as the health tools do.
  const std::string mcap = lab.dir() + "/dom.mcap";
  const pid_t rec = lab.Start("c", {kBin, "record", "--config", lab.config(), "--host", "c",
                                    "--set", "scenario.duration_s=5", "--out", mcap, "--timeout", "60"},
                              mcap + ".log");
  ASSERT_TRUE(WaitFor([&] { return Read(mcap + ".log").find("record: joined") != std::string::npos; }, 30))
      << Read(mcap + ".log");
  // And `launch --record` across hosts: a recorder of its own on the launcher's host (c).
  std::string log;
  ASSERT_EQ(lab.Launch(lab.dir() + "/dom", sets, &log, 90, " --record"), 0) << log << Read(lab.AgentLog("a"));
  EXPECT_TRUE(Read(lab.dir() + "/dom/telemetry.csv") == Sim(lab.config(), lab.dir() + "/sim", sets))
      << "telemetry in domain isolation differs from quadsmc sim";
  EXPECT_NE(log.find("started quadsmc record pid"), std::string::npos) << log;
  EXPECT_EQ(Reap(rec, 60), 0) << Read(mcap + ".log");
  for (const std::string& file : {mcap, lab.dir() + "/dom/run.mcap"}) {
    const std::string summary = Out(kBin + " inspect " + file + " 2>&1");
    EXPECT_TRUE(std::regex_search(summary, std::regex("quadsmc_PlantState +quadsmc::msg::PlantState +5001 ")))
        << file << ": " << summary << Read(mcap + ".log") << log;
  }
  EXPECT_EQ(lab.Leftovers(), 0);
}

TEST(Netns, FivePercentLossLockstepByteIdenticalRealtimeReportsMisses) {
  REQUIRE_LAB(lab);
  if (Sh("command -v nft >/dev/null") != 0) GTEST_SKIP() << "nft (Debian package nftables) is missing";
  Lab lab;
  ASSERT_TRUE(lab.ok());
  const std::vector<std::string> sets = {"scenario.duration_s=5"};
  std::string log;
  ASSERT_EQ(lab.Launch(lab.dir() + "/clean", sets, &log), 0) << log;
  const PlantLine clean = PlantOf(Read(lab.AgentLog("a")));
  AddLoss(5);
  ASSERT_EQ(lab.Launch(lab.dir() + "/lossy", sets, &log), 0) << log;
  const PlantLine lossy = PlantOf(Read(lab.AgentLog("a")));
  const long long dropped = Dropped();
  EXPECT_GT(dropped, 100);
  EXPECT_TRUE(Read(lab.dir() + "/lossy/telemetry.csv") == Sim(lab.config(), lab.dir() + "/sim", sets))
      << "telemetry under 5 % loss differs from quadsmc sim";
  ASSERT_GT(clean.steps, 0);
  ASSERT_GT(lossy.steps, 0);
  std::printf("[ 5%% loss  ] lockstep %.1f us/step vs %.1f us/step without loss: slowdown %.1fx "
              "(%lld packets dropped)\n",
              1e6 * lossy.wall_s / static_cast<double>(lossy.steps),
              1e6 * clean.wall_s / static_cast<double>(clean.steps), lossy.wall_s / clean.wall_s,
              dropped);
  // Real time: the run completes; late inputs are held and counted as misses. Half speed (2 ms
  // of wall time per step), as the other real-time runs here: at full speed on a loaded machine
  // the held commands after failovers made the paper's law diverge (the plant then stops it).
  // A repair of a lost sample takes far longer than 2 ms, so misses still come.
  const int rc = lab.Launch(lab.dir() + "/rt", {"scenario.duration_s=3", "scenario.mode=realtime",
                                                "scenario.speed_factor=0.5"}, &log);
  EXPECT_TRUE(rc == 0 || rc == 1) << log;
  const std::string summary = Read(lab.dir() + "/rt/summary.json");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(summary, m, std::regex("\"misses\": ([0-9]+)"))) << summary;
  EXPECT_GT(std::stoll(m[1]), 0);
  EXPECT_NE(log.find("misses"), std::string::npos) << log;
  std::printf("[ 5%% loss  ] real time 3 s at half speed: %s misses in 3001 steps\n", m[1].str().c_str());
  EXPECT_EQ(lab.Leftovers(), 0);
}

TEST(Netns, LinkDownTowardsTheActiveControllerFailsOverToTheStandbyOnAnotherHost) {
  REQUIRE_LAB(lab);
  Lab lab;
  ASSERT_TRUE(lab.ok());
  // Real time, 6 s: cut host b (amsmc-ssosm) for 0.7 s once the run is under way.
  // Half speed (2 ms of wall time per step): a loaded machine keeps up; the failover timeout and
  // the cut are wall time as at full speed.
  const pid_t launch = lab.LaunchAsync(lab.dir() + "/fo", {"scenario.duration_s=6", "scenario.mode=realtime",
                                                           "scenario.speed_factor=0.5"});
  ASSERT_TRUE(WaitFor([&] { return lab.LaunchLog().find("launch: step") != std::string::npos; }, 90))
      << lab.LaunchLog();
  ASSERT_EQ(Sh("ip -n " + Ns("b") + " link set " + Veth("b") + " down"), 0);
  // 0.7 s: far above the 50 ms real-time failover timeout, below the 1.5 s participant lease,
  // so after the link is back the Telemetry that was in flight is repaired and logged.
  std::this_thread::sleep_for(std::chrono::milliseconds(700));
  ASSERT_EQ(Sh("ip -n " + Ns("b") + " link set " + Veth("b") + " up"), 0);
  const int rc = Reap(launch, 90);
  const std::string log = lab.LaunchLog();
  EXPECT_TRUE(rc == 0 || rc == 1) << log;  // the hover standby flies the rest: verdict may fail
  EXPECT_TRUE(std::regex_search(log, std::regex("failover amsmc-ssosm -> hover at step [0-9]+ \\(detection [0-9]+ ms\\)")))
      << log;
  EXPECT_NE(Read(lab.AgentLog("a")).find("quadsmc-plant: failover 0 -> 4"), std::string::npos);
  std::ifstream csv(lab.dir() + "/fo/telemetry.csv");
  long long rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 6002);  // header + steps 0..6000
  EXPECT_EQ(lab.Leftovers(), 0);
}

TEST(Netns, LinkDownForGoodTowardsTheActiveControllerLogsEveryStepWithoutItsLastTelemetry) {
  REQUIRE_LAB(lab);
  Lab lab;
  ASSERT_TRUE(lab.ok());
  // Real time, 6 s: cut host b (amsmc-ssosm) for good once the run is under way. The steps the
  // plant held its last command before failing over have no Telemetry (b never saw their
  // PlantState; what it sent last is lost with the link): the monitor logs them without it.
  // A 200 ms failover timeout: a start-up hiccup of the loaded VM (late commands for > 50 ms)
  // must not hand the run to hover before the cut; it would then not be the active one's link.
  // Half speed, as above: under load a full-speed run held so many late commands that the
  // paper's law diverged (the plant then stops it on invalid commands) before the cut.
  const pid_t launch = lab.LaunchAsync(lab.dir() + "/lost", {"scenario.duration_s=6", "scenario.mode=realtime",
                                                             "scenario.speed_factor=0.5",
                                                             "dds.failover_timeout_s=0.2"});
  auto count = [](const std::string& text, const std::string& what) {
    long long n = 0;
    for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
    return n;
  };
  // Under way, with amsmc-ssosm active (every failover to hover so far went back).
  ASSERT_TRUE(WaitFor([&] {
    const std::string l = lab.LaunchLog();
    return l.find("launch: step") != std::string::npos &&
           count(l, "failover amsmc-ssosm -> hover") == count(l, "failover hover -> amsmc-ssosm");
  }, 90)) << lab.LaunchLog();
  ASSERT_EQ(Sh("ip -n " + Ns("b") + " link set " + Veth("b") + " down"), 0);
  const int rc = Reap(launch, 90);
  const std::string log = lab.LaunchLog();
  const std::string monitor_log = Read(lab.AgentLog("c"));
  EXPECT_TRUE(rc == 0 || rc == 1) << log << monitor_log;  // the verdict, not 3
  std::smatch fo;  // the last failover: the one the cut caused
  const std::regex fo_re("failover amsmc-ssosm -> hover at step ([0-9]+) \\(detection ([0-9]+) ms\\)");
  for (std::sregex_iterator it(log.begin(), log.end(), fo_re), end; it != end; ++it) fo = *it;
  EXPECT_FALSE(fo.empty()) << log;
  EXPECT_GT(count(log, "failover amsmc-ssosm -> hover"), count(log, "failover hover -> amsmc-ssosm")) << log;
  EXPECT_TRUE(std::regex_search(log, std::regex("host b \\(10\\.231\\.77\\.2\\) lost: .*the plant fails over")))
      << log;
  // Every step is logged; the rows without Telemetry have nan sliding variables.
  std::ifstream csv(lab.dir() + "/lost/telemetry.csv");
  std::string header;
  std::getline(csv, header);
  long long rows = 0;
  long long without = 0;
  long long first_without = -1;
  long long last_without = -1;
  for (std::string line; std::getline(csv, line);) {
    ++rows;
    std::vector<std::string> f;
    std::istringstream ss(line);
    for (std::string v; std::getline(ss, v, ',');) f.push_back(v);
    ASSERT_EQ(f.size(), 43u) << line;
    if (f[17] == "nan") {  // s2
      ++without;
      if (first_without < 0) first_without = std::stoll(f[0]);
      last_without = std::stoll(f[0]);
      EXPECT_NE(f[2], "nan") << "the plant state is known: " << line;
      EXPECT_NE(f[30], "nan") << "the applied tau1 is known: " << line;
    }
  }
  EXPECT_EQ(rows, 6001);  // steps 0..6000
  EXPECT_GT(without, 0) << "the cut left no step without Telemetry?";
  EXPECT_LT(without, 1000);
  // They are the steps the plant held the lost controller's last command: right before the
  // failover step, which logs hover's Telemetry.
  EXPECT_EQ(last_without - first_without + 1, without);
  if (!fo.empty()) {
    EXPECT_EQ(last_without + 1, std::stoll(fo[1])) << log;
  }
  const std::string summary = Read(lab.dir() + "/lost/summary.json");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(summary, m, std::regex("\"rows_without_telemetry\": ([0-9]+)"))) << summary;
  EXPECT_EQ(std::stoll(m[1]), without);
  EXPECT_NE(monitor_log.find("rows without telemetry: " + std::to_string(without) + " (steps "),
            std::string::npos)
      << monitor_log;
  EXPECT_NE(monitor_log.find("is logged without Telemetry: that of amsmc-ssosm can no longer come"),
            std::string::npos)
      << monitor_log;
  if (!fo.empty()) {
    std::printf("[ link lost ] failover at step %s (detection %s ms); %lld rows without telemetry "
                "from step %lld\n",
                fo[1].str().c_str(), fo[2].str().c_str(), without, first_without);
  }
  EXPECT_EQ(lab.Leftovers(), 0);
}

TEST(Netns, AKilledRoleIsNamedWithItsHostAndCtrlCStopsEveryHost) {
  REQUIRE_LAB(lab);
  Lab lab;
  ASSERT_TRUE(lab.ok());
  const std::vector<std::string> sets = {"scenario.duration_s=60"};
  pid_t launch = lab.LaunchAsync(lab.dir() + "/k", sets);
  ASSERT_TRUE(WaitFor([&] { return lab.LaunchLog().find("launch: step") != std::string::npos; }, 90))
      << lab.LaunchLog();
  std::smatch m;
  std::string log = lab.LaunchLog();
  ASSERT_TRUE(std::regex_search(log, m, std::regex("started quadsmc-plant on a pid ([0-9]+)"))) << log;
  ASSERT_EQ(::kill(std::stoi(m[1]), SIGKILL), 0);  // a process of this test's run (no pid namespace)
  EXPECT_EQ(Reap(launch, 90), 3);
  log = lab.LaunchLog();
  EXPECT_TRUE(std::regex_search(log, std::regex("error: quadsmc-plant on a \\(pid [0-9]+\\) was killed by signal 9")))
      << log;
  EXPECT_EQ(lab.Leftovers(), 0);
  // Ctrl-C: every process on every host stops, exit 130.
  launch = lab.LaunchAsync(lab.dir() + "/i", sets);
  ASSERT_TRUE(WaitFor([&] { return lab.LaunchLog().find("launch: step") != std::string::npos; }, 90))
      << lab.LaunchLog();
  ASSERT_EQ(::kill(launch, SIGINT), 0);
  EXPECT_EQ(Reap(launch, 90), 130) << lab.LaunchLog();
  EXPECT_EQ(lab.Leftovers(), 0);
}

TEST(Netns, AStandbyKilledOnItsHostIsRestartedByItsAgentAndSwappedInAsIfItHadNeverDied) {
  REQUIRE_LAB(lab);
  Lab lab;
  ASSERT_TRUE(lab.ok());
  // Lockstep, 30 s: kill the hover standby on c once the run is under way; c's agent restarts
  // it, it re-syncs by replay, and a live swap to it from host c is checked against the
  // in-process run with that swap scheduled at the announced step (ExpectResyncedSwap).
  const pid_t launch = lab.LaunchAsync(lab.dir() + "/rs", {});
  ASSERT_TRUE(WaitFor([&] { return lab.LaunchLog().find("launch: step") != std::string::npos; }, 90))
      << lab.LaunchLog();
  std::smatch m;
  std::string log = lab.LaunchLog();
  ASSERT_TRUE(std::regex_search(log, m, std::regex("started quadsmc-controller\\[hover\\] on c pid ([0-9]+)"))) << log;
  ASSERT_EQ(::kill(std::stoi(m[1]), SIGKILL), 0);  // a process of this test's run (no pid namespace)
  ASSERT_TRUE(WaitFor([&] {
    const std::string a = Read(lab.AgentLog("c"));
    return a.find("agent: restarted quadsmc-controller[hover]") != std::string::npos &&
           a.find("re-synced by replaying steps 0..") != std::string::npos;
  }, 90)) << Read(lab.AgentLog("c"));
  // The plant takes it on from its first command; until then a request is refused.
  std::string swap;
  int rc = 1;
  for (int attempt = 0; attempt < 20 && rc != 0; ++attempt) {
    const std::string f = lab.dir() + "/swap.out";
    rc = Sh("ip netns exec " + Ns("c") + " " + kBin + " swap hover --config " + lab.config() +
            " --host c --tag " + lab.tag() + " --timeout 30 >" + f + " 2>&1");
    swap = Read(f);
    if (rc != 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_EQ(rc, 0) << swap << lab.LaunchLog();
  ASSERT_TRUE(std::regex_search(swap, m, std::regex("effective at step ([0-9]+)"))) << swap;
  const long long step = std::stoll(m[1]);
  const int launch_rc = Reap(launch, 150);
  log = lab.LaunchLog();
  EXPECT_TRUE(launch_rc == 0 || launch_rc == 1) << log;
  ASSERT_EQ(log.find("failover"), std::string::npos) << "a failover makes the replay inexact: " << log;
  char when[128];
  std::snprintf(when, sizeof when, "variants.schedule=[{t_s: %lld.%03lld, variant: hover}]", step / 1000, step % 1000);
  const std::string dist = Read(lab.dir() + "/rs/telemetry.csv");
  // hover flies the rest: the verdict may fail (exit 1), in sim as in the launch.
  const int sim_rc = Sh(kBin + " sim " + lab.config() + " --out " + lab.dir() + "/rs_sim --no-figures --no-mcap" +
                        Lab::SetArgs({when}) + " >/dev/null 2>&1");
  EXPECT_TRUE(sim_rc == 0 || sim_rc == 1) << sim_rc;
  const std::string sim = Read(lab.dir() + "/rs_sim/telemetry.csv");
  quadsmc::testing::ExpectResyncedSwap(dist, sim, step, 0, 4, Read(lab.AgentLog("c")));
  EXPECT_EQ(lab.Leftovers(), 0);
}

TEST(Netns, SwapToAVariantThatIsNotRunningStartsItOnTheChosenHostThroughItsAgent) {
  REQUIRE_LAB(lab);
  Lab lab;
  ASSERT_TRUE(lab.ok());
  // Lockstep, 30 s, ssosm on b and hover on c: from host c, `swap pid --on b` asks the
  // launcher, whose AgentRequest has b's agent start pid; it re-syncs by replay, the tool waits
  // until its offer is in sync, then swaps. `stop hover` then has c's agent stop hover. The
  // run is replayed by `sim --events-from` byte-identically.
  const pid_t launch = lab.LaunchAsync(lab.dir() + "/od", {});
  ASSERT_TRUE(WaitFor([&] { return lab.LaunchLog().find("launch: step") != std::string::npos; }, 90))
      << lab.LaunchLog();
  const std::string tool = "ip netns exec " + Ns("c") + " " + kBin;
  const std::string join = " --config " + lab.config() + " --host c --tag " + lab.tag() + " --timeout 30";
  const std::string f = lab.dir() + "/od_swap.out";
  const int rc = Sh(tool + " swap pid --on b" + join + " >" + f + " 2>&1");
  const std::string swap = Read(f);
  ASSERT_EQ(rc, 0) << swap << lab.LaunchLog();
  EXPECT_NE(swap.find("starting quadsmc-controller[pid] on b through its agent"), std::string::npos) << swap;
  EXPECT_NE(swap.find("in sync as a standby"), std::string::npos) << swap;
  const int stop_rc = Sh(tool + " stop hover" + join + " >" + f + " 2>&1");
  EXPECT_EQ(stop_rc, 0) << Read(f);
  const int launch_rc = Reap(launch, 150);
  const std::string log = lab.LaunchLog();
  EXPECT_TRUE(launch_rc == 0 || launch_rc == 1) << log;
  EXPECT_NE(Read(lab.AgentLog("b")).find("agent: started quadsmc-controller[pid]"), std::string::npos)
      << Read(lab.AgentLog("b"));
  EXPECT_NE(Read(lab.AgentLog("c")).find("agent: stopping quadsmc-controller[hover]"), std::string::npos)
      << Read(lab.AgentLog("c"));
  ASSERT_EQ(log.find("failover"), std::string::npos) << log;
  const std::string summary = Read(lab.dir() + "/od/summary.json");
  EXPECT_NE(summary.find("\"action\": \"start pid\""), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"action\": \"swap pid\""), std::string::npos) << summary;
  const int sim_rc = Sh(kBin + " sim " + lab.config() + " --out " + lab.dir() + "/od_sim --no-figures --no-mcap" +
                        " --events-from " + lab.dir() + "/od/summary.json >/dev/null 2>&1");
  EXPECT_EQ(sim_rc, launch_rc);
  EXPECT_TRUE(Read(lab.dir() + "/od/telemetry.csv") == Read(lab.dir() + "/od_sim/telemetry.csv"))
      << "the replay's telemetry differs";
  EXPECT_EQ(lab.Leftovers(), 0);
}

TEST(Netns, LinkDownWithoutStandbyNamesTheLostHost) {
  REQUIRE_LAB(lab);
  Lab lab;
  ASSERT_TRUE(lab.ok());
  const pid_t launch = lab.LaunchAsync(
      lab.dir() + "/ns", {"scenario.duration_s=60", "variants.standbys=[]",
                          "placement.controllers=[{variant: amsmc-ssosm, host: b}]"});
  ASSERT_TRUE(WaitFor([&] { return lab.LaunchLog().find("launch: step") != std::string::npos; }, 90))
      << lab.LaunchLog();
  ASSERT_EQ(Sh("ip -n " + Ns("b") + " link set " + Veth("b") + " down"), 0);
  const int rc = Reap(launch, 90);
  const std::string log = lab.LaunchLog();
  EXPECT_EQ(rc, 3) << log;
  EXPECT_NE(log.find("host b (10.231.77.2)"), std::string::npos) << log;
  EXPECT_EQ(lab.Leftovers(), 0) << "processes left in the namespaces";
}


// ------------------------------------------------------------------------ the shipped example

const std::string kExample = std::string(QUADSMC_SOURCE_DIR) + "/configs/multihost-example.yaml";
const std::string kDoc = std::string(QUADSMC_SOURCE_DIR) + "/docs/multihost.md";
const char* const kExampleHosts[] = {"workstation", "board", "laptop"};

TEST(MultiHostConfig, TheShippedExampleLoadsAndPrintsEveryHostsConfigAndFirewall) {
  // The loader accepts it, as it is.
  EXPECT_EQ(Sh(kBin + " sim " + kExample + " --print-config >/dev/null 2>&1"), 0);
  const std::string doc = Read(kDoc);
  for (const char* h : kExampleHosts) {
    const std::string xml = Out(kBin + " launch " + kExample + " --print-dds-config " + h + " 2>&1; echo rc=$?");
    EXPECT_NE(xml.find("rc=0"), std::string::npos) << h << ": " << xml;
    EXPECT_NE(xml.find("Cyclone DDS config of host " + std::string(h)), std::string::npos) << xml;
    for (const char* a : {"192.168.50.10", "192.168.50.20", "192.168.50.30"}) {
      EXPECT_NE(xml.find("<Peer Address=\"" + std::string(a) + "\"/>"), std::string::npos) << xml;
    }
    // The range the tool computes, in the XML's comment and in the nft commands.
    std::smatch m;
    ASSERT_TRUE(std::regex_search(xml, m, std::regex("accept UDP ([0-9]+)-([0-9]+) from the other hosts"))) << xml;
    const std::string range = m[1].str() + "-" + m[2].str();
    EXPECT_EQ(range, "7410-7435") << "workstation has 3 processes: indices 0..12";
    const std::string nft = Out(kBin + " launch " + kExample + " --print-dds-config " + h + " --firewall nft 2>&1");
    EXPECT_NE(nft.find("\nnft add table inet quadsmc\n"), std::string::npos) << nft;
    EXPECT_NE(nft.find("\nnft add chain inet quadsmc input '{ type filter hook input priority 0; policy accept; }'\n"),
              std::string::npos) << nft;
    const std::string rule = "nft add rule inet quadsmc input ip saddr '{ 192.168.50.10, 192.168.50.20, "
                             "192.168.50.30 }' udp dport " + range + " accept";
    EXPECT_NE(nft.find("\n" + rule + "\n"), std::string::npos) << nft;
    // Every line is a comment or an nft command: it can be piped to sh.
    std::istringstream lines(nft);
    for (std::string line; std::getline(lines, line);) {
      EXPECT_TRUE(line.rfind("# ", 0) == 0 || line.rfind("nft ", 0) == 0) << line;
    }
    // The doc shows exactly what the tool prints (one source of truth for the range).
    EXPECT_NE(doc.find(rule), std::string::npos) << "docs/multihost.md lacks: " << rule;
  }
  EXPECT_NE(doc.find("configs/multihost-example.yaml"), std::string::npos);
  EXPECT_EQ(doc.find("configs/field.yaml"), std::string::npos);
  EXPECT_NE(doc.find("--print-dds-config board --firewall nft"), std::string::npos);
  EXPECT_NE(doc.find("quadsmc swap hover --config configs/multihost-example.yaml"), std::string::npos);
  EXPECT_NE(Read(std::string(QUADSMC_SOURCE_DIR) + "/README.md").find("./quadsmc build"), std::string::npos);
  // Multicast discovery: the range starts at 7400, and IGMP is accepted.
  const std::string mc = Out(kBin + " launch " + kExample + " --set dds.discovery=multicast --print-dds-config laptop "
                             "--firewall nft 2>&1");
  EXPECT_NE(mc.find("udp dport 7400-7435 accept\n"), std::string::npos) << mc;
  EXPECT_NE(mc.find("ip protocol igmp accept\n"), std::string::npos) << mc;
  // Bad options are named, exit 2.
  const std::string bad = Out(kBin + " launch " + kExample + " --print-dds-config board --firewall pf 2>&1; echo rc=$?");
  EXPECT_NE(bad.find("--firewall pf: unknown firewall (known: nft)"), std::string::npos) << bad;
  EXPECT_NE(bad.find("rc=2"), std::string::npos) << bad;
  const std::string lone = Out(kBin + " launch " + kExample + " --firewall nft 2>&1; echo rc=$?");
  EXPECT_NE(lone.find("--firewall needs --print-dds-config HOST"), std::string::npos) << lone;
  EXPECT_NE(lone.find("rc=2"), std::string::npos) << lone;
}

TEST(MultiHostConfig, ToolsAndAgentNameTheHostThatIsNotThisMachine) {
  // None of the example's addresses is on this machine (192.168.50.0/24 is not configured
  // here; skip where it is).
  if (Sh("ip -4 addr | grep -q '192\\.168\\.50\\.'") == 0) GTEST_SKIP() << "192.168.50.x is local here";
  const std::string agent = Out(kBin + " agent --host board " + kExample + " 2>&1; echo rc=$?");
  EXPECT_NE(agent.find("agent: error: --host board: address 192.168.50.20 of host board is not on this machine"),
            std::string::npos) << agent;
  EXPECT_NE(agent.find("this machine has none of the configured hosts' addresses"), std::string::npos) << agent;
  EXPECT_NE(agent.find("rc=2"), std::string::npos) << agent;
  for (const std::string verb : {"status", "list", "doctor", "top --iterations 1", "echo Status", "hz Status"}) {
    const std::string out = Out(kBin + " " + verb + " --config " + kExample + " --timeout 1 2>&1; echo rc=$?");
    EXPECT_NE(out.find("this machine has none of the addresses of its hosts"), std::string::npos) << verb << ": " << out;
    EXPECT_NE(out.find("run the tool on a host of the run, or fix the addresses in hosts:"), std::string::npos)
        << out;
    EXPECT_NE(out.find("rc=2"), std::string::npos) << out;
  }
  const std::string host = Out(kBin + " status --config " + kExample + " --host laptop --timeout 1 2>&1; echo rc=$?");
  EXPECT_NE(host.find("--host laptop: address 192.168.50.30 of host laptop is not on this machine"), std::string::npos)
      << host;
  EXPECT_NE(host.find("rc=2"), std::string::npos) << host;
  const std::string unknown = Out(kBin + " status --config " + kExample + " --host nope 2>&1; echo rc=$?");
  EXPECT_NE(unknown.find("--host nope: no such host in " + kExample + " (hosts: workstation, board, laptop)"),
            std::string::npos) << unknown;
  const std::string alone = Out(kBin + " status --host board 2>&1; echo rc=$?");
  EXPECT_NE(alone.find("--host needs --config FILE"), std::string::npos) << alone;
  EXPECT_NE(alone.find("rc=2"), std::string::npos) << alone;
  const std::string swap = Out(kBin + " swap hover --config " + kExample + " --host board 2>&1; echo rc=$?");
  EXPECT_NE(swap.find("--host board: address 192.168.50.20 of host board is not on this machine"), std::string::npos)
      << swap;
  EXPECT_NE(swap.find("rc=2"), std::string::npos) << swap;
  // The launcher: by address, or an unknown / non-local --host.
  const std::string none = Out(kBin + " launch " + kExample + " --out " + ::testing::TempDir() + "/" + Prefix() +
                               "-none 2>&1; echo rc=$?");
  EXPECT_NE(none.find("this machine is none of the hosts of " + kExample), std::string::npos) << none;
  EXPECT_NE(none.find("rc=2"), std::string::npos) << none;
  const std::string nope = Out(kBin + " launch " + kExample + " --host nope --out " + ::testing::TempDir() + "/" +
                               Prefix() + "-none 2>&1; echo rc=$?");
  EXPECT_NE(nope.find("--host nope: no such host in " + kExample + " (hosts: workstation, board, laptop)"),
            std::string::npos) << nope;
  const std::string far = Out(kBin + " launch " + kExample + " --host board --out " + ::testing::TempDir() + "/" +
                              Prefix() + "-none 2>&1; echo rc=$?");
  EXPECT_NE(far.find("launch: error: --host board: address 192.168.50.20 of host board is not on this machine"),
            std::string::npos) << far;
  EXPECT_NE(far.find("rc=2"), std::string::npos) << far;
  // A local config keeps --tag: --host makes no sense there.
  const std::string local = Out(kBin + " swap hover --config " + kPaper + " --host board 2>&1; echo rc=$?");
  EXPECT_NE(local.find("has hosts: [] (a local run: use --tag T)"), std::string::npos) << local;
  // The hint of a tool that looked by --tag names the option of a multi-host run too.
  const std::string tag = Out(kBin + " swap hover --tag qsmh-none-" + std::to_string(::getpid()) +
                              " --timeout 0.5 2>&1; echo rc=$?");
  EXPECT_NE(tag.find("no plant found within 0.5 s (--tag qsmh-none-"), std::string::npos) << tag;
  EXPECT_NE(tag.find("a multi-host run (hosts: in its config) is found with --config FILE [--host NAME]"),
            std::string::npos) << tag;
  EXPECT_NE(tag.find("rc=3"), std::string::npos) << tag;
}

TEST(MultiHostConfig, OfTwoAgentsForOneHostTheYoungerGivesWay) {
  using quadsmc::launch::AgentGivesWay;
  using quadsmc::launch::AgentToken;
  // While it listens before its first heartbeat, an agent gives way to any other.
  EXPECT_TRUE(AgentGivesWay(100, 7, AgentToken(200, 9), true));
  // Both beat: the later start gives way; at the same time the higher pid.
  EXPECT_TRUE(AgentGivesWay(200, 9, AgentToken(100, 7), false));
  EXPECT_FALSE(AgentGivesWay(100, 7, AgentToken(200, 9), false));
  EXPECT_TRUE(AgentGivesWay(100, 9, AgentToken(100, 7), false));
  EXPECT_FALSE(AgentGivesWay(100, 7, AgentToken(100, 9), false));
  // A heartbeat without a token (an agent of an older version) was there first.
  EXPECT_TRUE(AgentGivesWay(100, 7, "", false));
  EXPECT_EQ(AgentToken(123456789012345678LL, 42), "agent since 123456789012345678 pid 42");
}

/// docs/multihost.md, step by step, with the shipped example: its addresses are the lab's
/// (workstation = namespace a, board = b, laptop = c), everything else as shipped.
TEST(Netns, FollowsTheMultiHostDocWithTheShippedExample) {
  REQUIRE_LAB(lab);
  if (Sh("command -v nft >/dev/null") != 0) GTEST_SKIP() << "nft (Debian package nftables) is missing";
  std::string y = Read(kExample);
  for (const auto& [from, to] : {std::make_pair("192.168.50.10", "10.231.77.1"),
                                 std::make_pair("192.168.50.20", "10.231.77.2"),
                                 std::make_pair("192.168.50.30", "10.231.77.3")}) {
    Replace(&y, "\nhosts:", from, to);
  }
  Lab lab(Lab::Bare{}, y);
  ASSERT_TRUE(lab.ok());
  const std::string cfg = lab.config();
  const char* const ns_of[] = {"a", "b", "c"};
  // 2. The firewall: the printed commands, run as printed (twice: they are idempotent), then a
  // drop policy on that chain, so that nothing but what they accept gets through.
  for (int i = 0; i < 3; ++i) {
    const std::string h = kExampleHosts[i];
    const std::string nft = "ip netns exec " + Ns(ns_of[i]) + " ";
    for (int round = 0; round < 2; ++round) {
      ASSERT_EQ(Sh(nft + "sh -c '" + kBin + " launch " + cfg + " --print-dds-config " + h +
                   " --firewall nft | sh -e' >/dev/null 2>&1"),
                0) << h;
    }
    ASSERT_EQ(Sh(nft + "nft chain inet quadsmc input '{ policy drop; }'"), 0);
    const std::string rules = Out(nft + "nft list chain inet quadsmc input");
    EXPECT_NE(rules.find("policy drop"), std::string::npos) << rules;
    EXPECT_NE(rules.find("udp dport 7410-7435 accept"), std::string::npos) << rules;
    EXPECT_EQ(rules.find("udp dport"), rules.rfind("udp dport")) << "one rule: " << rules;
  }
  // 3. An agent on each machine, exactly as the doc writes it (the default tag: the
  // namespaces are a network of their own).
  for (int i = 0; i < 3; ++i) {
    lab.Start(ns_of[i], {kBin, "agent", "--host", kExampleHosts[i], cfg}, lab.AgentLog(ns_of[i]));
  }
  // 4. launch on the laptop (the monitor's host).
  const std::string out = lab.dir() + "/field";
  const std::string launch_log = lab.dir() + "/launch.log";
  // Real time at half speed, 10 s (20 s of wall time): long enough for the tools below on a
  // loaded machine.
  const std::string sets = " --set scenario.duration_s=10 --set scenario.mode=realtime --set scenario.speed_factor=0.5";
  const pid_t launch = lab.Start("c", {kBin, "launch", cfg, "--out", out, "--set", "scenario.duration_s=10",
                                       "--set", "scenario.mode=realtime", "--set", "scenario.speed_factor=0.5"},
                                 launch_log);
  ASSERT_TRUE(WaitFor([&] { return Read(launch_log).find("launch: step") != std::string::npos; }, 90))
      << Read(launch_log) << Read(lab.AgentLog("a"));
  std::string log = Read(launch_log);
  EXPECT_NE(log.find("launch: watch it from any host of the run: quadsmc status --config " + cfg), std::string::npos)
      << log;
  EXPECT_NE(log.find("swap: quadsmc swap VARIANT --config " + cfg), std::string::npos) << log;
  // The tools via --config, on other hosts: status on the workstation, list on the board.
  auto tool = [&](const std::string& ns, const std::string& args, std::string* text) {
    const std::string f = lab.dir() + "/tool.out";
    const int rc = Sh("ip netns exec " + Ns(ns) + " " + kBin + " " + args + " >" + f + " 2>&1");
    *text = Read(f);
    return rc;
  };
  std::string status;
  const int status_rc = tool("a", "status --config " + cfg + sets + " --timeout 30", &status);
  EXPECT_TRUE(status_rc == 0 || status_rc == 1) << status;  // real time on a busy VM: WARN is fair
  EXPECT_NE(status.find("multi-host run (--config " + cfg + ": host workstation)"), std::string::npos) << status;
  EXPECT_NE(status.find("controller[amsmc-ssosm*]"), std::string::npos) << status;
  EXPECT_NE(status.find("controller amsmc-ssosm (pid"), std::string::npos) << status;
  EXPECT_NE(status.find("realtime  step"), std::string::npos) << "the --set overrides apply: " << status;
  EXPECT_TRUE(std::regex_search(status, std::regex("agent for host board \\([^)]*running 1 process")))
      << status;
  std::string list;
  EXPECT_EQ(tool("b", "list --config " + cfg + " --timeout 30", &list), 0) << list;
  EXPECT_NE(list.find("amsmc-ssosm*"), std::string::npos) << list;
  EXPECT_TRUE(std::regex_search(list, std::regex("agent .* agent for host laptop, running [0-9]+ process")))
      << list;
  std::printf("[ status --config, on the workstation ]\n%s[ list --config, on the board ]\n%s", status.c_str(),
              list.c_str());
  std::string swap;
  EXPECT_EQ(tool("c", "swap hover --config " + cfg + " --timeout 60", &swap), 0) << swap;
  EXPECT_NE(swap.find("swap: done: amsmc-ssosm -> hover"), std::string::npos) << swap;
  // The launcher reports the verdict and where the outputs are, and exits with the verdict.
  const int rc = Reap(launch, 120);
  log = Read(launch_log);
  const std::string summary = Read(out + "/summary.json");
  ASSERT_TRUE(rc == 0 || rc == 1) << log << Read(lab.AgentLog("c"));
  // summary.json is indented: "verdict": {\n    "pass": true (the realtime run may pass or fail)
  const bool pass = std::regex_search(summary, std::regex("\"verdict\": \\{\\s*\"pass\": true"));
  EXPECT_EQ(rc, pass ? 0 : 1) << summary;
  EXPECT_NE(log.find(std::string("verdict: ") + (pass ? "PASS" : "FAIL") +
                     " (judged by quadsmc-monitor on host laptop, 10.231.77.3"),
            std::string::npos) << log;
  std::string real = Out("realpath " + out);  // the launcher prints --out made absolute
  while (!real.empty() && real.back() == '\n') real.pop_back();
  EXPECT_NE(log.find("telemetry: " + real + "/telemetry.csv (on host laptop)"), std::string::npos) << log;
  EXPECT_NE(log.find("summary: " + real + "/summary.json (on host laptop)"), std::string::npos) << log;
  EXPECT_NE(log.find("exit " + std::to_string(rc) + " (the verdict)"), std::string::npos) << log;
  EXPECT_NE(log.find("stepping rate"), std::string::npos) << log;
  EXPECT_EQ(lab.Leftovers(), 0) << "the three agents run on, nothing else";
}

TEST(Netns, AnAgentWhoseHostIsNotThisMachineIsRefused) {
  REQUIRE_LAB(lab);
  Lab lab;
  ASSERT_TRUE(lab.ok());
  auto agent_in_a = [&](const std::string& host, std::string* text) {
    const std::string f = lab.dir() + "/wrong.out";
    const int rc = Sh("ip netns exec " + Ns("a") + " timeout 60 " + kBin + " agent --host " + host + " " +
                      lab.config() + " --tag " + Prefix() + "-wrong >" + f + " 2>&1");
    *text = Read(f);
    return rc;
  };
  std::string out;
  // Host c has interface "": its address is not in namespace a.
  EXPECT_EQ(agent_in_a("c", &out), 2) << out;
  EXPECT_NE(out.find("agent: error: --host c: address 10.231.77.3 of host c is not on this machine "
                     "(its IPv4 addresses: "), std::string::npos) << out;
  EXPECT_NE(out.find("this machine has the address of host a (10.231.77.1 on " + Veth("a") + ")"),
            std::string::npos) << out;
  // Host b names its interface, which namespace a does not have.
  EXPECT_EQ(agent_in_a("b", &out), 2) << out;
  EXPECT_NE(out.find("interface " + Veth("b") + " of host b is not on this machine"), std::string::npos) << out;
  EXPECT_NE(out.find("this machine has the address of host a"), std::string::npos) << out;
  EXPECT_EQ(out.find("dds_create_domain"), std::string::npos) << out;
  // The three agents of the lab, idle: `list --config` (run's tag) finds them between runs.
  for (const char* h : kHosts) {
    ASSERT_TRUE(WaitFor([&] { return Read(lab.AgentLog(h)).find("agent: host " + std::string(h) + " ") !=
                                     std::string::npos; }, 60)) << Read(lab.AgentLog(h));
  }
  const std::string f = lab.dir() + "/idle.out";
  const auto t_list = std::chrono::steady_clock::now();
  const int rc = Sh("ip netns exec " + Ns("c") + " " + kBin + " list --config " + lab.config() + " --tag " +
                    Prefix() + " --timeout 30 >" + f + " 2>&1");
  const std::string idle = Read(f);
  std::printf("[ list idle ] %.2f s\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - t_list).count());
  EXPECT_EQ(rc, 0) << idle;
  for (const char* h : kHosts) {
    EXPECT_NE(idle.find("agent for host " + std::string(h) + ", idle"), std::string::npos) << idle;
  }
}

TEST(Netns, ASecondAgentForTheSameHostIsRefused) {
  REQUIRE_LAB(lab);
  Lab lab;
  ASSERT_TRUE(lab.ok());
  ASSERT_TRUE(WaitFor([&] { return Read(lab.AgentLog("a")).find("agent: host a ") != std::string::npos; }, 60))
      << Read(lab.AgentLog("a"));
  const std::string f = lab.dir() + "/second.out";
  const int rc = Sh("ip netns exec " + Ns("a") + " timeout 60 " + kBin + " agent --host a " + lab.config() +
                    " --tag " + Prefix() + " >" + f + " 2>&1");
  const std::string out = Read(f);
  EXPECT_EQ(rc, 2) << out;
  EXPECT_NE(out.find("agent: error: another agent already serves host a on domain 0 with tag " + Prefix() +
                     " (pid "), std::string::npos) << out;
  EXPECT_NE(out.find("one agent per host"), std::string::npos) << out;
  // The first one serves on: a run goes through with one plant.
  std::string log;
  EXPECT_EQ(lab.Launch(lab.dir() + "/one", {"scenario.duration_s=2"}, &log), 0) << log;
  EXPECT_EQ(Read(lab.AgentLog("a")).find("gives way"), std::string::npos);
  // Two agents for one host started together (another tag: a run of its own): one of them
  // gives way (exit 2) — the later one while it still listens for a first one, or, when
  // neither heard the other in time, the younger one once both beat — and the other serves on.
  const std::string twin_tag = Prefix() + "-twin";
  pid_t twins[2];
  for (int i = 0; i < 2; ++i) {
    twins[i] = SpawnLogged({"ip", "netns", "exec", Ns("a"), kBin, "agent", "--host", "a", lab.config(), "--tag",
                            twin_tag},
                           lab.dir() + "/twin" + std::to_string(i) + ".log");
  }
  int st = 0;
  int exited = -1;
  ASSERT_TRUE(WaitFor([&] {
    for (int i = 0; i < 2; ++i) {
      if (::waitpid(twins[i], &st, WNOHANG) == twins[i]) {
        exited = i;
        return true;
      }
    }
    return false;
  }, 60)) << "neither of two agents for host a gave way";
  const std::string loser = Read(lab.dir() + "/twin" + std::to_string(exited) + ".log");
  const std::string winner = Read(lab.dir() + "/twin" + std::to_string(1 - exited) + ".log");
  EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 2) << loser;
  EXPECT_NE(loser.find("another agent already serves host a"), std::string::npos) << loser;
  EXPECT_TRUE(WaitFor([&] { return Read(lab.dir() + "/twin" + std::to_string(1 - exited) + ".log")
                                       .find("agent: host a ") != std::string::npos; }, 30))
      << winner;
  EXPECT_EQ(::waitpid(twins[1 - exited], &st, WNOHANG), 0) << "the other agent serves on";
  ::kill(twins[1 - exited], SIGTERM);
  EXPECT_EQ(Reap(twins[1 - exited], 30), 0);
}

}  // namespace
