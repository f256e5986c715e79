#include "quadsmc/launch/launch.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <thread>

#include "quadsmc/sim/lineup.hpp"
#include "quadsmc/launch/multihost.hpp"
#include "quadsmc/sim/runner.hpp"
#include "quadsmc/launch/subprocess.hpp"
#include "quadsmc/runtime/node.hpp"

namespace quadsmc::app {
namespace {

struct Child {
  node::Role role;
  std::string name;
  Subprocess process;
  bool reported{false};  // a tolerated death (a controller with standbys left)
};

std::vector<Subprocess*> ProcessesOf(std::vector<Child>* kids) {
  std::vector<Subprocess*> out;
  for (Child& c : *kids) out.push_back(&c.process);
  return out;
}

bool AnyAlive(std::vector<Child>* kids) {
  bool alive = false;
  for (Child& c : *kids) alive = c.process.Poll() || alive;
  return alive;
}

}  // namespace

void PrintProgress(const quadsmc_msg_Status* plant, Tick last, double wall_s) {
  if (plant != nullptr && plant->state >= node::kRunning) {
    std::fprintf(stderr, "launch: step %lld/%lld (%.0f%%), %.0f steps/s\n",
                 static_cast<long long>(plant->tick), static_cast<long long>(last),
                 100.0 * static_cast<double>(plant->tick) / static_cast<double>(last),
                 plant->wall_rate_hz);
  } else {
    std::fprintf(stderr, "launch: waiting for discovery (%.0f s)\n", wall_s);
  }
}

namespace {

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
  const std::string bin = ExecutableDir();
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
    const std::string exe = std::string("quadsmc-") + node::RoleName(r);
    const std::string name = variant.empty() ? exe : exe + "[" + variant + "]";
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
    kids.push_back({r, name, Subprocess::Start(bin + "/" + exe, argv, "launch: ")});
    std::fprintf(stderr, "launch: started %s pid %d (tag %s)\n", name.c_str(),
                 static_cast<int>(kids.back().process.pid()), tag.c_str());
  }

  std::fprintf(stderr,
               "launch: watch it: quadsmc status --tag %s (or top, doctor, list, echo, hz); swap: "
               "quadsmc swap VARIANT --tag %s\n",
               tag.c_str(), tag.c_str());

  const Tick last = sc.last_tick();
  const node::Stopwatch wall;
  node::Stopwatch progress;
  while (true) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (dds::ShutdownRequested()) {
      std::fprintf(stderr, "launch: interrupted; stopping every role\n");
      StopAll(ProcessesOf(&kids), 1.5);
      return 130;
    }
    for (Child& c : kids) c.process.Poll();
    for (Child& c : kids) {
      if (c.process.alive()) continue;
      const int status = c.process.status();
      const int pid = static_cast<int>(c.process.pid());
      if (c.role == node::kMonitor) {
        if (WIFEXITED(status) && WEXITSTATUS(status) <= 1) {
          // Done: the others finish on their own once the plant sees the monitor's status.
          const node::Stopwatch sw;
          while (AnyAlive(&kids) && sw.seconds() < 3.0) {
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
          }
          StopAll(ProcessesOf(&kids), 1.0);
          if (a.progress) {
            std::fprintf(stderr, "launch: finished in %.2f s wall\n", wall.seconds());
          }
          return WEXITSTATUS(status);
        }
      }
      // A clean exit (code 0) of another role follows the monitor's or the plant's "done".
      if (WIFEXITED(status) && WEXITSTATUS(status) == 0) continue;
      // A controller may die while another one runs: the plant fails over to a standby.
      if (c.role == node::kController && !c.reported) {
        int left = 0;
        for (const Child& o : kids) {
          left += (o.role == node::kController && o.process.alive()) ? 1 : 0;
        }
        if (left > 0) {
          std::fprintf(stderr, "launch: %s (pid %d) %s; %d controller(s) left, the plant fails over\n",
                       c.name.c_str(), pid, c.process.Describe().c_str(), left);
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
      std::fprintf(stderr, "launch: error: %s (pid %d) %s%s%s\n", c.name.c_str(), pid,
                   c.process.Describe().c_str(), where.c_str(), reason.c_str());
      StopAll(ProcessesOf(&kids), 1.5);
      // The monitor writes summary.json only when it reaches the last step.
      if (!std::ifstream(a.out + "/summary.json").good() || c.role == node::kMonitor) {
        WriteCutShortSummary(a.out, sc, c.name + " " + c.process.Describe() + where + reason);
      }
      return 3;
    }
    if (a.progress && progress.seconds() >= 1.0) {
      progress.Reset();
      PrintProgress(bus.PeerOf(node::kPlant), last, wall.seconds());
    }
  }
}

}  // namespace quadsmc::app
