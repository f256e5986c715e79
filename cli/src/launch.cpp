#include "quadsmc/app/launch.hpp"

#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <thread>

#include "quadsmc/app/lineup.hpp"
#include "quadsmc/app/multihost.hpp"
#include "quadsmc/app/runner.hpp"
#include "quadsmc/node/node.hpp"

namespace quadsmc::app {
namespace {

struct Child {
  node::Role role;
  std::string name;
  pid_t pid{-1};
  bool alive{false};
  bool reported{false};  // a tolerated death (a controller with standbys left)
  int status{0};
};

std::string Describe(int status) {
  if (WIFEXITED(status)) return "exited with code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    return std::string("was killed by signal ") + std::to_string(WTERMSIG(status)) + " (" +
           strsignal(WTERMSIG(status)) + ")";
  }
  return "stopped";
}

std::string SelfDir() {
  char buf[4096];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) throw std::runtime_error("cannot resolve /proc/self/exe");
  std::string p(buf, static_cast<std::size_t>(n));
  return p.substr(0, p.rfind('/'));
}

pid_t Spawn(const std::string& exe, const std::vector<std::string>& argv) {
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    // A child never outlives the launcher, even if the launcher is killed with SIGKILL.
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execv(exe.c_str(), args.data());
    std::fprintf(stderr, "launch: cannot exec %s: %s\n", exe.c_str(), std::strerror(errno));
    ::_exit(127);
  }
  return pid;
}

void Reap(std::vector<Child>* kids) {
  for (Child& c : *kids) {
    if (!c.alive) continue;
    const pid_t r = ::waitpid(c.pid, &c.status, WNOHANG);
    if (r == c.pid) c.alive = false;
  }
}

bool AnyAlive(const std::vector<Child>& kids) {
  for (const Child& c : kids) {
    if (c.alive) return true;
  }
  return false;
}

/// SIGTERM, then SIGKILL for whatever is still running after `grace_s`; reaps everything.
void StopAll(std::vector<Child>* kids, double grace_s) {
  for (const Child& c : *kids) {
    if (c.alive) ::kill(c.pid, SIGTERM);
  }
  const node::Stopwatch sw;
  while (AnyAlive(*kids) && sw.seconds() < grace_s) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    Reap(kids);
  }
  for (const Child& c : *kids) {
    if (c.alive) ::kill(c.pid, SIGKILL);
  }
  for (Child& c : *kids) {
    if (c.alive && ::waitpid(c.pid, &c.status, 0) == c.pid) c.alive = false;
  }
}

/// When the monitor dies, its summary is never written: record that the run was cut short and
/// how far telemetry.csv got (it holds complete rows only: the monitor writes row by row).
void WriteCutShortSummary(const std::string& out, const Scenario& sc, const std::string& reason) {
  std::ifstream csv(out + "/telemetry.csv");
  long long rows = -1;  // the header line does not count
  for (std::string line; std::getline(csv, line);) ++rows;
  app::WriteCutShortSummary(out + "/summary.json", sc, reason, rows);
}

std::string FreshTag() {
  std::random_device rd;  // launcher only: the tag just has to differ between launches
  char buf[64];
  std::snprintf(buf, sizeof buf, "quadsmc-%d-%08x", static_cast<int>(::getpid()), rd());
  return buf;
}

}  // namespace

