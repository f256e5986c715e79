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
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "quadsmc/record/mcap.hpp"
#include "../support/process.hpp"

namespace {

const std::string kBin = std::string(QUADSMC_BINARY_DIR) + "/bin/quadsmc";
const std::string kPaper = std::string(QUADSMC_SOURCE_DIR) + "/configs/paper.yaml";

using quadsmc::testing::Slurp;

struct Proc {
  pid_t pid{-1};
  std::string log;  // stdout + stderr
};

// KillOnExit: a still-running launcher is killed when a test leaves early (its children follow
// it: they run with PR_SET_PDEATHSIG), so a failed assertion never leaves a simulation behind.
using quadsmc::testing::KillOnExit;

Proc Start(const std::vector<std::string>& args, const std::string& log) {
  return {quadsmc::testing::StartLogged(args, log), log};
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
  // run.mcap: the roles' parts merged by launch are the bytes sim writes (docs/recording.md).
  const std::string ma = Slurp(in + "/run.mcap");
  const std::string mb = Slurp(dist + "/run.mcap");
  EXPECT_GT(ma.size(), 1000000u);
  EXPECT_TRUE(ma == mb) << "the launch's run.mcap differs from sim's (" << ma.size() << " vs "
                        << mb.size() << " bytes)";
  EXPECT_NE(::access((dist + "/run.parts").c_str(), F_OK), 0) << "the role parts were left behind";
  const std::string summary = Slurp(dist + "/summary.json");
  EXPECT_NE(summary.find("\"run\": \"distributed\""), std::string::npos);
  EXPECT_NE(summary.find("\"pass\": true"), std::string::npos);
  for (int i = 2; i <= 5; ++i) {
    EXPECT_TRUE(std::ifstream(dist + "/fig" + std::to_string(i) + ".png").good());
  }
  for (pid_t pid : AllPids(p.log)) EXPECT_FALSE(Alive(pid)) << pid;
}

// The square waypoint mission (position feedback: the guidance answers each PlantState, and the
// monitor recomputes the reference for the feasibility flag) is byte-identical to the in-process
// run, passes, and draws its path figures.
TEST(Launch, SquareWaypointMissionIsByteIdenticalToTheInProcessRun) {
  const std::string square = std::string(QUADSMC_SOURCE_DIR) + "/configs/square.yaml";
  const std::string in = Tmp("sq_inproc");
  const std::string dist = Tmp("sq_dist");
  const Proc s = Start({kBin, "sim", square, "--out", in, "--no-figures"}, in + ".log");
  ASSERT_EQ(Wait(s, 120), 0) << Slurp(s.log);
  const Proc p = Start({kBin, "launch", square, "--out", dist}, dist + ".log");
  KillOnExit guard_p{p.pid};
  ASSERT_EQ(Wait(p, 180), 0) << Slurp(p.log);
  const std::string a = Slurp(in + "/telemetry.csv");
  EXPECT_GT(a.size(), 1000000u);
  EXPECT_TRUE(a == Slurp(dist + "/telemetry.csv")) << "distributed telemetry differs";
  EXPECT_NE(Slurp(dist + "/summary.json").find("\"pass\": true"), std::string::npos);
  for (const char* f : {"/path.png", "/cross_track.png"}) {
    EXPECT_TRUE(std::ifstream(dist + f).good()) << f;
  }
}

/// Two launches at once, 4 s each, `extra` added to both, the second with another gain: each
/// run's telemetry equals its in-process run and the two differ. Returns the two launch logs.
std::pair<std::string, std::string> TwoConcurrentLaunchesEqualTheirSims(const std::string& name,
                                                                       const std::vector<std::string>& extra) {
  std::vector<std::string> a_sets = extra;
  a_sets.push_back("scenario.duration_s=4");
  std::vector<std::string> b_sets = a_sets;
  b_sets.push_back("controller.gamma=20");
  const std::string a = Tmp(name + "_a");
  const std::string b = Tmp(name + "_b");
  const Proc pa = Launch(a, a_sets);
  KillOnExit guard_pa{pa.pid};
  const Proc pb = Launch(b, b_sets);
  KillOnExit guard_pb{pb.pid};
  EXPECT_EQ(Wait(pa, 120), 0) << Slurp(pa.log);
  EXPECT_EQ(Wait(pb, 120), 0) << Slurp(pb.log);
  EXPECT_EQ(Sim(a + "_ref", a_sets), 0);
  EXPECT_EQ(Sim(b + "_ref", b_sets), 0);
  EXPECT_TRUE(Slurp(a + "/telemetry.csv") == Slurp(a + "_ref/telemetry.csv"));
  EXPECT_TRUE(Slurp(b + "/telemetry.csv") == Slurp(b + "_ref/telemetry.csv"));
  EXPECT_FALSE(Slurp(a + "/telemetry.csv") == Slurp(b + "/telemetry.csv"));
  return {pa.log, pb.log};
}

TEST(Launch, TwoConcurrentLaunchesDoNotMix) { TwoConcurrentLaunchesEqualTheirSims("conc", {}); }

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
  // Half speed: 2 ms of wall time per step leaves a loaded machine room to keep up.
  const Proc p = Launch(out, {"scenario.mode=realtime", "scenario.speed_factor=0.5", "scenario.duration_s=3"});
  KillOnExit guard_p{p.pid};
  const int rc = Wait(p, 120);
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(rc == 0 || rc == 1) << Slurp(p.log);
  // A lower bound only, which load cannot break: 3 simulated seconds at speed factor 0.5 cannot
  // finish sooner than 6 s. The achieved rate and the misses at 1 kHz are bench/failover.sh's.
  EXPECT_GT(took, 6.0);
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

// Messages per topic of an MCAP file, each topic's payloads sorted (the order of samples from
// several writers of one topic depends on the wire; the multiset does not).
std::map<std::string, std::vector<std::string>> PayloadsByTopic(const std::string& path,
                                                                std::string* error) {
  std::map<std::string, std::vector<std::string>> out;
  const quadsmc::record::ReadResult r = quadsmc::record::ReadFile(
      path, [&](const quadsmc::record::Channel& ch, const quadsmc::record::MessageView& m) {
        out[ch.topic].emplace_back(reinterpret_cast<const char*>(m.data), m.size);
      });
  if (!r.ok) *error = r.error + " at byte " + std::to_string(r.error_offset);
  for (auto& [topic, list] : out) std::sort(list.begin(), list.end());
  return out;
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
  // run.mcap holds what the roles wrote until the run stopped: a valid file (the killed role's
  // part ends where its buffer was last written), named in the log.
  std::string error;
  const auto recorded = PayloadsByTopic(out + "/run.mcap", &error);
  EXPECT_TRUE(error.empty()) << error;
  EXPECT_NE(log.find("launch: wrote " + out + "/run.mcap"), std::string::npos) << log;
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

// ------------------------------------------------------------- dds.isolation: domain

/// The domain id a launch in domain isolation printed ("launch: DDS domain N"), -1 if none.
int DomainOf(const std::string& log) {
  const std::regex re("launch: DDS domain ([0-9]+) \\(dds.isolation: domain");
  std::smatch m;
  const std::string text = Slurp(log);
  return std::regex_search(text, m, re) ? std::stoi(m[1]) : -1;
}

/// Runs `cmd` (a shell line) and returns its exit code; its stdout + stderr go to *output.
int Shell(const std::string& cmd, std::string* output) {
  const std::string file = Tmp("shell_out");
  const int st = std::system((cmd + " >" + file + " 2>&1").c_str());
  *output = Slurp(file);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

TEST(LaunchDomainIsolation, PaperRunIsByteIdenticalToTheInProcessRun) {
  const std::string in = Tmp("dom_inproc");
  const std::string dist = Tmp("dom_dist");
  ASSERT_EQ(Sim(in), 0) << Slurp(in + ".log");
  const Proc p = Launch(dist, {"dds.isolation=domain"});
  KillOnExit guard_p{p.pid};
  ASSERT_EQ(Wait(p, 120), 0) << Slurp(p.log);
  const std::string log = Slurp(p.log);
  const int domain = DomainOf(p.log);
  EXPECT_GE(domain, 1) << log;
  // Every role joined that domain without a discovery tag.
  EXPECT_NE(log.find("quadsmc-plant: role=plant"), std::string::npos) << log;
  EXPECT_NE(log.find("domain=" + std::to_string(domain) + " tag=(none: domain isolation)"),
            std::string::npos) << log;
  EXPECT_EQ(log.find("(tag quadsmc-"), std::string::npos) << log;
  // The launcher, on that domain, saw the plant step (its progress lines come from the plant's
  // Status): the roles are on the printed domain, not on dds.domain.
  EXPECT_NE(log.find("launch: step "), std::string::npos) << log;
  const std::string a = Slurp(in + "/telemetry.csv");
  const std::string b = Slurp(dist + "/telemetry.csv");
  EXPECT_GT(a.size(), 1000000u);
  EXPECT_TRUE(a == b) << "telemetry in domain isolation differs from the in-process run";
  for (pid_t pid : AllPids(p.log)) EXPECT_FALSE(Alive(pid)) << pid;
}

TEST(LaunchDomainIsolation, TwoConcurrentLaunchesPickDifferentDomainsAndDoNotMix) {
  const auto [log_a, log_b] = TwoConcurrentLaunchesEqualTheirSims("dconc", {"dds.isolation=domain"});
  const int da = DomainOf(log_a);
  const int db = DomainOf(log_b);
  EXPECT_GE(da, 1) << Slurp(log_a);
  EXPECT_GE(db, 1) << Slurp(log_b);
  EXPECT_NE(da, db) << "both launches ran on domain " << da;
}

TEST(LaunchDomainIsolation, ToolsFindTheRunByDomainAndAHeldDomainIsRefused) {
  const std::string out = Tmp("dom_tools");
  // Real time at half speed: the run lasts long enough for the tools (the deadline is a hang guard).
  const Proc p = Launch(out, {"dds.isolation=domain", "scenario.mode=realtime",
                              "scenario.speed_factor=0.5", "scenario.duration_s=8"});
  KillOnExit guard_p{p.pid};
  ASSERT_TRUE(WaitRunning(p.log, 60)) << Slurp(p.log);
  const int domain = DomainOf(p.log);
  ASSERT_GE(domain, 1) << Slurp(p.log);
  const std::string d = std::to_string(domain);
  EXPECT_NE(Slurp(p.log).find("quadsmc status --domain " + d), std::string::npos) << Slurp(p.log);
  std::string text;
  EXPECT_EQ(Shell("env -u CYCLONEDDS_URI " + kBin + " list --domain " + d + " --timeout 5", &text), 0) << text;
  EXPECT_NE(text.find("plant"), std::string::npos) << text;
  EXPECT_NE(text.find("monitor"), std::string::npos) << text;
  // The same domain with a tag (or another domain) finds nothing.
  EXPECT_EQ(Shell("env -u CYCLONEDDS_URI " + kBin + " list --domain " + d + " --tag nosuchtag --timeout 1", &text), 5) << text;
  // A second launch given that domain explicitly is refused before anything starts.
  const std::string second = Tmp("dom_held");
  const Proc q = Launch(second, {"dds.isolation=domain", "dds.domain=" + d});
  KillOnExit guard_q{q.pid};
  EXPECT_EQ(Wait(q, 60), 2);
  const std::string qlog = Slurp(q.log);
  EXPECT_NE(qlog.find("dds.domain: domain " + d + " is in use by another launch (pid " +
                      std::to_string(p.pid)), std::string::npos) << qlog;
  EXPECT_EQ(qlog.find("started"), std::string::npos) << qlog;
  // A swap by --domain reaches the plant.
  EXPECT_EQ(Shell("env -u CYCLONEDDS_URI " + kBin + " swap hover --domain " + d + " --timeout 10", &text), 0) << text;
  EXPECT_NE(text.find("swap: done: amsmc-ssosm -> hover effective at step"), std::string::npos) << text;
  EXPECT_GE(Wait(p, 120), 0) << Slurp(p.log);  // the verdict after a swap to hover may fail
}

TEST(LaunchDomainIsolation, BadIsolationAndTagWithDomainAreNamed) {
  const std::string out = Tmp("dom_bad");
  const Proc p = Launch(out, {"dds.isolation=vendor"});
  KillOnExit guard_p{p.pid};
  EXPECT_EQ(Wait(p, 60), 2);
  std::string log = Slurp(p.log);
  EXPECT_NE(log.find("dds.isolation: must be tag or domain (got 'vendor')"), std::string::npos) << log;
  std::string text;
  EXPECT_EQ(Shell(kBin + " launch " + kPaper + " --out " + out + " --set dds.isolation=domain --tag t1", &text), 2);
  EXPECT_NE(text.find("--tag t1: " + kPaper + " has dds.isolation: domain"), std::string::npos) << text;
  EXPECT_EQ(text.find("started"), std::string::npos) << text;
}

TEST(LaunchDomainIsolation, MultiHostConfigsCarryNoTag) {
  const std::string example = std::string(QUADSMC_SOURCE_DIR) + "/configs/multihost-example.yaml";
  std::string tagged;
  std::string untagged;
  ASSERT_EQ(Shell(kBin + " launch " + example + " --print-dds-config board", &tagged), 0) << tagged;
  ASSERT_EQ(Shell(kBin + " launch " + example + " --print-dds-config board --set dds.isolation=domain", &untagged), 0)
      << untagged;
  EXPECT_NE(tagged.find("<Tag>quadsmc</Tag>"), std::string::npos) << tagged;
  EXPECT_EQ(untagged.find("<Tag>"), std::string::npos) << untagged;
  EXPECT_NE(untagged.find("<Peer Address=\"192.168.50.20\"/>"), std::string::npos) << untagged;
}

}  // namespace


// `quadsmc record` attached to a lockstep launch of the paper scenario, and the launch's own
// `--record` run.mcap: every sample of every data topic is in each file (one PlantState per step, one Command per step and hot variant),
// and the payloads are byte for byte those of the in-process run's run.mcap (which the sim
// writes with the serializer the Cdr tests compare with Cyclone's wire bytes).
TEST(Launch, RecordOfALockstepPaperRunHoldsEverySampleByteEqualToTheSimsRunMcap) {
  const std::string in = Tmp("rec_inproc");
  const std::string dist = Tmp("rec_dist");
  const std::string file = Tmp("rec.mcap");
  const std::string tag = "quadsmc-rec-" + std::to_string(::getpid());
  ASSERT_EQ(Sim(in), 0) << Slurp(in + ".log");
  const Proc rec = Start({kBin, "record", "--tag", tag, "--out", file, "--timeout", "60"},
                         file + ".log");
  KillOnExit guard_r{rec.pid};
  // A second recorder splits its file every 3 MB (the whole run is about 12 MB).
  const std::string split = Tmp("rec_split.mcap");
  const Proc rec_split = Start({kBin, "record", "--tag", tag, "--out", split, "--timeout", "60",
                                "--split-size", "3"},
                               split + ".log");
  KillOnExit guard_s{rec_split.pid};
  const auto t0 = std::chrono::steady_clock::now();
  while ((Slurp(file + ".log").find("record: joined") == std::string::npos ||
          Slurp(split + ".log").find("record: joined") == std::string::npos) &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(30)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // launch --record starts a second recorder of its own, into DIST/run.mcap.
  const Proc p = Start({kBin, "launch", kPaper, "--out", dist, "--tag", tag, "--record"},
                       dist + ".log");
  KillOnExit guard_p{p.pid};
  ASSERT_EQ(Wait(p, 150), 0) << Slurp(p.log);
  ASSERT_EQ(Wait(rec, 60), 0) << Slurp(rec.log);
  std::string error;
  const auto simulated = PayloadsByTopic(in + "/run.mcap", &error);
  ASSERT_TRUE(error.empty()) << error;
  const std::string csv = Slurp(in + "/telemetry.csv");
  const auto steps = static_cast<std::size_t>(std::count(csv.begin(), csv.end(), '\n') - 1);
  ASSERT_GT(steps, 30000u);
  for (const std::string& path : {file, dist + "/run.mcap"}) {
    const auto recorded = PayloadsByTopic(path, &error);
    ASSERT_TRUE(error.empty()) << path << ": " << error;
    for (const char* topic : {"quadsmc_PlantState", "quadsmc_Reference", "quadsmc_Disturbance",
                              "quadsmc_Command", "quadsmc_Telemetry"}) {
      ASSERT_EQ(recorded.count(topic), 1u) << path << ": " << topic;
      const std::size_t per_step = std::string(topic) == "quadsmc_Command" ||
                                   std::string(topic) == "quadsmc_Telemetry" ? 2 : 1;  // + hover
      EXPECT_EQ(recorded.at(topic).size(), steps * per_step) << path << ": " << topic;
      EXPECT_TRUE(recorded.at(topic) == simulated.at(topic)) << path << ": " << topic
                                                             << ": payloads differ";
    }
    EXPECT_GT(recorded.count("quadsmc_Status"), 0u) << path;
  }
  EXPECT_NE(Slurp(rec.log).find("quadsmc_PlantState"), std::string::npos);  // the summary
  // The split recording: complete MCAP parts whose samples, in order, are those of the run.
  ASSERT_EQ(Wait(rec_split, 60), 0) << Slurp(rec_split.log);
  std::map<std::string, std::vector<std::string>> joined;
  int parts = 0;
  for (;; ++parts) {
    char suffix[32];
    std::snprintf(suffix, sizeof suffix, "_%03d.mcap", parts);
    const std::string part = split.substr(0, split.size() - 5) + suffix;
    if (!std::ifstream(part).good()) break;
    const auto payloads = PayloadsByTopic(part, &error);
    ASSERT_TRUE(error.empty()) << part << ": " << error;
    for (const auto& [topic, list] : payloads) {
      joined[topic].insert(joined[topic].end(), list.begin(), list.end());
    }
  }
  EXPECT_GE(parts, 3) << Slurp(rec_split.log);
  for (const char* topic : {"quadsmc_PlantState", "quadsmc_Command", "quadsmc_Telemetry"}) {
    std::sort(joined[topic].begin(), joined[topic].end());  // as PayloadsByTopic does per file
    EXPECT_TRUE(joined[topic] == simulated.at(topic)) << "split parts: " << topic;
  }
  // The live recording replayed into the variant that produced it: zero difference.
  const Proc replay = Start({kBin, "replay", file, kPaper, "--variant", "amsmc-ssosm"},
                            file + ".replay.log");
  ASSERT_EQ(Wait(replay, 120), 0) << Slurp(replay.log);
  EXPECT_NE(Slurp(replay.log).find("on 30001 steps"), std::string::npos) << Slurp(replay.log);
  EXPECT_NE(Slurp(replay.log).find("zero difference"), std::string::npos) << Slurp(replay.log);
}

// `quadsmc inspect` on sim's run.mcap: the summary (exit 0), the CSV of a topic (one row per
// step), and a truncated or corrupted copy: exit 2 naming the byte offset, never a crash.
TEST(Inspect, SummaryCsvAndCorruptFilesWithTheirOffset) {
  const std::string in = Tmp("inspect");
  ASSERT_EQ(Sim(in, {"scenario.duration_s=2"}), 0) << Slurp(in + ".log");
  const std::string file = in + "/run.mcap";
  const Proc ok = Start({kBin, "inspect", file}, in + "_ok.log");
  ASSERT_EQ(Wait(ok, 60), 0) << Slurp(ok.log);
  const std::string summary = Slurp(ok.log);
  EXPECT_NE(summary.find("valid MCAP"), std::string::npos) << summary;
  EXPECT_TRUE(std::regex_search(summary, std::regex("quadsmc_PlantState +quadsmc::msg::PlantState +2001 ")))
      << summary;
  const Proc csv = Start({kBin, "inspect", file, "--csv", "PlantState"}, in + "_csv.log");
  ASSERT_EQ(Wait(csv, 60), 0);
  const std::string rows = Slurp(csv.log);
  EXPECT_EQ(std::count(rows.begin(), rows.end(), '\n'), 2002);  // header + steps 0..2000
  EXPECT_EQ(rows.rfind("log_time_ns,publish_time_ns,sequence,vehicle_id,tick,t,x,", 0), 0u);
  const Proc bad_topic = Start({kBin, "inspect", file, "--csv", "Nope"}, in + "_topic.log");
  EXPECT_EQ(Wait(bad_topic, 60), 2);

  const std::string bytes = Slurp(file);
  std::ofstream(in + "/cut.mcap", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  std::string flipped = bytes;
  flipped[bytes.size() / 3] = static_cast<char>(flipped[bytes.size() / 3] ^ 0x10);
  std::ofstream(in + "/flip.mcap", std::ios::binary) << flipped;
  for (const char* name : {"cut.mcap", "flip.mcap"}) {
    const Proc p = Start({kBin, "inspect", in + "/" + name}, in + "_" + name + ".log");
    EXPECT_EQ(Wait(p, 60), 2) << name << ": " << Slurp(p.log);
    EXPECT_TRUE(std::regex_search(Slurp(p.log), std::regex("invalid MCAP at byte [0-9]+: ")))
        << name << ": " << Slurp(p.log);
  }
}

// `quadsmc replay` of sim's run.mcap: into the variant that produced the commands, zero
// difference on every step; into amsmc-fosm, differences, tabled and written per step.
TEST(Replay, TheProducingVariantGivesZeroDifferenceAnotherOneDiffers) {
  const std::string in = Tmp("replay");
  ASSERT_EQ(Sim(in, {"scenario.duration_s=3"}), 0) << Slurp(in + ".log");
  const std::string file = in + "/run.mcap";
  const Proc same = Start({kBin, "replay", file, kPaper, "--variant", "amsmc-ssosm", "--set",
                           "scenario.duration_s=3"}, in + "_same.log");
  ASSERT_EQ(Wait(same, 60), 0) << Slurp(same.log);
  const std::string same_log = Slurp(same.log);
  EXPECT_NE(same_log.find("on 3001 steps"), std::string::npos) << same_log;
  EXPECT_NE(same_log.find("zero difference"), std::string::npos) << same_log;
  EXPECT_EQ(same_log.find("note:"), std::string::npos) << same_log;  // same config hash
  const Proc other = Start({kBin, "replay", file, kPaper, "--variant", "amsmc-fosm", "--set",
                            "scenario.duration_s=3", "--csv", in + "/fosm.csv", "--plot",
                            in + "/fosm.png"}, in + "_other.log");
  ASSERT_EQ(Wait(other, 60), 0) << Slurp(other.log);
  const std::string other_log = Slurp(other.log);
  EXPECT_NE(other_log.find("the commands differ"), std::string::npos) << other_log;
  EXPECT_TRUE(std::regex_search(other_log, std::regex("forward_accel +[0-9.e+-]+ +[0-9]+ +[0-9.e+-]+ +[1-9][0-9]* ")))
      << other_log;
  const std::string rows = Slurp(in + "/fosm.csv");
  EXPECT_EQ(std::count(rows.begin(), rows.end(), '\n'), 3002);  // header + steps 0..3000
  EXPECT_GT(Slurp(in + "/fosm.png").size(), 10000u);  // the figure of the differences
  const Proc bad = Start({kBin, "replay", file, kPaper, "--variant", "nope"}, in + "_bad.log");
  EXPECT_EQ(Wait(bad, 60), 2);
}

// echo's reader is best effort (a tool never slows a run), so the samples written before its
// side of discovery completed may be missed: every echoed row of `echoed` (echo --csv) is a row
// of `recorded` (inspect --csv: log_time,publish_time,sequence,<echo's fields>), field for
// field, in the recorded order.
namespace {
void ExpectEchoedRowsAreRecordedRows(const std::string& recorded_csv, const std::string& echoed_csv,
                                     std::size_t steps, int n) {
  std::istringstream recorded(recorded_csv);
  std::istringstream echoed(echoed_csv);
  std::string a, b;
  std::getline(recorded, a);
  std::getline(echoed, b);
  EXPECT_EQ(a.substr(a.find("vehicle_id")), b);
  std::vector<std::string> rows;
  while (std::getline(recorded, a)) rows.push_back(a.substr(a.find(',', a.find(',', a.find(',') + 1) + 1) + 1));
  ASSERT_EQ(rows.size(), steps);
  std::size_t at = 0;
  for (int i = 0; i < n; ++i) {
    ASSERT_TRUE(std::getline(echoed, b)) << "row " << i;
    const auto it = std::find(rows.begin() + static_cast<std::ptrdiff_t>(at), rows.end(), b);
    ASSERT_NE(it, rows.end()) << "echoed row " << i << " is not a later recorded row: " << b;
    at = static_cast<std::size_t>(it - rows.begin()) + 1;
  }
}
}  // namespace

// `quadsmc play` of sim's run.mcap into a domain of its own: a health tool joining with the tag
// sees the recorded samples.
TEST(Play, PublishesTheRecordingIntoAFreshDomainThatTheToolsSee) {
  const std::string in = Tmp("play");
  ASSERT_EQ(Sim(in, {"scenario.duration_s=2"}), 0) << Slurp(in + ".log");
  const std::string tag = "quadsmc-play-test-" + std::to_string(::getpid());
  const Proc play = Start({kBin, "play", in + "/run.mcap", "--tag", tag, "--wait-readers", "60"},
                          in + "_play.log");
  KillOnExit guard{play.pid};
  const Proc echo = Start({kBin, "echo", "PlantState", "--tag", tag, "--count", "5", "--now",
                           "--csv"}, in + "_echo.log");
  ASSERT_EQ(Wait(echo, 60), 0) << Slurp(echo.log);
  ASSERT_EQ(Wait(play, 60), 0) << Slurp(play.log);
  // 2001 steps of PlantState, Reference, Disturbance, and Command + Telemetry of the two hot
  // variants (paper.yaml: amsmc-ssosm, standby hover).
  const int samples = 2001 * (3 + 2 * 2);
  EXPECT_NE(Slurp(play.log).find("play: wrote " + std::to_string(samples) + " samples into tag " + tag),
            std::string::npos)
      << Slurp(play.log);
  const Proc csv = Start({kBin, "inspect", in + "/run.mcap", "--csv", "PlantState"}, in + "_csv.log");
  ASSERT_EQ(Wait(csv, 60), 0);
  ExpectEchoedRowsAreRecordedRows(Slurp(csv.log), Slurp(echo.log), 2001, 5);
}
