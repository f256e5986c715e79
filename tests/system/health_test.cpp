// quadsmc list/status/top/echo/hz/doctor against real processes over the real Cyclone DDS (no
// mocks), plus the pure parts (QoS rules, field tables, the assessment of a synthetic snapshot).
// Every test uses its own discovery tag, so tests and other launches never see each other.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "quadsmc/health/health_model.hpp"
#include "quadsmc/dds/builtin.hpp"

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

const std::string kBinDir = std::string(QUADSMC_BINARY_DIR) + "/bin/";
const std::string kBin = kBinDir + "quadsmc";
const std::string kPaper = std::string(QUADSMC_SOURCE_DIR) + "/configs/paper.yaml";

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string Tmp(const std::string& name) {
  return ::testing::TempDir() + "/quadsmc_health_" + std::to_string(::getpid()) + "_" + name;
}

std::string Tag(const std::string& name) {
  return "health-" + std::to_string(::getpid()) + "-" + name;
}

struct Proc {
  pid_t pid{-1};
  std::string log;
};

/// Starts a process with stdout+stderr to `log`; it dies with the test (PDEATHSIG).
Proc Start(const std::vector<std::string>& args, const std::string& log) {
  Proc p;
  p.log = log;
  const pid_t parent = ::getpid();
  p.pid = ::fork();
  if (p.pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return p;
}

/// Waits for the process; its exit code, 128+signal, or -1 on timeout (then it is killed).
int Wait(Proc* p, double timeout_s) {
  if (p->pid <= 0) return -1;
  const auto t0 = Clock::now();
  while (true) {
    int st = 0;
    if (::waitpid(p->pid, &st, WNOHANG) == p->pid) {
      p->pid = -1;
      return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    }
    if (Since(t0) > timeout_s) {
      ::kill(p->pid, SIGKILL);
      ::waitpid(p->pid, &st, 0);
      p->pid = -1;
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

void Kill(Proc* p) {
  if (p->pid <= 0) return;
  ::kill(p->pid, SIGCONT);
  ::kill(p->pid, SIGKILL);
  ::waitpid(p->pid, nullptr, 0);
  p->pid = -1;
}

struct Result {
  int code{-1};
  std::string out;
  std::string err;
};

/// Runs a command to completion (bounded), capturing stdout and stderr.
Result Exec(const std::vector<std::string>& args, double timeout_s = 90) {
  static int n = 0;
  const std::string base = Tmp("run" + std::to_string(n++));
  Result r;
  const std::string out = base + ".out";
  const std::string err = base + ".err";
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);
    ::dup2(::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644), 1);
    ::dup2(::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644), 2);
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  Proc p{pid, out};
  r.code = Wait(&p, timeout_s);
  r.out = Slurp(out);
  r.err = Slurp(err);
  return r;
}

std::vector<std::string> With(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

/// The roles of one vehicle started by hand (one controller), as on separate machines.
class Roles {
 public:
  Roles(const std::string& tag, const std::vector<std::string>& sets) : tag_(tag) {
    // These tests watch the processes, not the flight: in real time on a loaded machine the
    // held late commands can make the paper's law diverge in its first steps (|u1| > 1e6, which
    // the plant rejects), and the plant would stop the run after 10 such commands. Holding the
    // last valid command instead keeps every role running for the tools to look at.
    std::vector<std::string> common = {"--tag", tag, "--set", "variants.standbys=[]", "--set",
                                       "dds.invalid_hold_steps=1000000000"};
    for (const std::string& s : sets) {
      common.push_back("--set");
      common.push_back(s);
    }
    out_ = Tmp(tag + "_out");
    for (const char* role : {"monitor", "controller", "guidance", "disturbance", "plant"}) {
      std::vector<std::string> argv = With({kBinDir + "quadsmc-" + role, kPaper}, common);
      if (std::string(role) == "monitor") argv = With(argv, {"--out", out_});
      procs_[role] = Start(argv, Tmp(tag + "_" + role + ".log"));
    }
  }
  ~Roles() {
    for (auto& [name, p] : procs_) Kill(&p);
  }
  Proc& operator[](const std::string& role) { return procs_[role]; }
  const std::string& tag() const { return tag_; }
  std::string Logs() {
    std::string all;
    for (auto& [name, p] : procs_) all += "--- " + name + "\n" + Slurp(p.log);
    return all;
  }

 private:
  std::string tag_;
  std::string out_;
  std::map<std::string, Proc> procs_;
};

/// The tools' discovery timeout in these tests: a hang guard only. A tool returns as soon as
/// discovery is complete, so the value costs nothing when all is well; the tools' own defaults
/// (1-5 s) are for people at a quiet terminal, not for a loaded 2-core machine under ASan.
const char* const kHangS = "30";

const std::set<std::string> kRoles = {"plant", "guidance", "disturbance", "controller", "monitor"};

/// Runs `status --json` until every role is up (each of the five present, none ERROR or STALE,
/// the plant stepping) or `timeout_s` passes; the last result, with the history of the attempts
/// appended to its err when it never came. A WARN is up: on a loaded machine a real-time run
/// misses deadlines and heartbeats come late, and status rightly says so.
Result StatusUntilUp(const std::string& tag, double timeout_s, const std::vector<std::string>& extra = {}) {
  const auto t0 = Clock::now();
  Result r;
  std::string history;
  do {
    r = Exec(With({kBin, "status", "--tag", tag, "--timeout", kHangS, "--json"}, extra));
    bool stepping = false;
    bool down = false;
    std::set<std::string> roles;
    try {
      const json j = json::parse(r.out);
      for (const json& p : j["processes"]) {
        roles.insert(p["role"].get<std::string>());
        if (p["role"] == "plant" && p["state"] == "running" && p["tick"].get<long>() > 100) stepping = true;
        if (p["level"] == "ERROR" || p["level"] == "STALE") down = true;
        if (p["level"] != "OK") history += p["role"].get<std::string>() + ": " + p["reasons"].dump() + "\n";
      }
      for (const json& v : j["vehicles"]) {
        if (!v["reasons"].empty()) history += "vehicle: " + v["reasons"].dump() + "\n";
      }
    } catch (const std::exception&) {
      history += "(no JSON) " + r.err + "\n";
    }
    if ((r.code == 0 || r.code == 1) && stepping && !down && roles == kRoles) return r;
    history += "-- exit " + std::to_string(r.code) + " at " + std::to_string(Since(t0)) + " s\n";
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  } while (Since(t0) < timeout_s);
  r.err += "\nattempts:\n" + history;
  return r;
}

/// Starts the roles by hand and waits until status says every role is up (once: the feeders
/// wait for the plant's "every role ready", so a by-hand start has no start-up race to retry).
std::unique_ptr<Roles> StartHealthy(const std::string& name, const std::vector<std::string>& sets,
                                    std::string* why) {
  auto roles = std::make_unique<Roles>(Tag(name), sets);
  const Result ok = StatusUntilUp(roles->tag(), 60);
  if (ok.code == 0 || ok.code == 1) return roles;
  *why += ok.err + roles->Logs();
  return nullptr;
}

const json* FindProcess(const json& j, const std::string& role) {
  for (const json& p : j["processes"]) {
    if (p["role"] == role) return &p;
  }
  return nullptr;
}

/// The pid the launcher printed for a role ("launch: started quadsmc-ROLE pid N").
pid_t PidOf(const std::string& log, const std::string& role) {
  const std::regex re("started quadsmc-" + role + "(\\[[^\\]]*\\])? pid ([0-9]+)");
  std::smatch m;
  const std::string text = Slurp(log);
  if (std::regex_search(text, m, re)) return static_cast<pid_t>(std::stol(m[2]));
  return -1;
}

bool WaitFor(const std::function<bool()>& f, double timeout_s) {
  const auto t0 = Clock::now();
  while (Since(t0) < timeout_s) {
    if (f()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

// ================================================================== real processes

TEST(Health, AllRolesUpDuringALaunchAndStatusAnswersEveryTime) {
  const std::string tag = Tag("ok");
  // Lockstep (the default), long enough to look at it for a few seconds.
  Proc launch = Start({kBin, "launch", kPaper, "--out", Tmp("ok_out"), "--tag", tag, "--set",
                       "scenario.duration_s=200"},
                      Tmp("ok_launch.log"));
  // Every role, none ERROR or STALE (OK on a quiet machine; a WARN for late heartbeats or a lag
  // is the tool telling the truth about a loaded one, and its reasons are printed).
  const Result r = StatusUntilUp(tag, 60);
  ASSERT_TRUE(r.code == 0 || r.code == 1) << r.out << r.err << Slurp(launch.log);
  ASSERT_EQ(FindProcess(json::parse(r.out), "plant") != nullptr, true);
  const json j = json::parse(r.out);
  EXPECT_TRUE(j["level"] == "OK" || j["level"] == "WARN") << r.out;
  std::set<std::string> roles;
  for (const json& p : j["processes"]) {
    roles.insert(p["role"].get<std::string>());
    EXPECT_TRUE(p["level"] == "OK" || p["level"] == "WARN") << p.dump();
    if (p["level"] != "OK") std::printf("WARN %s: %s\n", p["role"].get<std::string>().c_str(), p["reasons"].dump().c_str());
  }
  EXPECT_EQ(roles, kRoles);
  ASSERT_EQ(j["vehicles"].size(), 1u);
  const json& v = j["vehicles"][0];
  EXPECT_EQ(v["mode"], "lockstep");  // read from the plant's own command line
  EXPECT_GT(v["rtf"].get<double>(), 0.0);  // stepping (its figure: bench/, not a test bound)
  EXPECT_TRUE(v["active_controller"].is_object());
  EXPECT_NE(v["convergence"]["state"], "unknown") << v.dump();

  // Every fresh status (discovery included) finds the whole run again; how fast it answers is
  // measured by bench/health_latency.sh, not bounded here.
  for (int i = 0; i < 3; ++i) {
    const Result again = Exec({kBin, "status", "--tag", tag, "--timeout", kHangS});
    EXPECT_TRUE(again.code == 0 || again.code == 1) << again.out;
    EXPECT_NE(again.out.find("controller"), std::string::npos) << again.out;
  }
  // list names every role with host, pid, version and uptime.
  const Result l = Exec({kBin, "list", "--tag", tag, "--timeout", kHangS, "--json"});
  ASSERT_EQ(l.code, 0) << l.err;
  const json lj = json::parse(l.out);
  EXPECT_GE(lj["processes"].size(), 5u);  // plus the hot standby controllers of the lineup
  for (const json& p : lj["processes"]) {
    EXPECT_FALSE(p["host"].get<std::string>().empty());
    EXPECT_GT(p["pid"].get<int>(), 0);
    EXPECT_FALSE(p["version"].get<std::string>().empty());
    EXPECT_GT(p["uptime_s"].get<double>(), 0);
  }
  bool launcher = false;
  for (const json& o : lj["others"]) launcher = launcher || o["kind"] == "launcher";
  EXPECT_TRUE(launcher) << l.out;
  // hz on the lockstep stream (several kHz) listens in slices, and says so; the statistics are
  // taken within slices: no gap is invented between two of them.
  // A window (5000 samples) longer than one slice (0.15 s, ~1200 samples at 8 kHz).
  const Result hz = Exec({kBin, "hz", "PlantState", "--tag", tag, "--timeout", kHangS, "--duration", "2.5", "--window", "5000", "--json"});
  ASSERT_EQ(hz.code, 0) << hz.err;
  std::string last;
  std::stringstream lines(hz.out);
  for (std::string line; std::getline(lines, line);) {
    if (!line.empty()) last = line;
  }
  const json hj = json::parse(last);
  std::printf("hz PlantState (lockstep): source %.0f Hz, sliced %d\n", hj["source"]["rate_hz"].get<double>(),
              hj["sliced"].get<bool>() ? 1 : 0);
  if (hj["source"]["rate_hz"].get<double>() > 2500) {  // a loaded machine may step slower
    EXPECT_TRUE(hj["sliced"].get<bool>()) << last;
  }
  EXPECT_EQ(hj["stamps"]["gaps"].get<int>(), 0) << last;
  EXPECT_EQ(hj["stamps"]["dtick_min"].get<int>(), 1) << last;
  EXPECT_GE(hj["samples"].get<int>(), 100) << last;
  EXPECT_GT(hj["stamps"]["steps_per_wall_s"].get<double>(), 0.0) << last;
  ::kill(launch.pid, SIGINT);
  Wait(&launch, 10);
}

/// `top --json` frames (one JSON report per line) of a top running in the background.
std::vector<json> Frames(const Proc& top) {
  std::vector<json> out;
  std::stringstream lines(Slurp(top.log));
  std::string line;
  while (std::getline(lines, line)) {
    if (!line.empty() && line[0] == '{') {
      try {
        out.push_back(json::parse(line));
      } catch (const std::exception&) {
        // a partial last line
      }
    }
  }
  return out;
}

double WallNow() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

/// The level of process `pid` in a report: "MISSING" when the report does not list it.
std::string LevelOf(const json& report, pid_t pid) {
  for (const json& p : report["processes"]) {
    if (p["pid"] == pid && !p["gone"].get<bool>()) return p["level"];
  }
  return "MISSING";
}

/// The first top frame stamped at or after `t_fault` in which `pid` is at a level in `levels`
/// (a null json when there is none yet). How soon it comes is bench/health_latency.sh's figure.
json FirstFrameAt(const Proc& top, pid_t pid, double t_fault, const std::set<std::string>& levels) {
  for (const json& f : Frames(top)) {
    if (f["time_s"].get<double>() < t_fault) continue;
    if (levels.count(LevelOf(f, pid)) != 0) return f;
  }
  return json();
}

TEST(Health, KilledControllerTurnsStaleForAWatcher) {
  std::string why;
  const auto started = StartHealthy("kill", {"scenario.mode=realtime", "scenario.speed_factor=0.5", "scenario.duration_s=300"}, &why);
  ASSERT_NE(started, nullptr) << why;
  Roles& roles = *started;
  const std::string tag = roles.tag();
  const pid_t controller = roles["controller"].pid;
  // An attached watcher judging by DDS only (heartbeats), as a tool on another machine would.
  Proc top = Start({kBin, "top", "--tag", tag, "--timeout", kHangS, "--json", "--no-proc", "--period", "0.2"}, Tmp("kill_top.log"));
  ASSERT_TRUE(WaitFor([&] { return Frames(top).size() >= 3; }, 60)) << Slurp(top.log);
  ASSERT_EQ(LevelOf(Frames(top).back(), controller), "OK") << Frames(top).back().dump();
  const double killed = WallNow();
  ::kill(controller, SIGKILL);
  // The watcher turns the controller STALE or ERROR (no heartbeat) and its verdict to 4.
  json seen;
  EXPECT_TRUE(WaitFor([&] {
    seen = FirstFrameAt(top, controller, killed, {"STALE", "ERROR"});
    return !seen.is_null();
  }, 60)) << Slurp(top.log);
  if (!seen.is_null()) {
    EXPECT_EQ(seen["exit_code"], 4) << seen.dump();
  }
  Kill(&top);
  // A fresh status: a dead process answers no discovery, so the role is missing: exit 4.
  const Result r = Exec({kBin, "status", "--tag", tag, "--timeout", kHangS, "--json"});
  EXPECT_EQ(r.code, 4) << r.out;
  EXPECT_NE(r.out.find("no controller process"), std::string::npos) << r.out;
  // The plant keeps running in real time, holding the last command: it reports the misses.
  std::string plant;
  EXPECT_TRUE(WaitFor([&] {
    const Result later = Exec({kBin, "status", "--tag", tag, "--timeout", kHangS, "--json"});
    const json lj = json::parse(later.out);
    const json* p = FindProcess(lj, "plant");
    plant = p != nullptr ? p->dump() : later.out;
    return p != nullptr && (*p)["state"] == "running" && (*p)["level"] == "WARN" &&
           (*p)["reasons"].dump().find("misses") != std::string::npos;
  }, 60)) << plant;
}

TEST(Health, StoppedControllerTurnsStaleAndRecovers) {
  std::string why;
  const auto started = StartHealthy("stop", {"scenario.mode=realtime", "scenario.speed_factor=0.5", "scenario.duration_s=300"}, &why);
  ASSERT_NE(started, nullptr) << why;
  Roles& roles = *started;
  const std::string tag = roles.tag();
  const pid_t controller = roles["controller"].pid;
  Proc top = Start({kBin, "top", "--tag", tag, "--timeout", kHangS, "--json", "--no-proc", "--period", "0.2"}, Tmp("stop_top.log"));
  ASSERT_TRUE(WaitFor([&] { return Frames(top).size() >= 3; }, 60)) << Slurp(top.log);
  const double stopped = WallNow();
  ::kill(controller, SIGSTOP);
  // A stopped process is alive but silent: the watcher says STALE (never ERROR: not gone).
  json seen;
  EXPECT_TRUE(WaitFor([&] {
    seen = FirstFrameAt(top, controller, stopped, {"STALE", "ERROR"});
    return !seen.is_null();
  }, 60)) << Slurp(top.log);
  if (!seen.is_null()) {
    EXPECT_EQ(LevelOf(seen, controller), "STALE") << seen.dump();
  }
  // A fresh status on this host finds the stopped pid through /proc and says so.
  const Result local = Exec({kBin, "status", "--tag", tag, "--timeout", kHangS, "--json"});
  EXPECT_EQ(local.code, 4) << local.out;
  const json lj = json::parse(local.out);
  EXPECT_EQ(LevelOf(lj, controller), "STALE") << local.out;
  EXPECT_NE(local.out.find("kill -CONT " + std::to_string(controller)), std::string::npos) << local.out;
  // Resumed: it heartbeats again (it may lag while it works through the backlog the reliable
  // KEEP_ALL PlantState stream kept for it, which status reports as a WARN).
  ::kill(controller, SIGCONT);
  std::string level;
  EXPECT_TRUE(WaitFor([&] {
    const Result back = Exec({kBin, "status", "--tag", tag, "--timeout", kHangS, "--json"});
    level = LevelOf(json::parse(back.out), controller);
    return level == "OK" || level == "WARN";
  }, 60)) << level;
  Kill(&top);
}

TEST(Health, DoctorNamesTheRoleThatHoldsALockstepStep) {
  const std::string tag = Tag("stall");
  // One controller (no hot standby to fail over to), a watchdog long enough to look at the
  // stall however loaded the machine is.
  Proc launch = Start({kBin, "launch", kPaper, "--out", Tmp("stall_out"), "--tag", tag, "--set",
                       "dds.watchdog_s=600", "--set", "scenario.duration_s=120", "--set", "variants.standbys=[]"},
                      Tmp("stall_launch.log"));
  ASSERT_TRUE(WaitFor([&] { return Slurp(launch.log).find("launch: step ") != std::string::npos; }, 60))
      << Slurp(launch.log);
  const pid_t controller = PidOf(launch.log, "controller");
  ASSERT_GT(controller, 0) << Slurp(launch.log);
  ::kill(controller, SIGSTOP);
  const Result r = Exec({kBin, "doctor", "--tag", tag, "--timeout", kHangS, "--json"});
  EXPECT_EQ(r.code, 4) << r.out;
  auto named = [](const json& j, const std::string& who) {
    for (const json& f : j["findings"]) {
      const std::string what = f["what"];
      if (f["area"] == "lockstep" && what.find("held by") != std::string::npos &&
          what.find(who) != std::string::npos) {
        return true;
      }
    }
    return false;
  };
  EXPECT_TRUE(named(json::parse(r.out), "controller pid " + std::to_string(controller))) << r.out;
  // From another machine (DDS only) the stopped process is invisible, but the role is named.
  const Result remote = Exec({kBin, "doctor", "--tag", tag, "--timeout", kHangS, "--json", "--no-proc"});
  EXPECT_EQ(remote.code, 4) << remote.out;
  EXPECT_TRUE(named(json::parse(remote.out), "the controller")) << remote.out;
  // status agrees per process.
  const Result s = Exec({kBin, "status", "--tag", tag, "--timeout", kHangS, "--json"});
  EXPECT_EQ(s.code, 4);
  const json sj = json::parse(s.out);
  EXPECT_EQ(LevelOf(sj, controller), "STALE") << s.out;
  const json* plant = FindProcess(sj, "plant");
  ASSERT_NE(plant, nullptr);
  EXPECT_EQ((*plant)["level"], "ERROR") << plant->dump();
  ::kill(controller, SIGCONT);
  ::kill(launch.pid, SIGINT);
  Wait(&launch, 10);
}

TEST(Health, DoctorNamesAMismatchedQos) {
  std::string why;
  const auto started = StartHealthy("qos", {"scenario.mode=realtime", "scenario.speed_factor=0.5", "scenario.duration_s=300"}, &why);
  ASSERT_NE(started, nullptr) << why;
  Roles& roles = *started;
  const std::string tag = roles.tag();
  // A reader requesting what the writers do not offer: durability on PlantState, a deadline on
  // Command.
  Proc tl = Start({kBin, "echo", "PlantState", "--tag", tag, "--qos", "transient-local,reliable", "--timeout", "30"},
                  Tmp("qos_echo1.log"));
  Proc dl = Start({kBin, "echo", "Command", "--tag", tag, "--qos", "deadline=10ms", "--timeout", "30"},
                  Tmp("qos_echo2.log"));
  // Doctor names both mismatches once the echo readers are discovered (wait for that event).
  Result r;
  bool durability = false, deadline = false;
  EXPECT_TRUE(WaitFor([&] {
    r = Exec({kBin, "doctor", "--tag", tag, "--timeout", kHangS, "--json"});
    durability = deadline = false;
    try {
      const json j = json::parse(r.out);
      for (const json& f : j["findings"]) {
        const std::string what = f["what"];
        if (f["area"] != "qos") continue;
        if (what.find("quadsmc_PlantState") != std::string::npos && what.find("DURABILITY") != std::string::npos &&
            what.find("TRANSIENT_LOCAL") != std::string::npos &&
            what.find(std::to_string(tl.pid)) != std::string::npos) {
          durability = true;
        }
        if (what.find("quadsmc_Command") != std::string::npos && what.find("DEADLINE") != std::string::npos) {
          deadline = true;
        }
      }
    } catch (const std::exception&) {
    }
    return durability && deadline;
  }, 60)) << r.out;
  EXPECT_EQ(r.code, 1) << r.out;  // WARN: a tool's reader, the simulation itself is fine
  EXPECT_TRUE(durability) << r.out;
  EXPECT_TRUE(deadline) << r.out;
  // The processes count the events on their own endpoints and report them in their Status:
  // the plant's PlantState writer (durability), the controller's Command writer (deadline).
  EXPECT_TRUE(WaitFor([&] {
    const Result st = Exec({kBin, "status", "--tag", tag, "--timeout", kHangS, "--json"});
    int reporting = 0;
    try {
      const json sj = json::parse(st.out);
      for (const char* role : {"plant", "controller"}) {
        const json* p = FindProcess(sj, role);
        if (p != nullptr && (*p)["reasons"].dump().find("incompatible-QoS") != std::string::npos) ++reporting;
      }
    } catch (const std::exception&) {
    }
    return reporting == 2;
  }, 60)) << Exec({kBin, "status", "--tag", tag, "--timeout", kHangS, "--json"}).out;
  Kill(&tl);
  Kill(&dl);
  // The mismatched echo explains itself and exits 5 when nothing matched.
  const Result e = Exec({kBin, "echo", "PlantState", "--tag", tag, "--qos", "transient-local,reliable",
                        "--timeout", "5"});
  EXPECT_EQ(e.code, 5);
  EXPECT_NE(e.err.find("DURABILITY"), std::string::npos) << e.err;
}

TEST(Health, HzReportsTheRealTimeStreamFromItsStamps) {
  // The accuracy of the rates (within 1 % of 1 kHz on a quiet machine) is measured by
  // bench/health_latency.sh; here: the report's shape and what the stamps prove exactly.
  std::string why;
  const auto started = StartHealthy("hz", {"scenario.mode=realtime", "scenario.speed_factor=0.5", "scenario.duration_s=300"}, &why);
  ASSERT_NE(started, nullptr) << why;
  Roles& roles = *started;
  const std::string tag = roles.tag();
  const Result r = Exec({kBin, "hz", "PlantState", "--tag", tag, "--timeout", kHangS, "--window", "1000", "--duration", "2.5", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  std::stringstream lines(r.out);
  std::string line, last;
  while (std::getline(lines, line)) {
    if (!line.empty()) last = line;
  }
  const json j = json::parse(last);
  EXPECT_GE(j["samples"].get<int>(), 10);
  const double arrival = j["arrival"]["rate_hz"];
  const double source = j["source"]["rate_hz"];
  EXPECT_GT(arrival, 0.0);
  EXPECT_GT(source, 0.0);
  EXPECT_NEAR(j["stamps"]["sim_period_s"].get<double>(), 1e-3, 1e-9);  // from the ticks: exact
  EXPECT_EQ(j["stamps"]["gaps"].get<int>(), 0);
  // echo agrees on the fields.
  const Result e = Exec({kBin, "echo", "quadsmc_PlantState", "--tag", tag, "--timeout", kHangS, "--once", "--csv", "--field", "tick,t"});
  ASSERT_EQ(e.code, 0) << e.err;
  EXPECT_EQ(e.out.rfind("tick,t\n", 0), 0u) << e.out;
}

TEST(Health, TopShowsTheTableInATerminalAndQuitsOnQ) {
  if (std::system("command -v tmux > /dev/null 2>&1") != 0) GTEST_SKIP() << "tmux not installed";
  std::string why;
  const auto started = StartHealthy("top", {"scenario.mode=realtime", "scenario.speed_factor=0.5", "scenario.duration_s=300"}, &why);
  ASSERT_NE(started, nullptr) << why;
  Roles& roles = *started;
  const std::string tag = roles.tag();
  const std::string session = "quadsmc-" + tag;
  const std::string cmd = "tmux new-session -d -s " + session + " -x 150 -y 40 '" + kBin + " top --tag " + tag +
                          "; echo TOP_EXIT=$?; sleep 30'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  auto capture = [&] {
    const std::string file = Tmp("top_pane.txt");
    std::system(("tmux capture-pane -p -t " + session + " > " + file).c_str());
    return Slurp(file);
  };
  std::string pane;
  // A capture may catch top half-way through drawing a frame (the topic table is there, the
  // process table below it not yet): wait for a whole frame, its last table included.
  EXPECT_TRUE(WaitFor([&] {
    pane = capture();
    return pane.find("quadsmc_PlantState") != std::string::npos && pane.find("controller") != std::string::npos &&
           pane.find("LEVEL") != std::string::npos;
  }, 60)) << pane;
  EXPECT_NE(pane.find("TOPIC"), std::string::npos) << pane;
  EXPECT_NE(pane.find("LEVEL"), std::string::npos) << pane;
  std::system(("tmux send-keys -t " + session + " q").c_str());
  EXPECT_TRUE(WaitFor([&] {
    pane = capture();
    return pane.find("TOP_EXIT=0") != std::string::npos;
  }, 60)) << pane;
  // The alternate screen is gone: the table is no longer shown.
  EXPECT_EQ(pane.find("TOPIC"), std::string::npos) << pane;
  std::system(("tmux kill-session -t " + session).c_str());
}

TEST(Health, NothingFoundAndBadArguments) {
  const Result r = Exec({kBin, "status", "--tag", Tag("nobody"), "--timeout", "0.5"});
  EXPECT_EQ(r.code, 5) << r.out << r.err;
  EXPECT_NE(r.err.find("no quadsmc process found"), std::string::npos) << r.err;
  EXPECT_EQ(Exec({kBin, "echo", "NoSuchTopic"}).code, 2);
  EXPECT_EQ(Exec({kBin, "hz"}).code, 2);
  EXPECT_EQ(Exec({kBin, "status", "--bogus"}).code, 2);
  EXPECT_EQ(Exec({kBin, "echo", "PlantState", "--qos", "nonsense"}).code, 2);
  const Result help = Exec({kBin, "doctor", "--help"});
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("Exit codes"), std::string::npos);
  const Result d = Exec({kBin, "doctor", "--tag", Tag("nobody2"), "--timeout", "0.3", "--window", "0"});
  EXPECT_EQ(d.code, 5) << d.out;
  EXPECT_NE(d.out.find("no participant found"), std::string::npos) << d.out;
}

TEST(Health, ASecuredRunIsSeenOnlyWithItsCredentials) {
  const std::string pki = Tmp("health_pki");
  const Result init = Exec({kBin, "security", "init", "--force", pki}, 60);
  ASSERT_EQ(init.code, 0) << init.err;
  const std::string tag = Tag("secured");
  Proc launch = Start({kBin, "launch", kPaper, "--out", Tmp("secured_out"), "--tag", tag, "--set",
                       "scenario.duration_s=200", "--set", "security.dir=" + pki},
                      Tmp("secured_launch.log"));
  // With the `tool` identity of the run's PKI: every role, up.
  const Result r = StatusUntilUp(tag, 60, {"--security", pki});
  ASSERT_TRUE(r.code == 0 || r.code == 1) << r.out << r.err << Slurp(launch.log);
  std::set<std::string> roles;
  const json j = json::parse(r.out);
  for (const json& p : j["processes"]) roles.insert(p["role"].get<std::string>());
  EXPECT_EQ(roles, (std::set<std::string>{"plant", "guidance", "disturbance", "controller", "monitor"}));
  // Without credentials the run is invisible (the governance admits no unauthenticated
  // participant), and the tool says why that may be.
  const Result blind = Exec({kBin, "status", "--tag", tag, "--timeout", "1"});
  EXPECT_EQ(blind.code, 5) << blind.out << blind.err;
  EXPECT_NE(blind.err.find("--security DIR"), std::string::npos) << blind.err;
  // The control tools reach the secured plant with the same credentials (the tool identity may
  // publish ParamRequest and SwapRequest), and not without: no plant found, exit 3.
  const Result get = Exec({kBin, "param", "get", "controller.gamma", "--tag", tag, "--security", pki,
                           "--timeout", "30"}, 60);
  EXPECT_EQ(get.code, 0) << get.out << get.err;
  EXPECT_EQ(get.out, "10\n") << get.err;
  const Result same = Exec({kBin, "swap", "amsmc-ssosm", "--tag", tag, "--security", pki, "--timeout", "30"}, 60);
  EXPECT_EQ(same.code, 1) << same.out << same.err;  // refused by the plant: it answered
  EXPECT_NE((same.out + same.err).find("already"), std::string::npos) << same.out << same.err;
  const Result get_blind = Exec({kBin, "param", "get", "controller.gamma", "--tag", tag, "--timeout", "1"});
  EXPECT_EQ(get_blind.code, 3) << get_blind.out << get_blind.err;
  const Result bad = Exec({kBin, "swap", "pid", "--security", pki});
  EXPECT_EQ(bad.code, 2) << bad.err;
  EXPECT_NE(bad.err.find("--security needs --tag T or --domain N"), std::string::npos) << bad.err;
  ::kill(launch.pid, SIGINT);
  Wait(&launch, 10);
}

// ================================================================== pure parts

using quadsmc::dds::Incompatibilities;
using quadsmc::dds::QosView;

TEST(HealthQos, RequestedVersusOfferedRules) {
  QosView w = QosView::Defaults(true);
  QosView r = QosView::Defaults(false);
  EXPECT_TRUE(Incompatibilities(w, r).empty());
  r.reliability = QosView::Reliability::kReliable;
  EXPECT_TRUE(Incompatibilities(w, r).empty());
  w.reliability = QosView::Reliability::kBestEffort;
  ASSERT_EQ(Incompatibilities(w, r).size(), 1u);
  EXPECT_EQ(Incompatibilities(w, r)[0].policy, "RELIABILITY");
  w = QosView::Defaults(true);
  r = QosView::Defaults(false);
  r.durability = QosView::Durability::kTransientLocal;
  ASSERT_EQ(Incompatibilities(w, r).size(), 1u);
  EXPECT_EQ(Incompatibilities(w, r)[0].policy_id, 2u);
  r = QosView::Defaults(false);
  r.deadline = std::chrono::milliseconds(10);
  EXPECT_EQ(Incompatibilities(w, r).at(0).policy, "DEADLINE");
  w.deadline = std::chrono::milliseconds(5);
  EXPECT_TRUE(Incompatibilities(w, r).empty());
  r = QosView::Defaults(false);
  r.ownership = QosView::Ownership::kExclusive;
  EXPECT_EQ(Incompatibilities(w, r).at(0).policy, "OWNERSHIP");
  r = QosView::Defaults(false);
  r.liveliness = QosView::Liveliness::kManualByTopic;
  r.lease = std::chrono::milliseconds(100);
  EXPECT_EQ(Incompatibilities(w, r).at(0).policy, "LIVELINESS");
  r = QosView::Defaults(false);
  r.partitions = {"a*"};
  w.partitions = {"abc"};
  EXPECT_TRUE(Incompatibilities(w, r).empty());
  w.partitions = {"x"};
  EXPECT_EQ(Incompatibilities(w, r).at(0).policy, "PARTITION");
  w = QosView::Defaults(true);
  r = QosView::Defaults(false);
  w.data_representation = {2};
  r.data_representation = {0};
  EXPECT_EQ(Incompatibilities(w, r).at(0).policy, "DATA_REPRESENTATION");
  // What the nodes use matches what the tools request.
  const QosView data = QosView::Of(quadsmc::dds::Qos().Reliable().KeepAll(), true);
  const QosView tap = QosView::Of(quadsmc::dds::Qos().BestEffort().KeepLast(64), false);
  EXPECT_TRUE(Incompatibilities(data, tap).empty());
}

TEST(HealthFields, TablesCoverEveryByteOfTheWireStructs) {
  using namespace quadsmc::health;
  const std::map<TopicId, std::size_t> sizes = {
      {TopicId::kPlantState, sizeof(quadsmc_msg_PlantState)}, {TopicId::kReference, sizeof(quadsmc_msg_Reference)},
      {TopicId::kDisturbance, sizeof(quadsmc_msg_Disturbance)}, {TopicId::kCommand, sizeof(quadsmc_msg_Command)},
      {TopicId::kTelemetry, sizeof(quadsmc_msg_Telemetry)}, {TopicId::kStatus, sizeof(quadsmc_msg_Status)}};
  for (const auto& [id, size] : sizes) {
    std::vector<int> covered(size, 0);
    for (const Field& f : FieldsOf(id)) {
      ASSERT_LE(f.offset + f.size, size) << f.name;
      for (std::size_t i = 0; i < f.size; ++i) ++covered[f.offset + i];
    }
    // Uncovered bytes may only be alignment padding (< 8 in a row) before an 8-byte member.
    std::size_t run = 0;
    for (std::size_t i = 0; i < size; ++i) {
      EXPECT_LE(covered[i], 1) << TopicName(id) << " byte " << i;
      run = covered[i] == 0 ? run + 1 : 0;
      EXPECT_LT(run, 8u) << TopicName(id) << ": a member is missing from tools/health/src/health_fields.cpp near byte " << i;
    }
  }
  quadsmc_msg_PlantState s{};
  s.tick = 42;
  s.x = 0.1;
  for (const Field& f : FieldsOf(TopicId::kPlantState)) {
    if (f.name == "tick") {
      EXPECT_EQ(FormatField(&s, f), "42");
    }
    if (f.name == "x") {
      EXPECT_EQ(FormatField(&s, f), "0.1");
    }
  }
  EXPECT_EQ(ParseTopic("quadsmc_PlantState"), TopicId::kPlantState);
  EXPECT_EQ(ParseTopic("telemetry"), TopicId::kTelemetry);
  EXPECT_FALSE(ParseTopic("Nope").has_value());
}

/// A synthetic snapshot: the assessment rules without DDS.
struct Synthetic {
  quadsmc::health::Snapshot s;
  std::int64_t now = 1'000'000'000'000LL;
  Synthetic() {
    s.now_ns = now;
    s.local_host = "here";
  }
  quadsmc::health::ProcessTrack& Add(int role, int pid, double age_s, std::int64_t tick, const char* host = "remote") {
    auto& p = s.processes[{1, role, pid}];
    p.last.vehicle_id = 1;
    p.last.role = role;
    p.last.pid = pid;
    p.last.state = 2;
    p.last.tick = tick;
    p.last.t = static_cast<double>(tick) * 1e-3;
    p.last.waiting_role = -1;
    p.last.waiting_tick = -1;
    p.last.variant = role == 3 ? 0 : -1;
    p.last.wall_rate_hz = 1000;
    p.last.host = host;
    p.last.version = "1";
    p.last.config_hash = "h";
    p.last_src_ns = now - static_cast<std::int64_t>(age_s * 1e9);
    p.last_recv_ns = p.last_src_ns;
    p.samples = 1;
    p.history.push_back({p.last_src_ns, p.last_recv_ns, tick, p.last.t, 0, 2});
    return p;
  }
};

TEST(HealthAssess, AStoppedControllerHoldsTheLockstep) {
  using namespace quadsmc::health;
  Synthetic x;
  x.Add(0, 10, 1.2, 5000);  // plant: no progress for 1.2 s
  x.Add(1, 11, 0.1, 6000);
  x.Add(2, 12, 0.1, 6000);
  x.Add(3, 13, 1.1, 4990);  // controller silent
  x.Add(4, 14, 0.1, 4990);
  const Report r = Assess(x.s, true);
  EXPECT_EQ(ExitCodeOf(r), 4);
  ASSERT_EQ(r.vehicles.size(), 1u);
  EXPECT_NE(r.vehicles[0].stall.find("controller pid 13"), std::string::npos) << r.vehicles[0].stall;
  for (const ProcessReport& p : r.processes) {
    if (std::get<1>(p.key) == 3) {
      EXPECT_EQ(p.level, Level::kStale);
    }
    if (std::get<1>(p.key) == 0) {
      EXPECT_EQ(p.level, Level::kError);
    }
    if (std::get<1>(p.key) == 1) {
      EXPECT_EQ(p.level, Level::kOk);
    }
  }
}

TEST(HealthAssess, APlantThatHeartbeatsWhileBlockedIsStalledOnlyPastTheBound) {
  using namespace quadsmc::health;
  for (const double waited : {0.2, 1.3}) {
    Synthetic x;
    auto& plant = x.Add(0, 10, 0.05, 5000);  // fresh Status: it heartbeats while it waits
    plant.last.waiting_role = 3;
    plant.last.waiting_tick = 5000;
    plant.last.waiting_s = waited;
    x.Add(1, 11, 0.1, 6000);
    x.Add(2, 12, 0.1, 6000);
    x.Add(3, 13, 0.1, 4990);  // alive, but it has not answered step 5000
    x.Add(4, 14, 0.1, 4990);
    const Report r = Assess(x.s, true);
    ASSERT_EQ(r.vehicles.size(), 1u);
    if (waited < kStallS) {
      EXPECT_TRUE(r.vehicles[0].stall.empty()) << r.vehicles[0].stall;
      continue;
    }
    EXPECT_EQ(ExitCodeOf(r), 4);
    EXPECT_NE(r.vehicles[0].stall.find("controller pid 13"), std::string::npos) << r.vehicles[0].stall;
    for (const ProcessReport& p : r.processes) {
      if (std::get<1>(p.key) == 0) {
        EXPECT_EQ(p.level, Level::kError);
      }
    }
  }
}

TEST(HealthAssess, ARestartedControllerShowsItsRestartCountTimeAndCause) {
  using namespace quadsmc::health;
  Synthetic x;
  x.Add(0, 10, 0.05, 5000);
  x.Add(1, 11, 0.05, 5000);
  x.Add(2, 12, 0.05, 5000);
  auto& c = x.Add(3, 13, 0.05, 5000);
  // As RestartNote writes it, with a pinned-sources note after it (Bus::PublishStatus).
  const std::string note = "restarted 2/10 at 15:02:01.345 UTC: pid 811 was killed by signal 9 (Killed) at step 4608";
  c.last.detail = note + "; rejected 3 sample(s) from 1 unpinned writer(s): Command 01:02 x3;";
  x.Add(4, 14, 0.05, 5000);
  const Report r = Assess(x.s, false);
  bool seen = false;
  for (const ProcessReport& p : r.processes) {
    if (std::get<1>(p.key) != 3) {
      EXPECT_FALSE(p.restart.has_value());
      continue;
    }
    seen = true;
    ASSERT_TRUE(p.restart.has_value()) << p.detail;
    EXPECT_EQ(p.restart->count, 2);
    EXPECT_EQ(p.restart->limit, 10);
    EXPECT_EQ(p.restart->at_utc, "15:02:01.345 UTC");
    EXPECT_EQ(p.restart->cause, "pid 811 was killed by signal 9 (Killed) at step 4608");
    EXPECT_NE(std::find(p.reasons.begin(), p.reasons.end(), note), p.reasons.end());
  }
  EXPECT_TRUE(seen);
  const nlohmann::json j = nlohmann::json::parse(ReportJson(x.s, r, 0));
  bool in_json = false;
  for (const auto& p : j["processes"]) {
    if (p["role"] != "controller") {
      EXPECT_TRUE(p["restart"].is_null()) << p.dump();
      continue;
    }
    in_json = true;
    EXPECT_EQ(p["restart"]["count"], 2) << p.dump();
    EXPECT_EQ(p["restart"]["limit"], 10);
    EXPECT_EQ(p["restart"]["at_utc"], "15:02:01.345 UTC");
    EXPECT_EQ(p["restart"]["cause"], "pid 811 was killed by signal 9 (Killed) at step 4608");
  }
  EXPECT_TRUE(in_json);
  EXPECT_FALSE(ParseRestartNote("rejoining: withholds its commands until another variant is applied"));
  EXPECT_FALSE(ParseRestartNote(""));
}

TEST(HealthAssess, MissingRoleAndFrozenDisturbance) {
  using namespace quadsmc::health;
  Synthetic x;
  x.Add(0, 10, 0.9, 5000);
  x.Add(2, 12, 2.0, 5000);  // disturbance silent
  x.Add(3, 13, 0.1, 5000);
  x.Add(4, 14, 0.1, 4990);
  const Report r = Assess(x.s, false);
  ASSERT_EQ(r.vehicles.size(), 1u);
  const auto& why = r.vehicles[0].reasons;
  EXPECT_NE(std::find(why.begin(), why.end(), "no guidance process in the domain"), why.end());
  EXPECT_NE(r.vehicles[0].stall.find("disturbance pid 12"), std::string::npos) << r.vehicles[0].stall;
}

TEST(HealthAssess, ClockSkewAndQosMismatchAreFindings) {
  using namespace quadsmc::health;
  Synthetic x;
  for (int role = 0; role < 5; ++role) {
    auto& p = x.Add(role, 10 + role, 0.05, role == 1 || role == 2 ? 6000 : 5000, role == 3 ? "far" : "remote");
    // Two live samples from each host: "far" is received 80 ms after its source stamp.
    const std::int64_t lag = role == 3 ? 80'000'000 : 200'000;
    p.history.clear();
    for (int i = 0; i < 2; ++i) {
      const std::int64_t src = x.now - 500'000'000 + i * 250'000'000;
      p.history.push_back({src, src + lag, 5000, 5.0, 0, 2});
    }
    p.samples = 3;
    p.last_src_ns = p.history.back().src_ns;
    p.participant = quadsmc::dds::Guid{};
    p.participant->v[0] = static_cast<std::uint8_t>(role + 1);
  }
  // The plant's PlantState writer is volatile; a reader of the controller requests durability.
  quadsmc::dds::EndpointInfo w;
  w.writer = true;
  w.topic = "quadsmc_PlantState";
  w.type = "quadsmc::msg::PlantState";
  w.qos = QosView::Defaults(true);
  w.participant.v[0] = 1;
  w.guid.v[0] = 1;
  w.guid.v[15] = 2;
  quadsmc::dds::EndpointInfo r = w;
  r.writer = false;
  r.qos = QosView::Defaults(false);
  r.qos.durability = QosView::Durability::kTransientLocal;
  r.participant.v[0] = 4;
  r.guid.v[0] = 4;
  x.s.writers[w.guid] = w;
  x.s.readers[r.guid] = r;
  const Report rep = Assess(x.s, true);
  bool skew = false, qos = false;
  for (const Finding& f : rep.findings) {
    if (f.area == "clock" && f.level == Level::kWarn && f.what.find("far") != std::string::npos) skew = true;
    if (f.area == "qos" && f.level == Level::kError && f.what.find("DURABILITY") != std::string::npos &&
        f.what.find("controller pid 13") != std::string::npos && f.what.find("plant pid 10") != std::string::npos) {
      qos = true;
    }
  }
  EXPECT_TRUE(skew);
  EXPECT_TRUE(qos);  // between two roles: the simulation itself is broken
  EXPECT_NEAR(rep.clock_offset_s.at("far"), 0.08, 1e-9);
}

TEST(HealthAssess, HealthyRemoteRunIsOk) {
  using namespace quadsmc::health;
  Synthetic x;
  for (int role = 0; role < 5; ++role) x.Add(role, 10 + role, 0.05, role == 1 || role == 2 ? 6000 : 5000);
  const Report r = Assess(x.s, false);
  EXPECT_EQ(ExitCodeOf(r), 0);
  for (const ProcessReport& p : r.processes) EXPECT_EQ(p.level, Level::kOk) << p.role;
  Synthetic none;
  EXPECT_EQ(ExitCodeOf(Assess(none.s, false)), 5);
}

}  // namespace