int Launch(const LaunchArgs& a) {
  const Scenario sc = LoadScenario(a.config, a.sets);  // bad input: nothing is started
  if (!sc.hosts.empty()) return LaunchAcrossHosts(sc, a);  // docs/multihost.md
  MakeDirs(a.out);
  std::remove((a.out + "/summary.json").c_str());  // a stale one must not pass for this run's
  const std::string tag = a.tag.empty() ? FreshTag() : a.tag;
  const std::string bin = SelfDir();
  dds::InstallSignalHandlers();

  node::NodeArgs watch_args;
  watch_args.tag = tag;
  node::Bus bus(sc, watch_args, node::kTool);

  std::vector<Child> kids;
  const ControllerLineup lineup = LineupOf(sc);
  // Consumers first, the clock owner last; one controller process per variant.
  std::vector<std::pair<node::Role, std::string>> roles = {{node::kMonitor, ""}};
  for (const std::string& v : lineup.names) roles.push_back({node::kController, v});
  roles.push_back({node::kGuidance, ""});
  roles.push_back({node::kDisturbance, ""});
  roles.push_back({node::kPlant, ""});
  for (const auto& [r, variant] : roles) {
    Child c;
    c.role = r;
    const std::string exe = std::string("quadsmc-") + node::RoleName(r);
    c.name = variant.empty() ? exe : exe + "[" + variant + "]";
    std::vector<std::string> argv = {exe, a.config, "--tag", tag};
    if (!variant.empty()) {
      argv.push_back("--variant");
      argv.push_back(variant);
    }
    for (const std::string& s : a.sets) {
      argv.push_back("--set");
      argv.push_back(s);
    }
    if (r == node::kMonitor) {
      argv.push_back("--out");
      argv.push_back(a.out);
    }
    c.pid = Spawn(bin + "/" + exe, argv);
    c.alive = true;
    std::fprintf(stderr, "launch: started %s pid %d (tag %s)\n", c.name.c_str(),
                 static_cast<int>(c.pid), tag.c_str());
    kids.push_back(c);
  }

  const Tick last = sc.last_tick();
  const node::Stopwatch wall;
  node::Stopwatch progress;
  while (true) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (dds::ShutdownRequested()) {
      std::fprintf(stderr, "launch: interrupted; stopping every role\n");
      StopAll(&kids, 1.5);
      return 130;
    }
    Reap(&kids);
    for (Child& c : kids) {
      if (c.alive) continue;
      if (c.role == node::kMonitor) {
        if (WIFEXITED(c.status) && WEXITSTATUS(c.status) <= 1) {
          // Done: the others finish on their own once the plant sees the monitor's status.
          const node::Stopwatch sw;
          while (AnyAlive(kids) && sw.seconds() < 3.0) {
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
            Reap(&kids);
          }
          StopAll(&kids, 1.0);
          if (a.progress) {
            std::fprintf(stderr, "launch: finished in %.2f s wall\n", wall.seconds());
          }
          return WEXITSTATUS(c.status);
        }
      }
      // A clean exit (code 0) of another role follows the monitor's or the plant's "done".
      if (WIFEXITED(c.status) && WEXITSTATUS(c.status) == 0) continue;
      // A controller may die while another one runs: the plant fails over to a standby.
      if (c.role == node::kController && !c.reported) {
        int left = 0;
        for (const Child& o : kids) left += (o.role == node::kController && o.alive) ? 1 : 0;
        if (left > 0) {
          std::fprintf(stderr, "launch: %s (pid %d) %s; %d controller(s) left, the plant fails over\n",
                       c.name.c_str(), static_cast<int>(c.pid), Describe(c.status).c_str(), left);
          c.reported = true;
          continue;
        }
      }
      if (c.reported) continue;
      // Any other exit before the monitor is done is a failure of that role.
      const quadsmc_msg_Status* plant = bus.PeerOf(node::kPlant);
      std::string where = plant ? " at step " + std::to_string(plant->tick) : "";
      std::string reason;
      if (plant != nullptr && plant->state == node::kFailed) {
        reason = "; plant: " + dds::GetText(plant->detail);
      }
      std::fprintf(stderr, "launch: error: %s (pid %d) %s%s%s\n", c.name.c_str(),
                   static_cast<int>(c.pid), Describe(c.status).c_str(), where.c_str(),
                   reason.c_str());
      StopAll(&kids, 1.5);
      // The monitor writes summary.json only when it reaches the last step.
      if (!std::ifstream(a.out + "/summary.json").good() || c.role == node::kMonitor) {
        WriteCutShortSummary(a.out, sc, c.name + " " + Describe(c.status) + where + reason);
      }
      return 3;
    }
    if (a.progress && progress.seconds() >= 1.0) {
      progress.Reset();
      const quadsmc_msg_Status* p = bus.PeerOf(node::kPlant);
      if (p != nullptr && p->state >= node::kRunning) {
        std::fprintf(stderr, "launch: step %lld/%lld (%.0f%%), %.0f steps/s\n",
                     static_cast<long long>(p->tick), static_cast<long long>(last),
                     100.0 * static_cast<double>(p->tick) / static_cast<double>(last),
                     p->wall_rate_hz);
      } else {
        std::fprintf(stderr, "launch: waiting for discovery (%.0f s)\n", wall.seconds());
      }
    }
  }
}

}  // namespace quadsmc::app
