// quadsmc launch with real processes over the real Cyclone DDS (no mocks): equivalence with the
// in-process run, failures named, no hang and no orphan, concurrent launches isolated.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <algorithm>
#include <cstdlib>
#include <fcntl.h>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

const std::string kBin = std::string(QUADSMC_BINARY_DIR) + "/bin/quadsmc";
const std::string kPaper = std::string(QUADSMC_SOURCE_DIR) + "/configs/paper.yaml";

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Proc {
  pid_t pid{-1};
  std::string log;  // stdout + stderr
};

/// Kills a still-running launcher when a test leaves early (its children follow it: they run
/// with PR_SET_PDEATHSIG), so a failed assertion never leaves a simulation behind.
struct KillOnExit {
  pid_t pid;
  ~KillOnExit() {
    if (pid > 0 && ::kill(pid, SIGKILL) == 0) ::waitpid(pid, nullptr, 0);
  }
};

Proc Start(const std::vector<std::string>& args, const std::string& log) {
  Proc p;
  p.log = log;
  p.pid = ::fork();
  if (p.pid == 0) {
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

/// Waits for the process; returns its exit code, or -1 on timeout (then kills it).
int Wait(const Proc& p, double timeout_s) {
  const auto t0 = std::chrono::steady_clock::now();
  while (true) {
    int st = 0;
    if (::waitpid(p.pid, &st, WNOHANG) == p.pid) {
      return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    }
    if (std::chrono::steady_clock::now() - t0 > std::chrono::duration<double>(timeout_s)) {
      ::kill(p.pid, SIGKILL);
      ::waitpid(p.pid, &st, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

Proc Launch(const std::string& out, const std::vector<std::string>& sets = {}) {
  std::vector<std::string> args = {kBin, "launch", kPaper, "--out", out};
  for (const std::string& s : sets) {
    args.push_back("--set");
    args.push_back(s);
  }
  return Start(args, out + ".log");
}

int Sim(const std::string& out, const std::vector<std::string>& sets = {}) {
  std::vector<std::string> args = {kBin, "sim", kPaper, "--out", out, "--no-figures"};
  for (const std::string& s : sets) {
    args.push_back("--set");
    args.push_back(s);
  }
  return Wait(Start(args, out + ".log"), 120);
}

/// The pid the launcher printed for a role ("launch: started quadsmc-ROLE pid N").
pid_t PidOf(const std::string& log, const std::string& role) {
  const std::regex re("started quadsmc-" + role + "(\\[[a-z-]*\\])? pid ([0-9]+)");
  std::smatch m;
  const std::string text = Slurp(log);
  if (std::regex_search(text, m, re)) return static_cast<pid_t>(std::stol(m[2]));
  return -1;
}

std::vector<pid_t> AllPids(const std::string& log) {
  std::vector<pid_t> pids;
  for (const char* r : {"plant", "guidance", "disturbance", "controller", "monitor"}) {
    pids.push_back(PidOf(log, r));
  }
  return pids;
}

bool Alive(pid_t pid) { return pid > 0 && (::kill(pid, 0) == 0 || errno != ESRCH); }

/// Waits until the launch log shows the run stepping (a progress line), at most `timeout_s`.
bool WaitRunning(const std::string& log, double timeout_s) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(timeout_s)) {
    if (Slurp(log).find("launch: step ") != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

/// Waits until `path` holds more than `lines` lines (it only grows while a run logs).
bool WaitLines(const std::string& path, long long lines, double timeout_s) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(timeout_s)) {
    const std::string text = Slurp(path);
    if (std::count(text.begin(), text.end(), '\n') > lines) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

std::string Tmp(const std::string& name) {
  return ::testing::TempDir() + "/quadsmc_sys_" + std::to_string(::getpid()) + "_" + name;
}

TEST(Launch, PaperScenarioIsByteIdenticalToTheInProcessRun) {
  const std::string in = Tmp("inproc");
  const std::string dist = Tmp("dist");
  ASSERT_EQ(Sim(in), 0) << Slurp(in + ".log");
  const Proc p = Launch(dist);
  KillOnExit guard_p{p.pid};
  ASSERT_EQ(Wait(p, 120), 0) << Slurp(p.log);
  const std::string a = Slurp(in + "/telemetry.csv");
  const std::string b = Slurp(dist + "/telemetry.csv");
  EXPECT_GT(a.size(), 1000000u);
  EXPECT_TRUE(a == b) << "distributed telemetry differs from the in-process run";
  const std::string summary = Slurp(dist + "/summary.json");
  EXPECT_NE(summary.find("\"run\": \"distributed\""), std::string::npos);
  EXPECT_NE(summary.find("\"pass\": true"), std::string::npos);
  for (int i = 2; i <= 5; ++i) {
    EXPECT_TRUE(std::ifstream(dist + "/fig" + std::to_string(i) + ".png").good());
  }
  for (pid_t pid : AllPids(p.log)) EXPECT_FALSE(Alive(pid)) << pid;
}

TEST(Launch, TwoConcurrentLaunchesDoNotMix) {
  const std::vector<std::string> a_sets = {"scenario.duration_s=4"};
  const std::vector<std::string> b_sets = {"scenario.duration_s=4", "controller.gamma=20"};
  const std::string a = Tmp("conc_a");
  const std::string b = Tmp("conc_b");
  const Proc pa = Launch(a, a_sets);
  KillOnExit guard_pa{pa.pid};
  const Proc pb = Launch(b, b_sets);
  KillOnExit guard_pb{pb.pid};
  ASSERT_EQ(Wait(pa, 120), 0) << Slurp(pa.log);
  ASSERT_EQ(Wait(pb, 120), 0) << Slurp(pb.log);
  ASSERT_EQ(Sim(a + "_ref", a_sets), 0);
  ASSERT_EQ(Sim(b + "_ref", b_sets), 0);
  EXPECT_TRUE(Slurp(a + "/telemetry.csv") == Slurp(a + "_ref/telemetry.csv"));
  EXPECT_TRUE(Slurp(b + "/telemetry.csv") == Slurp(b + "_ref/telemetry.csv"));
  EXPECT_FALSE(Slurp(a + "/telemetry.csv") == Slurp(b + "/telemetry.csv"));
}

TEST(Launch, KilledRoleEndsTheRunNamingItWithoutOrphans) {
  const std::string out = Tmp("kill9");
  const Proc p = Launch(out, {"variants.standbys=[]"});  // no standby to fail over to
  KillOnExit guard_p{p.pid};
  ASSERT_TRUE(WaitRunning(p.log, 60)) << Slurp(p.log);
  const pid_t victim = PidOf(p.log, "controller");
  ASSERT_GT(victim, 0);
  const std::vector<pid_t> pids = AllPids(p.log);
  ASSERT_EQ(::kill(victim, SIGKILL), 0);
  const int rc = Wait(p, 120);  // a hang guard only: the stop's latency is bench/failover.sh's
  const std::string log = Slurp(p.log);
  EXPECT_EQ(rc, 3) << log;
  EXPECT_NE(log.find("error: quadsmc-controller[amsmc-ssosm] (pid " + std::to_string(victim) +
                     ") was killed by signal 9"), std::string::npos) << log;
  for (pid_t pid : pids) EXPECT_FALSE(Alive(pid)) << "orphan " << pid;
}

TEST(Launch, StoppedRoleTripsTheWatchdogWhichNamesIt) {
  const std::string out = Tmp("sigstop");
  const Proc p = Launch(out, {"variants.standbys=[]"});
  KillOnExit guard_p{p.pid};
  ASSERT_TRUE(WaitRunning(p.log, 60)) << Slurp(p.log);
  const pid_t victim = PidOf(p.log, "controller");
  const std::vector<pid_t> pids = AllPids(p.log);
  ASSERT_EQ(::kill(victim, SIGSTOP), 0);
  const int rc = Wait(p, 120);
  const std::string log = Slurp(p.log);
  EXPECT_EQ(rc, 3) << log;
  EXPECT_NE(log.find("lockstep stalled at step"), std::string::npos) << log;
  EXPECT_NE(log.find("held up by controller"), std::string::npos) << log;
  for (pid_t pid : pids) EXPECT_FALSE(Alive(pid)) << "orphan " << pid;
}

TEST(Launch, SigtermStopsEveryChild) {
  const std::string out = Tmp("sigterm");
  const Proc p = Launch(out);
  KillOnExit guard_p{p.pid};
  ASSERT_TRUE(WaitRunning(p.log, 60)) << Slurp(p.log);
  const std::vector<pid_t> pids = AllPids(p.log);
  ASSERT_EQ(::kill(p.pid, SIGTERM), 0);
  const int rc = Wait(p, 120);
  EXPECT_EQ(rc, 130) << Slurp(p.log);
  for (pid_t pid : pids) EXPECT_FALSE(Alive(pid)) << "orphan " << pid;
}

TEST(Launch, RealtimeModePacesToTheWallClockAndReportsMisses) {
  const std::string out = Tmp("realtime");
  const auto t0 = std::chrono::steady_clock::now();
  const Proc p = Launch(out, {"scenario.mode=realtime", "scenario.duration_s=3"});
  KillOnExit guard_p{p.pid};
  const int rc = Wait(p, 120);
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(rc == 0 || rc == 1) << Slurp(p.log);
  // A lower bound only, which load cannot break: 3 simulated seconds at speed factor 1 cannot
  // finish sooner. The achieved rate and the misses are bench/lockstep.sh's figures.
  EXPECT_GT(took, 3.0);
  const std::string summary = Slurp(out + "/summary.json");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(summary, m, std::regex("\"achieved_rate_hz\": ([0-9.e+-]+)")))
      << summary;
  EXPECT_GT(std::stod(m[1]), 0.0) << summary;
  ASSERT_TRUE(std::regex_search(summary, m, std::regex("\"misses\": ([0-9-]+)"))) << summary;
  EXPECT_GE(std::stol(m[1]), 0);
  EXPECT_LE(std::stol(m[1]), 3000) << "more misses than steps";
  EXPECT_NE(Slurp(p.log).find("real time: "), std::string::npos);
}

TEST(Launch, SecuredRunIsByteIdenticalToTheUnsecuredOne) {
  // DDS Security on (authentication, access control, encryption): same numbers, bit for bit.
  const std::string pki = Tmp("pki");
  ASSERT_EQ(Wait(Start({kBin, "security", "init", pki}, pki + ".log"), 60), 0) << Slurp(pki + ".log");
  const std::vector<std::string> sets = {"scenario.duration_s=5"};
  const std::string plain = Tmp("plain5");
  ASSERT_EQ(Sim(plain, sets), 0);
  const std::string sec = Tmp("secured");
  const Proc p = Launch(sec, {"scenario.duration_s=5", "security.dir=" + pki});
  KillOnExit guard_p{p.pid};
  ASSERT_EQ(Wait(p, 120), 0) << Slurp(p.log);
  EXPECT_TRUE(Slurp(plain + "/telemetry.csv") == Slurp(sec + "/telemetry.csv"));
}

/// Fault behaviour of each role under kill -9 (docs/faults.md): the run stops with exit 3 naming
/// the role, nothing is left behind, telemetry.csv holds complete rows only, and summary.json
/// says the run was cut short.
class KilledRole : public ::testing::TestWithParam<const char*> {};

TEST_P(KilledRole, StopsTheRunNamingItAndLosesNoLoggedRow) {
  const std::string role = GetParam();
  const std::string out = Tmp("kill_" + role);
  const Proc p = Launch(out, {"variants.standbys=[]"});
  KillOnExit guard_p{p.pid};
  ASSERT_TRUE(WaitRunning(p.log, 60)) << Slurp(p.log);
  ASSERT_TRUE(WaitLines(out + "/telemetry.csv", 150, 120)) << Slurp(p.log);  // rows to keep
  const pid_t victim = PidOf(p.log, role);
  ASSERT_GT(victim, 0);
  const std::vector<pid_t> pids = AllPids(p.log);
  ASSERT_EQ(::kill(victim, SIGKILL), 0);
  const int rc = Wait(p, 120);
  const std::string log = Slurp(p.log);
  EXPECT_EQ(rc, 3) << log;
  EXPECT_NE(log.find("error: quadsmc-" + role), std::string::npos) << log;
  for (pid_t pid : pids) EXPECT_FALSE(Alive(pid)) << "orphan " << pid;
  // Every row is complete: the header's column count, consecutive steps from 0.
  std::ifstream csv(out + "/telemetry.csv");
  std::string header;
  std::getline(csv, header);
  const auto cols = std::count(header.begin(), header.end(), ',');
  long long rows = 0;
  for (std::string line; std::getline(csv, line); ++rows) {
    ASSERT_EQ(std::count(line.begin(), line.end(), ','), cols) << "row " << rows << ": " << line;
    ASSERT_EQ(std::stoll(line.substr(0, line.find(','))), rows);
  }
  EXPECT_GT(rows, 100);
  const std::string summary = Slurp(out + "/summary.json");
  EXPECT_NE(summary.find("\"cut_short\": true"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"rows_logged\": " + std::to_string(rows)), std::string::npos) << summary;
}

INSTANTIATE_TEST_SUITE_P(EveryRole, KilledRole,
                         ::testing::Values("plant", "guidance", "disturbance", "monitor"));

TEST(Launch, InvalidCommandsAreHeldThenTheRunStopsNamingTheSender) {
  // A lateral force without the terminal guard drives u1 past 1e6 m/s^2 (E11): the plant rejects
  // those commands, holds the last valid one 10 steps, then stops naming the controller.
  const std::string out = Tmp("invalid");
  const Proc p = Launch(out, {"variants.standbys=[]", "controller.terminal.enabled=false",
                              "disturbance.wind_y=[{amplitude: 0.05, frequency_hz: 0, phase: 1.5707963267948966}]"});
  KillOnExit guard_p{p.pid};
  EXPECT_EQ(Wait(p, 120), 3);
  const std::string log = Slurp(p.log);
  EXPECT_NE(log.find("rejected Command("), std::string::npos) << log;
  EXPECT_NE(log.find("controller amsmc-ssosm sent 11 invalid commands in a row"), std::string::npos)
      << log;
  // The held steps never integrated the invalid values: the state stayed finite.
  EXPECT_EQ(Slurp(out + "/telemetry.csv").find("inf"), std::string::npos);
  EXPECT_NE(Slurp(out + "/summary.json").find("\"cut_short\": true"), std::string::npos);
}

TEST(Launch, BadConfigStartsNothing) {
  const std::string out = Tmp("badcfg");
  const Proc p = Launch(out, {"controller.k0=-1"});
  KillOnExit guard_p{p.pid};
  EXPECT_EQ(Wait(p, 120), 2);
  const std::string log = Slurp(p.log);
  EXPECT_NE(log.find("controller.k0: must be > 0"), std::string::npos) << log;
  EXPECT_EQ(log.find("started"), std::string::npos) << log;
}

}  // namespace
