// quadsmc agent: starts and stops this host's quadsmc processes for multi-host launchers
// (docs/multihost.md; protocol: AgentRequest / AgentReport in idl/quadsmc/msg.idl).
#include "quadsmc/launch/agent.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>
#include <vector>

#include "quadsmc/launch/multihost.hpp"
#include "quadsmc/launch/subprocess.hpp"
#include "quadsmc/launch/supervisor.hpp"
#include "quadsmc/controller/variants.hpp"
#include "quadsmc/msg/codec.hpp"
#include "quadsmc/msg/topics.hpp"
#include "quadsmc/dds/waitset.hpp"
#include "quadsmc/liveness.hpp"
#include "quadsmc/runtime/node.hpp"

namespace quadsmc::launch {
namespace {

using Clock = std::chrono::steady_clock;

/// A file in /tmp holding `text`, removed again on destruction (the generated Cyclone configs).
class TempFile {
 public:
  TempFile(const std::string& text, const std::string& suffix) {
    std::string templ = "/tmp/quadsmc-agent-XXXXXX" + suffix + ".xml";
    std::vector<char> path(templ.begin(), templ.end());
    path.push_back('\0');
    const int fd = ::mkstemps(path.data(), static_cast<int>(suffix.size() + 4));
    if (fd < 0) throw std::runtime_error("agent: cannot create a temporary file in /tmp");
    path_ = path.data();
    const std::string line = text + "\n";
    const bool ok = ::write(fd, line.data(), line.size()) == static_cast<ssize_t>(line.size());
    ::close(fd);
    if (!ok) {
      ::unlink(path_.c_str());
      throw std::runtime_error("agent: cannot write " + path_);
    }
  }
  ~TempFile() {
    if (!path_.empty()) ::unlink(path_.c_str());
  }
  TempFile(TempFile&& o) noexcept : path_(std::move(o.path_)) { o.path_.clear(); }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  TempFile& operator=(TempFile&&) = delete;
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  std::string path_;
};

struct Proc {
  std::int64_t run_id;
  int proc;
  std::string name;
  Subprocess child;
  Clock::time_point kill_at{Clock::time_point::max()};  // SIGKILL after a SIGTERM's grace
  std::int32_t role{-1};
  std::string exe;                 // supervision: how to start it again
  std::vector<std::string> argv;
  int restarts{0};
  Clock::time_point restart_at{Clock::time_point::max()};  // a pending restart
  std::string cause;
};

constexpr double kLauncherSilentS = 3.0;  // a run's launcher keep-alives are 4 Hz

double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

}  // namespace

std::string AgentToken(long long started_ns, int pid) {
  return "agent since " + std::to_string(started_ns) + " pid " + std::to_string(pid);
}

bool AgentGivesWay(long long started_ns, int pid, const std::string& theirs, bool probing) {
  if (probing) return true;
  long long since = 0;
  int other = 0;
  if (std::sscanf(theirs.c_str(), "agent since %lld pid %d", &since, &other) != 2) {
    return true;  // an agent without the token: it was there first
  }
  return since < started_ns || (since == started_ns && other < pid);
}

int RunAgent(const AgentArgs& a) {
  const config::Scenario sc = config::LoadScenario(a.config);
  if (sc.hosts.empty()) {
    std::fprintf(stderr, "agent: error: %s has hosts: [] (a single-machine config): use quadsmc launch\n",
                 a.config.c_str());
    return 2;
  }
  const std::string tag = a.tag.empty() ? kMultiHostTag : a.tag;
  // ConfigError for an unknown host; with security.dir the agent authenticates as `tool`.
  const std::string xml = HostDdsConfigXml(sc, a.host, tag, "tool");
  // The wrong --host would start that host's processes here, beside the right ones.
  if (const std::string why = HostNotHereReason(sc, a.host); !why.empty()) {
    std::fprintf(stderr, "agent: error: --host %s: %s\n", a.host.c_str(), why.c_str());
    return 2;
  }
  // The generated config, for the processes this agent starts (--dds-config FILE): one file
  // for every role, or, with security.dir, one per role carrying that role's identity.
  std::vector<TempFile> files;
  std::map<std::int32_t, std::string> dds_file;  // role -> file
  for (const std::int32_t role : {runtime::kPlant, runtime::kGuidance, runtime::kDisturbance,
                                  runtime::kController, runtime::kMonitor}) {
    if (!sc.security.dir.empty()) {
      files.emplace_back(HostDdsConfigXml(sc, a.host, tag, runtime::RoleName(role)),
                         std::string("-") + runtime::RoleName(role));
    } else if (files.empty()) {
      files.emplace_back(HostDdsConfigXml(sc, a.host, tag), "");
    }
    dds_file[role] = files.back().path();
  }

  const std::string bin = ExecutableDir();
  dds::InstallSignalHandlers();
  dds::Participant participant(static_cast<std::uint32_t>(sc.dds.domain), xml);
  dds::Topic<quadsmc_msg_AgentRequest> req_topic(participant);
  dds::Topic<quadsmc_msg_AgentReport> rep_topic(participant);
  dds::Reader<quadsmc_msg_AgentRequest> requests(participant, req_topic, runtime::Bus::DataQos());
  dds::Writer<quadsmc_msg_AgentReport> reports(participant, rep_topic, runtime::Bus::DataQos());
  // The other agents' heartbeats: one agent per host and tag. A new agent listens for a
  // heartbeat of its host before it announces itself; two that started together both hear the
  // other afterwards, and the younger one (later start, then higher pid) gives way.
  dds::Reader<quadsmc_msg_AgentReport> others(participant, rep_topic, runtime::Bus::DataQos());
  const long long started_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                   std::chrono::system_clock::now().time_since_epoch()).count();
  const std::string token = AgentToken(started_ns, static_cast<int>(::getpid()));
  std::vector<quadsmc_msg_AgentReport> other_buf;
  std::set<std::string> yielding;  // younger rivals already named (they exit on our heartbeat)
  // A heartbeat of another agent for this host: its description, if this agent must give way.
  auto rival = [&](bool probing) -> std::string {
    other_buf.clear();
    others.Take(&other_buf, 64);
    for (const quadsmc_msg_AgentReport& r : other_buf) {
      if (r.kind != 0 || msg::GetText(r.host) != a.host) continue;
      const std::string theirs = msg::GetText(r.detail);
      if (theirs == token) continue;  // this agent's own heartbeat
      if (!AgentGivesWay(started_ns, static_cast<int>(::getpid()), theirs, probing)) {
        if (yielding.insert(theirs).second) {
          std::fprintf(stderr, "agent: another agent for host %s appeared (pid %d); it gives way to this one\n",
                       a.host.c_str(), r.pid);
        }
        continue;
      }
      return "another agent already serves host " + a.host + " on domain " + std::to_string(sc.dds.domain) +
             " with tag " + tag + " (pid " + std::to_string(r.pid) +
             (r.running > 0 ? ", running " + std::to_string(r.running) + " process(es)" : std::string()) +
             "): one agent per host; stop that one first, or check --host";
    }
    return "";
  };
  {
    const auto probe_end = Clock::now() + std::chrono::duration<double>(liveness::kLostAfterS);
    while (Clock::now() < probe_end && !dds::ShutdownRequested()) {
      if (const std::string why = rival(true); !why.empty()) {
        std::fprintf(stderr, "agent: error: %s\n", why.c_str());
        return 2;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  std::fprintf(stderr,
               "agent: host %s (%s) pid %d tag %s config %s hash %s; DDS config %s%s; "
               "participant indices 0..%d%s\n",
               a.host.c_str(), sc.HostNamed(a.host)->address.c_str(), static_cast<int>(::getpid()),
               tag.c_str(), a.config.c_str(), sc.config_hash.c_str(), files.front().path().c_str(),
               files.size() > 1 ? " (and one per role)" : "", MaxParticipantIndexOf(sc),
               sc.security.dir.empty() ? "" : ("; DDS Security: " + sc.security.dir).c_str());

  std::vector<Proc> procs;
  std::map<std::int64_t, Clock::time_point> runs;  // run -> last request seen
  auto report = [&](std::int64_t run, int kind, int proc, int pid, int status,
                    const std::string& detail) {
    quadsmc_msg_AgentReport r{};
    r.run_id = run;
    r.kind = kind;
    r.proc = proc;
    r.pid = pid;
    r.wait_status = status;
    int running = 0;
    for (const Proc& p : procs) running += p.child.alive() ? 1 : 0;
    r.running = running;
    msg::SetText(r.host, a.host);
    msg::SetText(r.config_hash, sc.config_hash);
    msg::SetText(r.detail, kind == 0 ? token : detail);
    try {
      reports.Write(r);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "agent: report not sent: %s\n", e.what());
    }
  };
  auto stop_run = [&](std::int64_t run, const char* why) {
    int n = 0;
    for (Proc& p : procs) {
      if (p.child.alive() && p.run_id == run && p.kill_at == Clock::time_point::max()) {
        p.child.Signal(SIGTERM);
        p.kill_at = Clock::now() + std::chrono::milliseconds(1500);
        ++n;
      }
    }
    if (n > 0) std::fprintf(stderr, "agent: stopping %d process(es) of run %llx: %s\n", n,
                            static_cast<unsigned long long>(run), why);
  };
  auto start = [&](const quadsmc_msg_AgentRequest& r) {
    const std::string exe = std::string("quadsmc-") + runtime::RoleName(r.role);
    if (dds_file.count(r.role) == 0) {
      report(r.run_id, 3, r.proc, -1, 0, "unknown role " + std::to_string(r.role));
      return;
    }
    std::vector<std::string> argv = {exe, a.config, "--dds-config", dds_file.at(r.role)};
    std::string name = exe;
    if (r.role == runtime::kController) {
      const auto kind = controller::VariantFromId(r.variant);
      if (!kind) {
        report(r.run_id, 3, r.proc, -1, 0, "unknown variant id " + std::to_string(r.variant));
        return;
      }
      argv.push_back("--variant");
      argv.push_back(sc.NameOf(*kind));
      name += "[" + sc.NameOf(*kind) + "]";
    }
    std::istringstream sets(msg::GetText(r.sets));
    for (std::string s; std::getline(sets, s);) {
      if (s.empty()) continue;
      if (s.rfind("@recorders ", 0) == 0) {  // launch --record: a node option, not an override
        argv.push_back("--recorders");
        argv.push_back(s.substr(11));
        continue;
      }
      if (s.rfind("@replay-swaps ", 0) == 0) {  // a controller started during the run
        argv.push_back("--replay-swaps");
        argv.push_back(s.substr(14));
        continue;
      }
      argv.push_back("--set");
      argv.push_back(s);
    }
    if (r.role == runtime::kMonitor) {
      argv.push_back("--out");
      argv.push_back(msg::GetText(r.out_dir));
    }
    if (r.role < runtime::kPlant || r.role > runtime::kMonitor) {
      report(r.run_id, 3, r.proc, -1, 0, "unknown role " + std::to_string(r.role));
      return;
    }
    try {
      const Subprocess child = Subprocess::Start(bin + "/" + exe, argv);
      const pid_t pid = child.pid();
      procs.push_back({r.run_id, r.proc, name, child, Clock::time_point::max(), r.role, bin + "/" + exe,
                       argv, 0, Clock::time_point::max(), ""});
      std::fprintf(stderr, "agent: started %s pid %d (run %llx)\n", name.c_str(),
                   static_cast<int>(pid), static_cast<unsigned long long>(r.run_id));
      report(r.run_id, 1, r.proc, static_cast<int>(pid), 0, name);
    } catch (const std::exception& e) {
      report(r.run_id, 3, r.proc, -1, 0, e.what());
    }
  };

  std::vector<quadsmc_msg_AgentRequest> buf;
  auto last_beat = Clock::now() - std::chrono::seconds(1);
  while (!dds::ShutdownRequested()) {
    requests.Take(&buf, 16);
    for (const quadsmc_msg_AgentRequest& r : buf) {
      const std::string to = msg::GetText(r.host);
      if (to != a.host && to != "*") continue;
      runs[r.run_id] = Clock::now();
      if (r.kind == 1) start(r);
      if (r.kind == 2) stop_run(r.run_id, "the launcher asked");
      if (r.kind == 3) {  // stop one process (`quadsmc stop VARIANT`): not restarted
        for (Proc& p : procs) {
          if (p.run_id != r.run_id || p.proc != r.proc || !p.child.alive() ||
              p.kill_at != Clock::time_point::max()) {
            continue;
          }
          p.child.Signal(SIGTERM);
          p.kill_at = Clock::now() + std::chrono::milliseconds(1500);
          std::fprintf(stderr, "agent: stopping %s (pid %d): the launcher asked (quadsmc stop)\n",
                       p.name.c_str(), static_cast<int>(p.child.pid()));
        }
      }
    }
    for (auto it = runs.begin(); it != runs.end();) {
      if (Since(it->second) > kLauncherSilentS) {
        stop_run(it->first, "its launcher is silent (keep-alive lost)");
        it = runs.erase(it);
      } else {
        ++it;
      }
    }
    const config::SupervisionBlock& sup = sc.supervision;
    for (Proc& p : procs) {
      // Supervision (docs/faults.md): a controller of a live run that died is restarted after
      // its back-off; it rejoins as a standby. The launcher hears "exited", then "started".
      if (p.restart_at != Clock::time_point::max() && Clock::now() >= p.restart_at) {
        p.restart_at = Clock::time_point::max();
        if (runs.count(p.run_id) == 0 || p.kill_at != Clock::time_point::max()) continue;
        ++p.restarts;
        ::setenv("QUADSMC_RESTART_NOTE", RestartNote(p.restarts, sup, p.cause).c_str(), 1);
        try {
          p.child = Subprocess::Start(p.exe, p.argv);
          std::fprintf(stderr, "agent: restarted %s as pid %d (restart %d/%d, %s; %s)\n", p.name.c_str(),
                       static_cast<int>(p.child.pid()), p.restarts, sup.restart_limit, p.cause.c_str(),
                       UtcNow().c_str());
          report(p.run_id, 1, p.proc, static_cast<int>(p.child.pid()), 0, p.name);
        } catch (const std::exception& e) {
          report(p.run_id, 3, p.proc, -1, 0, e.what());
        }
        ::unsetenv("QUADSMC_RESTART_NOTE");
        continue;
      }
      if (!p.child.alive()) continue;
      if (p.role == runtime::kController && sup.RestartsControllers() && p.child.stopped() &&
          p.kill_at == Clock::time_point::max() &&
          std::chrono::duration<double>(Clock::now().time_since_epoch()).count() - p.child.stopped_since_s() >
              sup.stop_grace_s) {
        std::fprintf(stderr, "agent: %s (pid %d) stopped (SIGSTOP) longer than %.1f s: killed\n",
                     p.name.c_str(), static_cast<int>(p.child.pid()), sup.stop_grace_s);
        p.child.Signal(SIGKILL);
      }
      if (!p.child.Poll()) {
        const int pid = static_cast<int>(p.child.pid());
        const bool clean = WIFEXITED(p.child.status()) && WEXITSTATUS(p.child.status()) == 0;
        std::string detail = p.child.Describe();
        if (p.role == runtime::kController && sup.RestartsControllers() && !clean &&
            p.restarts < sup.restart_limit && runs.count(p.run_id) != 0 &&
            p.kill_at == Clock::time_point::max()) {
          const double wait_s = BackoffS(sup, p.restarts);
          p.restart_at = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                            std::chrono::duration<double>(wait_s));
          p.cause = "pid " + std::to_string(pid) + " " + detail;
          detail += "; restart " + std::to_string(p.restarts + 1) + "/" +
                    std::to_string(sup.restart_limit) + " by the agent";
        }
        std::fprintf(stderr, "agent: %s (pid %d) %s (%s)\n", p.name.c_str(), pid, detail.c_str(),
                     UtcNow().c_str());
        report(p.run_id, 2, p.proc, pid, p.child.status(), detail);
      } else if (Clock::now() >= p.kill_at) {
        p.child.Signal(SIGKILL);
        p.kill_at = Clock::now() + std::chrono::hours(1);
      }
    }
    procs.erase(std::remove_if(procs.begin(), procs.end(),
                               [](const Proc& p) {
                                 return !p.child.alive() && p.restart_at == Clock::time_point::max();
                               }),
                procs.end());
    if (const std::string why = rival(false); !why.empty()) {
      std::fprintf(stderr, "agent: error: %s\n", why.c_str());
      std::vector<Subprocess*> children;
      for (Proc& p : procs) children.push_back(&p.child);
      StopAll(children, 1.5);
      return 2;
    }
    if (Since(last_beat) >= liveness::kHeartbeatS) {
      last_beat = Clock::now();
      report(0, 0, -1, static_cast<int>(::getpid()), 0, "");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::fprintf(stderr, "agent: shutting down\n");
  std::vector<Subprocess*> children;
  for (Proc& p : procs) children.push_back(&p.child);
  StopAll(children, 1.5);
  return 0;
}

}  // namespace quadsmc::launch
