#include "quadsmc/launch/launch.hpp"

#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <thread>

#include "quadsmc/sim/lineup.hpp"
#include "quadsmc/launch/control_desk.hpp"
#include "quadsmc/launch/multihost.hpp"
#include "quadsmc/sim/runner.hpp"
#include "quadsmc/launch/subprocess.hpp"
#include "quadsmc/launch/supervisor.hpp"
#include "quadsmc/record/parts.hpp"
#include "quadsmc/recorder/recorder.hpp"
#include "quadsmc/sim/fleet.hpp"
#include "quadsmc/runtime/node.hpp"

namespace quadsmc::launch {
namespace {

struct Child {
  runtime::Role role;
  std::string name;
  Subprocess process;
  bool reported{false};  // a tolerated death (a controller with standbys left)
  std::string exe;                 // how to start it again (supervision)
  std::vector<std::string> argv;
  int restarts{0};
  double restart_at{-1};           // launcher wall seconds of a pending restart (-1: none)
  std::string cause;               // why it was last restarted
  double started_s{0};             // launcher wall seconds of its (re)start
  int quick_deaths{0};             // deaths in a row that came soon after a start (back-off)
  bool hit{false};                 // the chaos script hit it: down from the fault until restarted
  std::string variant;             // controllers: the variant's name
  bool stop_requested{false};      // `quadsmc stop`: its exit is the end asked for, no restart
};

double SteadyS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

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
  if (plant != nullptr && plant->state >= runtime::kRunning) {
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
void RecordCutShort(const std::string& out, const config::Scenario& sc, const std::string& reason) {
  std::ifstream csv(out + "/telemetry.csv");
  long long rows = -1;  // the header line does not count
  for (std::string line; std::getline(csv, line);) ++rows;
  sim::WriteCutShortSummary(out + "/summary.json", sc, reason, rows);
}

std::string FreshTag() {
  std::random_device rd;  // launcher only: the tag just has to differ between launches
  char buf[64];
  std::snprintf(buf, sizeof buf, "quadsmc-%d-%08x", static_cast<int>(::getpid()), rd());
  return buf;
}

/// True when UDP `port` can be bound on every address (nobody, DDS or not, uses it now).
bool UdpPortFree(int port) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_ANY);
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  const bool ok = ::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0;
  ::close(fd);
  return ok;
}

/// A DDS domain id held by this launcher for its lifetime (dds.isolation: domain): an exclusive
/// flock on /tmp/quadsmc-domain-D.lock, which holds the launcher's pid. The kernel releases it
/// when the launcher exits, however it exits; the roles do not inherit it (O_CLOEXEC).
class DomainLock {
 public:
  static std::string PathOf(int domain) {
    return "/tmp/quadsmc-domain-" + std::to_string(domain) + ".lock";
  }
  /// The lock of `domain`, or nullopt when another launcher holds it (*holder: its pid text).
  static std::optional<DomainLock> Take(int domain, std::string* holder) {
    const std::string path = PathOf(domain);
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) {  // e.g. another user's lock file that this user may not write: not ours
      *holder = "? (" + path + ": " + std::strerror(errno) + ")";
      return std::nullopt;
    }
    (void)::fchmod(fd, 0666);  // whoever launches next, any user, can take it (umask aside)
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      char buf[32] = {};
      const ssize_t n = ::pread(fd, buf, sizeof buf - 1, 0);
      *holder = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : "?";
      ::close(fd);
      return std::nullopt;
    }
    const std::string pid = std::to_string(::getpid());
    if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, pid.data(), pid.size(), 0) < 0) {
      // Only the message of a competing launcher lacks the pid; the lock itself holds.
    }
    return DomainLock(fd, domain);
  }
  DomainLock() = default;  // none: tag isolation
  DomainLock(DomainLock&& o) noexcept : fd_(o.fd_), domain_(o.domain_) { o.fd_ = -1; }
  DomainLock(const DomainLock&) = delete;
  DomainLock& operator=(const DomainLock&) = delete;
  DomainLock& operator=(DomainLock&&) = delete;
  ~DomainLock() {
    if (fd_ >= 0) ::close(fd_);
  }
  [[nodiscard]] int domain() const { return domain_; }

 private:
  DomainLock(int fd, int domain) : fd_(fd), domain_(domain) {}
  int fd_{-1};
  int domain_{-1};
};

/// The domain of a local launch in domain isolation: dds.domain when it is not 0 (refused
/// when another launch holds it), else the first id in 1..230 that no launcher holds and whose
/// first participant's discovery port is free. Throws ConfigError (exit 2) when the given one
/// is held, std::runtime_error (exit 3) when none is free.
DomainLock TakeDomain(const config::Scenario& sc) {
  std::string holder;
  if (sc.dds.domain != 0) {
    if (auto lock = DomainLock::Take(sc.dds.domain, &holder)) return std::move(*lock);
    throw ConfigError(sc.source + ": dds.domain: domain " + std::to_string(sc.dds.domain) +
                      " is in use by another launch (pid " + holder + ", " +
                      DomainLock::PathOf(sc.dds.domain) +
                      "); set another, or 0 to let launch pick a free one\n");
  }
  for (int d = 1; d <= 230; ++d) {
    if (!UdpPortFree(dds::PortsOf(d, 0).discovery)) continue;
    if (auto lock = DomainLock::Take(d, &holder)) return std::move(*lock);
  }
  throw std::runtime_error("launch: no free DDS domain id in 1..230 for dds.isolation: domain "
                           "(each is held by a launch, /tmp/quadsmc-domain-D.lock, or its ports "
                           "are in use)");
}

/// A fleet (docs/fleet.md): one process per role serves every vehicle, the controllers in
/// `--shards` slices; the monitor's exit code (the fleet verdict) is the launch's.
int LaunchFleet(const LaunchArgs& a, const config::Scenario& sc) {
  const sim::DistributedFleet fleet = sim::LoadDistributedFleet(sc, a.sets, a.shards);  // bad input: nothing starts
  if (a.record) throw ConfigError("--record: a distributed fleet records no run.mcap yet (docs/fleet.md)\n");
  const bool by_domain = sc.dds.isolation == "domain";
  if (by_domain && !a.tag.empty()) {
    throw ConfigError("--tag " + a.tag + ": " + sc.source + " has dds.isolation: domain (no discovery tag)\n");
  }
  const DomainLock domain = by_domain ? TakeDomain(sc) : DomainLock();
  sim::MakeDirs(a.out);
  std::remove((a.out + "/summary.json").c_str());  // a stale one must not pass for this run's
  const std::string tag = by_domain ? std::string() : a.tag.empty() ? FreshTag() : a.tag;
  const std::vector<std::string> join =
      by_domain ? std::vector<std::string>{"--domain", std::to_string(domain.domain())}
                : std::vector<std::string>{"--tag", tag};
  const std::string bin = ExecutableDir();
  dds::InstallSignalHandlers();
  runtime::NodeArgs watch_args;
  watch_args.tag = tag;
  watch_args.domain = by_domain ? domain.domain() : -1;
  runtime::Bus bus(sc, watch_args, runtime::kTool);
  std::fprintf(stderr, "launch: fleet of %zu vehicles, %d controller shard(s): one plant, guidance, disturbance and monitor, and per shard one controller per lineup variant (%s %s)\n",
               fleet.vehicles.size(), a.shards, join[0].c_str(), join[1].c_str());
  std::vector<Child> kids;
  auto start = [&](runtime::Role r, std::vector<std::string> extra, const std::string& name) {
    const std::string exe = std::string("quadsmc-") + runtime::RoleName(r);
    std::vector<std::string> argv = {exe, a.config, join[0], join[1]};
    for (const std::string& s : a.sets) {
      argv.push_back("--set");
      argv.push_back(s);
    }
    argv.insert(argv.end(), extra.begin(), extra.end());
    Child child{r, name, Subprocess::Start(bin + "/" + exe, argv, "launch: "), false, bin + "/" + exe,
                argv, 0, -1, "", 0.0, 0, false, "", false};
    kids.push_back(std::move(child));
    std::fprintf(stderr, "launch: started %s pid %d\n", name.c_str(), static_cast<int>(kids.back().process.pid()));
  };
  const std::string shards = std::to_string(a.shards);
  std::vector<std::string> monitor_args = {"--out", a.out, "--shards", shards};
  if (a.no_telemetry) monitor_args.push_back("--no-telemetry");
  start(runtime::kMonitor, monitor_args, "quadsmc-monitor");
  // One controller process per shard and place in the vehicles' lineup: the initial variants,
  // then each standby (named by vehicle 0's), so that losing one fails over only its vehicles.
  const sim::ControllerLineup lineup = sim::LineupOf(fleet.vehicles.front().scenario);
  for (std::size_t p = 0; p < lineup.variants.size(); ++p) {
    for (int i = 0; i < a.shards; ++i) {
      start(runtime::kController, {"--shard", std::to_string(i) + "/" + shards, "--lineup", std::to_string(p)},
            "quadsmc-controller[" + lineup.names[p] + " shard " + std::to_string(i) + "/" + shards + "]");
    }
  }
  start(runtime::kGuidance, {"--shards", shards}, "quadsmc-guidance");
  start(runtime::kDisturbance, {}, "quadsmc-disturbance");
  start(runtime::kPlant, {"--shards", shards}, "quadsmc-plant");
  std::fprintf(stderr, "launch: watch it: quadsmc status %s %s (or top, doctor, hz)\n", join[0].c_str(), join[1].c_str());
  const Tick last = sc.last_tick();
  const runtime::Stopwatch wall;
  runtime::Stopwatch progress;
  while (true) {
    if (dds::ShutdownRequested()) {
      std::fprintf(stderr, "launch: interrupted; stopping every role\n");
      StopAll(ProcessesOf(&kids), 1.5);
      return 130;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    for (Child& c : kids) c.process.Poll();
    for (Child& c : kids) {
      if (c.process.alive()) continue;
      const int status = c.process.status();
      if (c.role == runtime::kMonitor && WIFEXITED(status) && WEXITSTATUS(status) <= 1) {
        const runtime::Stopwatch sw;
        while (AnyAlive(&kids) && sw.seconds() < 3.0) std::this_thread::sleep_for(std::chrono::milliseconds(10));
        StopAll(ProcessesOf(&kids), 1.0);
        if (a.progress) std::fprintf(stderr, "launch: finished in %.2f s wall\n", wall.seconds());
        return WEXITSTATUS(status);
      }
      if (WIFEXITED(status) && WEXITSTATUS(status) == 0) continue;  // done, after the plant
      if (c.reported) continue;
      if (c.role == runtime::kController && lineup.variants.size() > 1) {
        // Its vehicles fail over to their standby's process (the plant decides, per vehicle).
        const quadsmc_msg_Status* plant = bus.PeerOf(runtime::kPlant);
        std::fprintf(stderr, "launch: %s (pid %d) %s%s; the plant fails its vehicles over to their standby\n",
                     c.name.c_str(), static_cast<int>(c.process.pid()), c.process.Describe().c_str(),
                     plant ? (" at step " + std::to_string(plant->tick)).c_str() : "");
        c.reported = true;
        continue;
      }
      const quadsmc_msg_Status* plant = bus.PeerOf(runtime::kPlant);
      std::fprintf(stderr, "launch: error: %s (pid %d) %s%s%s\n", c.name.c_str(), static_cast<int>(c.process.pid()),
                   c.process.Describe().c_str(), plant ? (" at step " + std::to_string(plant->tick)).c_str() : "",
                   plant != nullptr && plant->state == runtime::kFailed ? ("; plant: " + msg::GetText(plant->detail)).c_str() : "");
      StopAll(ProcessesOf(&kids), 1.5);
      return 3;
    }
    if (a.progress && progress.seconds() >= 1.0) {
      progress.Reset();
      PrintProgress(bus.PeerOf(runtime::kPlant), last, wall.seconds());
    }
  }
}

}  // namespace

int Launch(const LaunchArgs& a) {
  const config::Scenario sc = config::LoadScenario(a.config, a.sets);  // bad input: nothing is started
  if (sc.guidance.law == guidance::GuidanceLaw::kFollow) {  // docs/fleet.md
    throw ConfigError(sc.source + ": guidance.law follow: a follower flies only in its fleet, in process (quadsmc sim)\n");
  }
  if (sc.fleet.count > 1) return LaunchFleet(a, sc);  // docs/fleet.md
  if (a.shards != 1 || a.no_telemetry) {
    throw ConfigError(std::string(a.shards != 1 ? "--shards " + std::to_string(a.shards) : "--no-telemetry") + ": " +
                      sc.source + " is not a fleet (fleet.count = 1)\n");
  }
  if (!sc.hosts.empty()) return LaunchAcrossHosts(sc, a);  // docs/multihost.md
  const bool by_domain = sc.dds.isolation == "domain";
  if (by_domain && !a.tag.empty()) {
    throw ConfigError("--tag " + a.tag + ": " + sc.source +
                      " has dds.isolation: domain (no discovery tag); drop --tag or set "
                      "dds.isolation=tag\n");
  }
  // dds.isolation: domain: a domain id of this launch's own, held until it exits.
  const DomainLock domain = by_domain ? TakeDomain(sc) : DomainLock();
  sim::MakeDirs(a.out);
  std::remove((a.out + "/summary.json").c_str());  // a stale one must not pass for this run's
  const std::string tag = by_domain ? std::string() : a.tag.empty() ? FreshTag() : a.tag;
  // How the roles and the tools join this run (the roles' options, the tools' hint).
  const std::vector<std::string> join =
      by_domain ? std::vector<std::string>{"--domain", std::to_string(domain.domain())}
                : std::vector<std::string>{"--tag", tag};
  const std::string join_text = join[0] + " " + join[1];
  const std::string bin = ExecutableDir();
  dds::InstallSignalHandlers();
  if (by_domain) {
    std::fprintf(stderr,
                 "launch: DDS domain %d (dds.isolation: domain, no discovery tag; any DDS "
                 "implementation on domain %d over loopback sees this run; held by %s)\n",
                 domain.domain(), domain.domain(), DomainLock::PathOf(domain.domain()).c_str());
  }

  runtime::NodeArgs watch_args;
  watch_args.tag = tag;
  watch_args.domain = by_domain ? domain.domain() : -1;
  runtime::Bus bus(sc, watch_args, runtime::kTool);

  // --record: `quadsmc record` into OUT/run.mcap, started before the roles so that its readers
  // are there when the first samples are written (steps it still misses are counted in its
  // summary). Not a role: its exit never ends the run; it stops itself once the plant is done.
  std::optional<Subprocess> recorder;
  if (a.record) {
    // The roles wait for its readers (--recorders 1): the recording starts at step 0.
    recorder = Subprocess::Start(bin + "/quadsmc",
                                 {"quadsmc", "record", join[0], join[1], "--out", a.out + "/run.mcap",
                                  "--launch-recorder"},
                                 "launch: ");
    std::fprintf(stderr, "launch: started quadsmc record pid %d (%s/run.mcap)\n",
                 static_cast<int>(recorder->pid()), a.out.c_str());
  }
  // Lets the recorder finish its file (it drains until the writers are gone), then stops it.
  auto finish_recorder = [&](double wait_s) {
    if (recorder) FinishThenStop(&*recorder, wait_s);
  };

  // run.mcap by default: each role appends the samples it writes to a part of its own (no
  // reader, no DDS traffic); launch merges the parts once the roles are done (docs/recording.md).
  const bool parts = !a.record && !a.no_mcap;
  const std::string parts_dir = a.out + "/run.parts";
  std::vector<std::string> part_files;
  if (parts) {
    sim::MakeDirs(parts_dir);
    std::remove((a.out + "/run.mcap").c_str());  // a stale one must not pass for this run's
  }
  bool merged = !parts;
  auto merge_parts = [&] {
    if (merged) return;
    merged = true;
    try {
      const runtime::Stopwatch took;
      const recorder::MergeReport r = recorder::MergeRunParts(sc, part_files, a.out + "/run.mcap");
      for (const std::string& p : r.problems) std::fprintf(stderr, "launch: run.mcap: %s\n", p.c_str());
      std::fprintf(stderr, "launch: wrote %s/run.mcap (%llu messages from %zu role parts, merged in %.2f s)\n",
                   a.out.c_str(), static_cast<unsigned long long>(r.messages), part_files.size(),
                   took.seconds());
      for (const std::string& p : part_files) std::remove(p.c_str());
      ::rmdir(parts_dir.c_str());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "launch: run.mcap not written: %s (the parts stay in %s)\n", e.what(),
                   parts_dir.c_str());
    }
  };

  std::vector<Child> kids;
  std::map<std::size_t, std::string> part_of_kid;  // index in kids -> its part
  const sim::ControllerLineup lineup = sim::LineupOf(sc);
  // Consumers first, the clock owner last; one controller process per variant.
  std::vector<std::pair<runtime::Role, std::string>> roles = {{runtime::kMonitor, ""}};
  for (const std::string& v : lineup.names) roles.push_back({runtime::kController, v});
  roles.push_back({runtime::kGuidance, ""});
  roles.push_back({runtime::kDisturbance, ""});
  roles.push_back({runtime::kPlant, ""});
  // On-demand variants (docs/control-room.md): `quadsmc start|stop VARIANT` and a `quadsmc swap`
  // to a variant that is not running ask this launcher to start or stop a controller process; a
  // controller started during the run replays the swaps that took effect (--replay-swaps).
  ControlDesk desk(&bus);
  // argv with --replay-swaps set to the swaps so far (none: the option is left out).
  auto with_swaps = [&](std::vector<std::string> argv) {
    for (std::size_t i = 0; i + 1 < argv.size(); ++i) {
      if (argv[i] == "--replay-swaps") {
        argv.erase(argv.begin() + static_cast<std::ptrdiff_t>(i), argv.begin() + static_cast<std::ptrdiff_t>(i) + 2);
        break;
      }
    }
    const std::string list = desk.ReplaySwaps();
    if (!list.empty()) {
      argv.push_back("--replay-swaps");
      argv.push_back(list);
    }
    return argv;
  };

  std::set<std::int32_t> own_pids;  // every process this launcher started (restarts included)
  // Starts one role's process (a controller: of `variant`), appended to kids.
  auto start_child = [&](runtime::Role r, const std::string& variant, bool during_run = false) {
    const std::string exe = std::string("quadsmc-") + runtime::RoleName(r);
    const std::string name = variant.empty() ? exe : exe + "[" + variant + "]";
    std::vector<std::string> argv = {exe, a.config, join[0], join[1]};
    if (!variant.empty()) {
      argv.push_back("--variant");
      argv.push_back(variant);
    }
    for (const std::string& s : a.sets) {
      argv.push_back("--set");
      argv.push_back(s);
    }
    if (r == runtime::kMonitor) {
      argv.push_back("--out");
      argv.push_back(a.out);
    } else if (a.record) {
      argv.push_back("--recorders");
      argv.push_back("1");
    } else if (parts) {
      std::string part = parts_dir + "/" + exe + (variant.empty() ? "" : "-" + variant) + ".part";
      // A variant started again after `quadsmc stop`: a part of its own.
      for (int n = 2; std::find(part_files.begin(), part_files.end(), part) != part_files.end(); ++n) {
        part = parts_dir + "/" + exe + "-" + variant + ".part.s" + std::to_string(n);
      }
      part_files.push_back(part);
      part_of_kid[kids.size()] = part_files.back();
      argv.push_back("--record-part");
      argv.push_back(part_files.back());
    }
    if (during_run) argv = with_swaps(argv);  // it re-syncs by replay
    Child child{r, name, Subprocess::Start(bin + "/" + exe, argv, "launch: "), false, bin + "/" + exe,
                argv, 0, -1, "", 0.0, 0, false, "", false};
    child.variant = variant;
    own_pids.insert(static_cast<std::int32_t>(child.process.pid()));
    kids.push_back(std::move(child));
    std::fprintf(stderr, "launch: started %s pid %d (%s)\n", name.c_str(),
                 static_cast<int>(kids.back().process.pid()),
                 by_domain ? ("domain " + join[1]).c_str() : ("tag " + tag).c_str());
  };
  for (const auto& [r, variant] : roles) start_child(r, variant);
  const std::size_t plant_kid = kids.size() - 1;  // the clock owner, started last
  // The events' "start VARIANT": its process is started kStartLead steps ahead of its step (the
  // plant holds that step until it has joined, in lockstep); it re-syncs by replay.
  constexpr Tick kStartLead = 2000;
  std::vector<std::pair<Tick, std::string>> start_events;
  for (const controller::VariantKind k : sc.StartedVariants()) {
    start_events.push_back({sc.StartStepOf(k), sc.NameOf(k)});
  }

  std::fprintf(stderr,
               "launch: watch it: quadsmc status %s (or top, doctor, list, echo, hz); swap: "
               "quadsmc swap VARIANT %s\n",
               join_text.c_str(), join_text.c_str());

  const Tick last = sc.last_tick();
  const runtime::Stopwatch wall;
  runtime::Stopwatch progress;
  const config::SupervisionBlock& sup = sc.supervision;
  std::vector<std::size_t> controllers;  // indices into kids, in lineup order
  for (std::size_t i = 0; i < kids.size(); ++i) {
    if (kids[i].role == runtime::kController) controllers.push_back(i);
  }
  // The chaos script (docs/faults.md): QUADSMC_CHAOS_SEED=S [QUADSMC_CHAOS_FAULTS=N] replays it.
  std::vector<ChaosFault> chaos;
  std::uint64_t chaos_seed = 0;
  std::size_t next_fault = 0;
  if (const char* seed = std::getenv("QUADSMC_CHAOS_SEED")) {
    chaos_seed = std::strtoull(seed, nullptr, 10);
    const char* n = std::getenv("QUADSMC_CHAOS_FAULTS");
    const int faults = n != nullptr ? std::atoi(n) : 20;
    chaos = ChaosScript(chaos_seed, faults, last, static_cast<int>(controllers.size()));
    std::fprintf(stderr, "launch: chaos seed %llu: %d faults (replay: QUADSMC_CHAOS_SEED=%llu "
                 "QUADSMC_CHAOS_FAULTS=%d)\n", static_cast<unsigned long long>(chaos_seed), faults,
                 static_cast<unsigned long long>(chaos_seed), faults);
    for (std::size_t i = 0; i < chaos.size(); ++i) {
      std::fprintf(stderr, "launch: chaos plan %zu: from step %lld %s %s\n", i + 1,
                   static_cast<long long>(chaos[i].step), chaos[i].stop ? "SIGSTOP" : "kill -9",
                   kids[controllers[static_cast<std::size_t>(chaos[i].target)]].name.c_str());
    }
  }
  int restarts_total = 0;
  // A controller that steps (alive, not stopped, no restart pending, its Status running).
  auto healthy = [&](const Child& c) {
    if (c.hit || !c.process.alive() || c.process.stopped() || c.restart_at >= 0) return false;
    const auto& peers = bus.Peers();
    const auto it = peers.find({runtime::kController, static_cast<std::int32_t>(c.process.pid())});
    return it != peers.end() && it->second.state == runtime::kRunning && it->second.tick >= 0;
  };
  auto plant_step = [&]() -> std::string {
    const quadsmc_msg_Status* plant = bus.PeerOf(runtime::kPlant);
    return plant ? " at step " + std::to_string(plant->tick) : "";
  };
  // The controller process of `variant` this launcher runs (alive, or dead with a restart
  // pending), or null.
  auto running_kid = [&](const std::string& variant) -> Child* {
    for (Child& c : kids) {
      if (c.role == runtime::kController && c.variant == variant && !c.stop_requested &&
          (c.process.alive() || c.restart_at >= 0)) {
        return &c;
      }
    }
    return nullptr;
  };
  auto HandleControl = [&](const quadsmc_msg_ControlRequest& rq) {
    quadsmc_msg_ControlResult res{};
    const quadsmc_msg_Status* plant = bus.PeerOf(runtime::kPlant);
    res.step = plant != nullptr ? plant->tick : -1;
    const std::string name = msg::GetText(rq.variant);
    const std::int32_t id = sim::VariantIdOf(sc, name);
    res.variant_id = id;
    const char* verb = rq.verb == 1 ? "start" : rq.verb == 2 ? "stop" : rq.verb == 3 ? "ensure" : "?";
    auto answer = [&](bool ok, const std::string& why) {
      desk.Answer(rq, res, ok, why);
      std::fprintf(stderr, "launch: %s %s%s: %s%s (%s)\n", verb, name.c_str(), plant_step().c_str(),
                   ok ? "" : "refused: ", why.c_str(), UtcNow().c_str());
    };
    if (rq.vehicle_id != bus.vehicle) return answer(false, "vehicle " + std::to_string(rq.vehicle_id) +
                                                           " is not in this run (vehicle " +
                                                           std::to_string(bus.vehicle) + ")");
    if (rq.verb < 1 || rq.verb > 3) return answer(false, "unknown verb " + std::to_string(rq.verb));
    if (id < 0) return answer(false, "unknown variant '" + name + "' (known: " + sim::VariantNamesOf(sc) + ")");
    if (!msg::GetText(rq.host).empty()) {
      return answer(false, "--on " + msg::GetText(rq.host) + ": this is a local launch (hosts: []); "
                           "its processes run on this machine");
    }
    const bool plant_done = plant != nullptr && (plant->state >= runtime::kDone || plant->tick >= last);
    Child* kid = running_kid(name);
    // A controller of that variant this launcher did not start (by hand, an external one).
    const quadsmc_msg_Status* other = nullptr;
    for (const auto& [key, st] : bus.Peers()) {
      if (key.first == runtime::kController && st.variant == id && st.state < runtime::kDone &&
          !bus.Gone(key) && own_pids.count(key.second) == 0) {
        other = &st;
      }
    }
    if (rq.verb == 2) {  // stop
      if (kid == nullptr) {
        return answer(false, other != nullptr ? name + " runs as pid " + std::to_string(other->pid) +
                                                    ", not started by this launcher: stop it there"
                                              : name + " is not running");
      }
      int others = 0;
      for (const Child& c : kids) {
        others += (&c != kid && c.role == runtime::kController && !c.stop_requested && c.process.alive()) ? 1 : 0;
      }
      const auto& peers = bus.Peers();
      const auto st = peers.find({runtime::kController, static_cast<std::int32_t>(kid->process.pid())});
      if (st != peers.end() && st->second.active == 1) {
        return answer(false, name + " is the active variant: swap to another one first");
      }
      if (others == 0) return answer(false, name + " is the only controller left");
      res.pid = static_cast<std::int32_t>(kid->process.pid());
      kid->stop_requested = true;
      kid->restart_at = -1;
      kid->process.Signal(SIGTERM);
      return answer(true, "stopping " + kid->name + " pid " + std::to_string(res.pid));
    }
    if (kid != nullptr || other != nullptr) {
      res.pid = 0;
      const std::string holder = kid != nullptr ? std::to_string(kid->process.pid())
                                                : std::to_string(other->pid) + ", not started by this launcher";
      if (rq.verb == 3) return answer(true, name + " is already running (pid " + holder + ")");
      return answer(false, name + " is already running (pid " + holder + ")");
    }
    if (sim::IsExternalVariant(sc, id)) {  // variants.external: its process is not ours to start
      return answer(false, name + " is an external variant (variants.external): this launcher cannot start "
                           "it; start its program against this run (docs/external-controller.md), then swap");
    }
    if (plant_done) return answer(false, "the run is over (the plant has stepped its last step)");
    start_child(runtime::kController, name, true);
    controllers.push_back(kids.size() - 1);
    kids.back().started_s = wall.seconds();
    res.pid = static_cast<std::int32_t>(kids.back().process.pid());
    answer(true, "started " + kids.back().name + " pid " + std::to_string(res.pid) +
                     "; it joins as a standby (re-sync by replay)");
  };
  while (true) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (dds::ShutdownRequested()) {
      std::fprintf(stderr, "launch: interrupted; stopping every role\n");
      StopAll(ProcessesOf(&kids), 1.5);
      merge_parts();  // what the roles wrote until then
      finish_recorder(0);
      return 130;
    }
    for (Child& c : kids) c.process.Poll();
    const quadsmc_msg_Status* plant_now = bus.PeerOf(runtime::kPlant);
    // Once the plant has stepped its last step nobody is restarted (a process started then would
    // find the run over and its part file merged).
    const bool plant_done = plant_now != nullptr && (plant_now->state >= runtime::kDone || plant_now->tick >= last);
    // Supervision: a controller stopped (SIGSTOP) longer than stop_grace_s while another one
    // steps is killed, then restarted as any dead one (a stopped sole controller trips the
    // plant's watchdog instead, which names it).
    for (Child& c : kids) {
      if (c.role != runtime::kController || !sup.RestartsControllers() || !c.process.stopped() ||
          SteadyS() - c.process.stopped_since_s() < sup.stop_grace_s) {
        continue;
      }
      bool other = false;
      for (const std::size_t i : controllers) other = other || (&kids[i] != &c && healthy(kids[i]));
      if (!other) continue;
      std::fprintf(stderr, "launch: %s (pid %d) stopped for %.1f s (SIGSTOP)%s: killed (%s)\n",
                   c.name.c_str(), static_cast<int>(c.process.pid()), SteadyS() - c.process.stopped_since_s(),
                   plant_step().c_str(), UtcNow().c_str());
      c.cause = "pid " + std::to_string(c.process.pid()) + " was stopped (SIGSTOP) and killed";
      c.process.Signal(SIGKILL);
    }
    // Restarts that are due: the controller rejoins as a standby (docs/faults.md).
    for (Child& c : kids) {
      if (c.restart_at < 0 || wall.seconds() < c.restart_at) continue;
      c.restart_at = -1;
      if (plant_done) continue;
      ++c.restarts;
      ++restarts_total;
      ::setenv("QUADSMC_RESTART_NOTE", RestartNote(c.restarts, sup, c.cause).c_str(), 1);
      // A part of its own (the dead process's part may end mid-frame): merged with the others.
      const auto kid = static_cast<std::size_t>(&c - kids.data());
      for (std::size_t i = 0; parts && i + 1 < c.argv.size(); ++i) {
        if (c.argv[i] != "--record-part") continue;
        const std::string base = part_of_kid.at(kid).substr(0, part_of_kid.at(kid).rfind(".part"));
        c.argv[i + 1] = base + ".part.r" + std::to_string(c.restarts);
        part_of_kid[kid] = c.argv[i + 1];
        part_files.push_back(c.argv[i + 1]);
      }
      c.argv = with_swaps(c.argv);
      c.process = Subprocess::Start(c.exe, c.argv, "launch: ");
      own_pids.insert(static_cast<std::int32_t>(c.process.pid()));
      c.started_s = wall.seconds();
      c.hit = false;
      ::unsetenv("QUADSMC_RESTART_NOTE");
      c.reported = false;
      std::fprintf(stderr, "launch: restarted %s as pid %d (restart %d/%d, %s; %s)\n", c.name.c_str(),
                   static_cast<int>(c.process.pid()), c.restarts, sup.restart_limit, c.cause.c_str(),
                   UtcNow().c_str());
    }
    desk.TakeSwaps();
    // The events' starts that are due.
    for (auto& [step, name] : start_events) {
      if (step < 0 || name.empty()) continue;
      const Tick at = plant_now != nullptr && plant_now->state >= runtime::kRunning ? plant_now->tick : 0;
      if (at + kStartLead < step || plant_done) continue;
      if (running_kid(name) == nullptr) {
        std::fprintf(stderr, "launch: start event: %s at step %lld%s\n", name.c_str(),
                     static_cast<long long>(step), plant_step().c_str());
        start_child(runtime::kController, name, true);
        controllers.push_back(kids.size() - 1);
        kids.back().started_s = wall.seconds();
      }
      name.clear();
    }
    // Start / stop requests of the tools (on-demand variants).
    for (const quadsmc_msg_ControlRequest& rq : desk.TakeRequests()) HandleControl(rq);
    // The chaos script: the next fault, once the plant is at its step, its target steps and so
    // does the first other controller in priority order (the one the plant fails over to when
    // the target is the active one; earlier victims may still be restarting). None fires in the
    // last tenth of the run, so that every victim has the time to rejoin.
    if (next_fault < chaos.size() && plant_now != nullptr && plant_now->state == runtime::kRunning &&
        plant_now->tick >= chaos[next_fault].step && plant_now->tick < last - last / 10) {
      Child& target = kids[controllers[static_cast<std::size_t>(chaos[next_fault].target)]];
      const Child* heir = nullptr;
      for (const std::size_t i : controllers) {
        if (heir == nullptr && &kids[i] != &target) heir = &kids[i];
      }
      if (healthy(target) && (heir == nullptr || healthy(*heir))) {
        const bool stop = chaos[next_fault].stop;
        std::fprintf(stderr, "launch: chaos fault %zu/%zu (seed %llu): %s %s pid %d at step %lld (%s)\n",
                     next_fault + 1, chaos.size(), static_cast<unsigned long long>(chaos_seed),
                     stop ? "SIGSTOP" : "kill -9", target.name.c_str(), static_cast<int>(target.process.pid()),
                     static_cast<long long>(plant_now->tick), UtcNow().c_str());
        if (!stop) target.cause = "pid " + std::to_string(target.process.pid()) + " was killed by signal 9 (chaos)";
        ::kill(target.process.pid(), stop ? SIGSTOP : SIGKILL);
        target.hit = true;
        ++next_fault;
      }
    }
    // Every part has its end mark (or its process is gone): merge them while the monitor
    // writes its outputs and draws its figures.
    const bool stepped = (plant_now != nullptr && plant_now->tick >= last) || !kids[plant_kid].process.alive();
    if (!merged && stepped && std::all_of(part_of_kid.begin(), part_of_kid.end(), [&](const auto& kp) {
          return !kids[kp.first].process.alive() || record::PartComplete(kp.second);
        })) {
      merge_parts();
    }
    for (Child& c : kids) {
      if (c.process.alive()) continue;
      const int status = c.process.status();
      const int pid = static_cast<int>(c.process.pid());
      if (c.role == runtime::kMonitor) {
        if (WIFEXITED(status) && WEXITSTATUS(status) <= 1) {
          // Done: the others finish on their own once the plant sees the monitor's status.
          const runtime::Stopwatch sw;
          while (AnyAlive(&kids) && sw.seconds() < 3.0) {
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
          }
          StopAll(ProcessesOf(&kids), 1.0);
          merge_parts();
          finish_recorder(10.0);
          if (!chaos.empty()) {
            int unrestarted = 0;  // hit, and the run ended before their restart
            for (const Child& k : kids) unrestarted += k.hit ? 1 : 0;
            std::fprintf(stderr, "launch: chaos: %zu of %zu faults fired (seed %llu); %d victim(s) not "
                         "restarted (the run ended first)\n", next_fault, chaos.size(),
                         static_cast<unsigned long long>(chaos_seed), unrestarted);
          }
          if (restarts_total > 0) {
            std::fprintf(stderr, "launch: supervision: %d restart(s)\n", restarts_total);
          }
          if (a.progress) {
            std::fprintf(stderr, "launch: finished in %.2f s wall\n", wall.seconds());
          }
          return WEXITSTATUS(status);
        }
      }
      // A clean exit (code 0) of another role follows the monitor's or the plant's "done".
      if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && !c.stop_requested) continue;
      if (c.stop_requested) {  // `quadsmc stop`: the end asked for
        if (!c.reported) {
          std::fprintf(stderr, "launch: %s (pid %d) stopped on request, %s%s (%s)\n", c.name.c_str(), pid,
                       c.process.Describe().c_str(), plant_step().c_str(), UtcNow().c_str());
        }
        c.reported = true;
        continue;
      }
      // A controller may die while another one runs: the plant fails over to a standby.
      if (c.role == runtime::kController && !c.reported) {
        int left = 0;
        for (const Child& o : kids) {
          left += (o.role == runtime::kController && o.process.alive()) ? 1 : 0;
        }
        if (left > 0) {
          std::string restart;
          if (c.cause.empty() || c.cause.find("pid " + std::to_string(pid) + " ") != 0) {
            c.cause = "pid " + std::to_string(pid) + " " + c.process.Describe();
          }
          c.cause += plant_step();
          // The back-off doubles with quick deaths in a row only: a process that ran longer
          // than 5 x backoff_max_s starts over from backoff_s.
          if (wall.seconds() - c.started_s > 5.0 * sup.backoff_max_s) c.quick_deaths = 0;
          const int st = c.process.status();
          const bool refused = WIFEXITED(st) && WEXITSTATUS(st) == runtime::kExitPluginRefused;
          if (refused) {
            restart = "; its plugin refused a step: not restarted (a replay would refuse again)";
          } else if (sup.RestartsControllers() && c.restarts < sup.restart_limit && !plant_done) {
            const double wait_s = BackoffS(sup, c.quick_deaths++);
            c.restart_at = wall.seconds() + wait_s;
            char buf[96];
            std::snprintf(buf, sizeof buf, "; restart %d/%d in %.2f s", c.restarts + 1,
                          sup.restart_limit, wait_s);
            restart = buf;
          } else if (sup.RestartsControllers() && !plant_done) {
            restart = "; restart limit " + std::to_string(sup.restart_limit) + " reached: not restarted";
          }
          std::fprintf(stderr, "launch: %s (pid %d) %s%s (%s); %d controller(s) left, the plant fails over%s\n",
                       c.name.c_str(), pid, c.process.Describe().c_str(), plant_step().c_str(),
                       UtcNow().c_str(), left, restart.c_str());
          c.reported = true;
          continue;
        }
      }
      if (c.reported) continue;
      // Any other exit before the monitor is done is a failure of that role.
      const quadsmc_msg_Status* plant = bus.PeerOf(runtime::kPlant);
      std::string where = plant ? " at step " + std::to_string(plant->tick) : "";
      std::string reason;
      if (plant != nullptr && plant->state == runtime::kFailed) {
        reason = "; plant: " + msg::GetText(plant->detail);
      }
      std::fprintf(stderr, "launch: error: %s (pid %d) %s%s%s\n", c.name.c_str(), pid,
                   c.process.Describe().c_str(), where.c_str(), reason.c_str());
      StopAll(ProcessesOf(&kids), 1.5);
      merge_parts();  // what the roles wrote until then
      finish_recorder(0);
      // The monitor writes summary.json only when it reaches the last step.
      if (!std::ifstream(a.out + "/summary.json").good() || c.role == runtime::kMonitor) {
        RecordCutShort(a.out, sc, c.name + " " + c.process.Describe() + where + reason);
      }
      return 3;
    }
    if (a.progress && progress.seconds() >= 1.0) {
      progress.Reset();
      PrintProgress(bus.PeerOf(runtime::kPlant), last, wall.seconds());
    }
  }
}

}  // namespace quadsmc::launch
