// Trust and self-healing (docs/faults.md): pinned sources against an independent injector,
// a second claimant of a held role refused, supervised controllers under a seeded chaos script.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "../support/process.hpp"
#include "../support/resync_check.hpp"
#include "quadsmc/dds/builtin.hpp"
#include "quadsmc/dds/participant.hpp"
#include "quadsmc/launch/supervisor.hpp"
#include "quadsmc/msg/codec.hpp"
#include "quadsmc/msg/topics.hpp"

namespace {

using quadsmc::testing::ExpectResyncedSwap;
using quadsmc::testing::KillOnExit;
using quadsmc::testing::Slurp;
using quadsmc::testing::StartLogged;
using quadsmc::testing::WaitExit;
using quadsmc::testing::WaitForText;

const std::string kBin = std::string(QUADSMC_BINARY_DIR) + "/bin/quadsmc";
const std::string kPaper = std::string(QUADSMC_SOURCE_DIR) + "/configs/paper.yaml";

std::string Tmp(const std::string& name) {
  return ::testing::TempDir() + "/quadsmc_trust_" + std::to_string(::getpid()) + "_" + name;
}

pid_t PidOf(const std::string& log, const std::string& name) {
  std::smatch m;
  const std::string text = Slurp(log);
  const std::regex re("started " + std::regex_replace(name, std::regex("[\\[\\]]"), "\\$&") + " pid ([0-9]+)");
  return std::regex_search(text, m, re) ? static_cast<pid_t>(std::stol(m[1])) : -1;
}

std::size_t Count(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (std::size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) ++n;
  return n;
}

/// An outsider on the run's discovery tag: its own participant, announcing no Status. It reads
/// PlantState and answers each one with a valid-looking Command: that step, the active variant,
/// finite values within every range (a full forward acceleration and a yaw rate).
class Injector {
 public:
  explicit Injector(const std::string& tag)
      : participant_(0, quadsmc::dds::LoopbackConfigXml(tag)),
        states_topic_(participant_),
        commands_topic_(participant_),
        states_(participant_, states_topic_, quadsmc::dds::Qos().BestEffort().KeepLast(8)),
        commands_(participant_, commands_topic_, quadsmc::dds::Qos().Reliable(std::chrono::seconds(1)).KeepAll()) {
    thread_ = std::thread([this] { Loop(); });
  }
  ~Injector() {
    stop_ = true;
    thread_.join();
  }
  [[nodiscard]] long long injected() const { return injected_; }

 private:
  void Loop() {
    std::vector<quadsmc_msg_PlantState> buf;
    while (!stop_) {
      if (states_.Take(&buf, 8) == 0) {
        std::this_thread::sleep_for(std::chrono::microseconds(200));
        continue;
      }
      for (const quadsmc_msg_PlantState& s : buf) {
        quadsmc_msg_Command c{};
        c.vehicle_id = s.vehicle_id;
        c.tick = s.tick;
        c.t = s.t;
        c.variant = s.active_variant;
        c.yaw_rate = 0.8;
        c.forward_accel = 4.0;
        c.tau1 = 20.0;
        c.tau3 = 0.5;
        c.tau4 = 0.0;
        try {
          commands_.Write(c);
          ++injected_;
        } catch (const std::exception&) {
          return;  // the run ended
        }
      }
    }
  }
  quadsmc::dds::Participant participant_;
  quadsmc::dds::Topic<quadsmc_msg_PlantState> states_topic_;
  quadsmc::dds::Topic<quadsmc_msg_Command> commands_topic_;
  quadsmc::dds::Reader<quadsmc_msg_PlantState> states_;
  quadsmc::dds::Writer<quadsmc_msg_Command> commands_;
  std::atomic<bool> stop_{false};
  std::atomic<long long> injected_{0};
  std::thread thread_;
};

TEST(Trust, SpoofedCommandsFromAnUnannouncedWriterChangeNothingAndAreNamed) {
  const std::string out = Tmp("spoof");
  const std::string ref = Tmp("spoof_sim");
  pid_t sim = StartLogged({kBin, "sim", kPaper, "--out", ref, "--no-figures", "--no-mcap"}, ref + ".log");
  ASSERT_EQ(WaitExit(&sim, 170), 0) << Slurp(ref + ".log");
  const std::string tag = "trust-spoof-" + std::to_string(::getpid());
  pid_t p = StartLogged({kBin, "launch", kPaper, "--out", out, "--tag", tag}, out + ".log");
  KillOnExit guard{p};
  // Joins once the roles run (before, its PlantState reader could stand in for a role's).
  ASSERT_TRUE(WaitForText(out + ".log", "launch: step ", 60)) << Slurp(out + ".log");
  long long injected = 0;
  {
    Injector spoof(tag);
    const int rc = WaitExit(&p, 170);
    injected = spoof.injected();
    EXPECT_EQ(rc, 0) << Slurp(out + ".log");
  }
  const std::string log = Slurp(out + ".log");
  EXPECT_GT(injected, 100) << log;
  EXPECT_TRUE(Slurp(out + "/telemetry.csv") == Slurp(ref + "/telemetry.csv"))
      << "telemetry.csv differs from quadsmc sim's: a spoofed Command was applied";
  // Named once, counted.
  EXPECT_EQ(Count(log, "quadsmc-plant: rejecting every Command sample from writer"), 1u) << log;
  EXPECT_NE(log.find("its participant announced no role"), std::string::npos) << log;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(log, m, std::regex("quadsmc-plant: ([0-9]+) samples rejected from unpinned writers")))
      << log;
  EXPECT_GT(std::stoll(m[1]), 0) << log;
  EXPECT_LE(std::stoll(m[1]), injected) << log;
}

TEST(Trust, ASecondControllerOfAHeldVariantIsRefusedNamingTheHolder) {
  const std::string out = Tmp("claim");
  const std::string tag = "trust-claim-" + std::to_string(::getpid());
  pid_t p = StartLogged({kBin, "launch", kPaper, "--out", out, "--tag", tag}, out + ".log");
  KillOnExit guard{p};
  ASSERT_TRUE(WaitForText(out + ".log", "launch: step ", 60)) << Slurp(out + ".log");
  const pid_t holder = PidOf(out + ".log", "quadsmc-controller[amsmc-ssosm]");
  ASSERT_GT(holder, 0);
  pid_t second = StartLogged({std::string(QUADSMC_BINARY_DIR) + "/bin/quadsmc-controller", kPaper, "--tag", tag,
                              "--variant", "amsmc-ssosm"},
                             out + ".second.log");
  KillOnExit guard2{second};
  EXPECT_EQ(WaitExit(&second, 60), 3);
  const std::string err = Slurp(out + ".second.log");
  EXPECT_NE(err.find("refused: controller amsmc-ssosm of vehicle"), std::string::npos) << err;
  EXPECT_NE(err.find("held by pid " + std::to_string(holder)), std::string::npos) << err;
  EXPECT_EQ(WaitExit(&p, 170), 0) << Slurp(out + ".log");
}

/// Supervision shown by status (docs/faults.md): a standby killed with -9 is restarted by the
/// launcher, and `quadsmc status --json` shows the restarted process with its restart count,
/// time and cause (and the table's REASON column names it). Waits on events only: the launcher's
/// log lines and the restarted process appearing in status; the run's end fails the test.
TEST(Trust, StatusShowsASupervisedRestartWithItsCountTimeAndCause) {
  const std::string out = Tmp("restart");
  const std::string tag = "trust-restart-" + std::to_string(::getpid());
  const std::string log = out + ".log";
  pid_t p = StartLogged({kBin, "launch", kPaper, "--out", out, "--tag", tag, "--set", "scenario.duration_s=90",
                         "--set", "variants.standbys=[amsmc-sta]"},
                        log);
  KillOnExit guard{p};
  auto running = [&] {
    if (p > 0 && ::waitpid(p, nullptr, WNOHANG) == p) p = -1;  // reaped: it is done
    return p > 0;
  };
  while (running() && Slurp(log).find("launch: step ") == std::string::npos) ::usleep(20000);
  ASSERT_TRUE(running()) << Slurp(log);
  const pid_t victim = PidOf(log, "quadsmc-controller[amsmc-sta]");
  ASSERT_GT(victim, 0) << Slurp(log);
  ASSERT_EQ(::kill(victim, SIGKILL), 0);
  const std::regex restarted("launch: restarted quadsmc-controller\\[amsmc-sta\\] as pid ([0-9]+) \\(restart 1/");
  std::smatch m;
  std::string text;
  while (running() && !std::regex_search(text = Slurp(log), m, restarted)) ::usleep(20000);
  ASSERT_TRUE(running()) << text;
  const int heir = std::stoi(m[1]);
  const std::string cause = "pid " + std::to_string(victim) + " was killed by signal 9";
  // status until it lists the restarted process with its restart (it announces it from its
  // first Status on; status may answer before that Status has come)
  nlohmann::json mine;
  while (mine.is_null()) {
    ASSERT_TRUE(running()) << "the run ended before status showed the restart\n" << Slurp(log);
    const auto st = quadsmc::testing::Shell(kBin + " status --tag " + tag + " --json 2>/dev/null");
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(st.out);
    } catch (const nlohmann::json::exception&) {
      continue;
    }
    for (const auto& proc : j["processes"]) {
      if (proc["pid"] == heir && !proc["restart"].is_null()) mine = proc;
    }
  }
  EXPECT_EQ(mine["variant_name"], "amsmc-sta") << mine.dump();
  EXPECT_EQ(mine["restart"]["count"], 1) << mine.dump();
  EXPECT_EQ(mine["restart"]["limit"], 10) << mine.dump();
  EXPECT_NE(mine["restart"]["cause"].get<std::string>().find(cause), std::string::npos) << mine.dump();
  EXPECT_NE(mine["restart"]["at_utc"].get<std::string>().find(" UTC"), std::string::npos) << mine.dump();
  // The table's REASON column says the same.
  const auto table = quadsmc::testing::Shell(kBin + " status --tag " + tag + " 2>/dev/null");
  bool row = false;
  std::istringstream lines(table.out);
  for (std::string line; std::getline(lines, line);) {
    if (line.find(" " + std::to_string(heir) + " ") == std::string::npos) continue;
    row = true;
    EXPECT_NE(line.find("restarted 1/10 at "), std::string::npos) << line;
    EXPECT_NE(line.find(cause), std::string::npos) << line;
  }
  EXPECT_TRUE(row) << table.out;
  if (running()) {
    ::kill(p, SIGINT);  // the rest of the run is not this test's
    EXPECT_GE(WaitExit(&p, 170), 0) << Slurp(log);
  }
}

TEST(Trust, ChaosScriptIsReproducibleFromItsSeed) {
  const auto a = quadsmc::launch::ChaosScript(42, 20, 30000, 3);
  const auto b = quadsmc::launch::ChaosScript(42, 20, 30000, 3);
  const auto c = quadsmc::launch::ChaosScript(43, 20, 30000, 3);
  ASSERT_EQ(a.size(), 20u);
  bool differs = false;
  std::set<int> targets;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].step, b[i].step);
    EXPECT_EQ(a[i].target, b[i].target);
    EXPECT_EQ(a[i].stop, b[i].stop);
    differs = differs || a[i].step != c[i].step;
    if (i > 0) {
      EXPECT_LE(a[i - 1].step, a[i].step);
    }
    EXPECT_GE(a[i].step, 1500);
    EXPECT_LE(a[i].step, 22500);
    targets.insert(a[i].target);
  }
  EXPECT_TRUE(differs);
  EXPECT_EQ(targets.size(), 3u);
}

/// Supervision, end to end: a standby killed with -9 is restarted, re-syncs by replay and is
/// then swapped in live, against the in-process run with that swap scheduled at the step the
/// plant announced (nothing failed over before it died).
TEST(Supervision, ARestartedStandbyIsSwappedInAsIfItHadNeverDied) {
  const std::string out = Tmp("resync_swap");
  const std::string tag = "trust-resync-" + std::to_string(::getpid());
  pid_t p = StartLogged({kBin, "launch", kPaper, "--out", out, "--tag", tag, "--no-mcap", "--set",
                         "variants.standbys=[amsmc-sta]"},
                        out + ".log");
  KillOnExit guard{p};
  ASSERT_TRUE(WaitForText(out + ".log", "launch: step ", 60)) << Slurp(out + ".log");
  const pid_t standby = PidOf(out + ".log", "quadsmc-controller[amsmc-sta]");
  ASSERT_GT(standby, 0);
  ASSERT_EQ(::kill(standby, SIGKILL), 0);
  ASSERT_TRUE(WaitForText(out + ".log", "launch: restarted quadsmc-controller[amsmc-sta]", 60)) << Slurp(out + ".log");
  ASSERT_TRUE(WaitForText(out + ".log", "re-synced by replaying steps 0..", 60)) << Slurp(out + ".log");
  // The plant takes it on from its first command; a request before that is refused (not
  // running yet), so ask until it is done.
  std::string answer;
  int rc = 1;
  for (int attempt = 0; attempt < 20 && rc != 0; ++attempt) {
    const std::string alog = out + ".swap" + std::to_string(attempt);
    pid_t s = StartLogged({kBin, "swap", "amsmc-sta", "--tag", tag, "--timeout", "30"}, alog);
    KillOnExit guard_s{s};
    rc = WaitExit(&s, 60);
    answer = Slurp(alog);
    if (rc != 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_EQ(rc, 0) << answer << Slurp(out + ".log");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(answer, m, std::regex("effective at step ([0-9]+)"))) << answer;
  const long long step = std::stoll(m[1]);
  const int launch_rc = WaitExit(&p, 170);
  const std::string log = Slurp(out + ".log");
  EXPECT_TRUE(launch_rc == 0 || launch_rc == 1) << log;
  ASSERT_EQ(log.find("failover"), std::string::npos) << "a failover makes the replay inexact: " << log;
  char when[128];
  std::snprintf(when, sizeof when, "variants.schedule=[{t_s: %lld.%03lld, variant: amsmc-sta}]", step / 1000,
                step % 1000);
  const std::string ref = Tmp("resync_swap_sim");
  pid_t sim = StartLogged({kBin, "sim", kPaper, "--out", ref, "--no-figures", "--no-mcap", "--set",
                           "variants.standbys=[amsmc-sta]", "--set", when},
                          ref + ".log");
  ASSERT_EQ(WaitExit(&sim, 170), 0) << Slurp(ref + ".log");
  ExpectResyncedSwap(Slurp(out + "/telemetry.csv"), Slurp(ref + "/telemetry.csv"), step, 0, 2, log);
}

/// The chaos script in CI (small: bench/chaos.sh runs 30 s with 20 faults): two standbys,
/// QUADSMC_CHAOS_FAULTS kills and stops of random controllers, supervision restarting them.
TEST(Chaos, KillsAndStopsOfRandomControllersUnderSupervisionLoseNoStep) {
  const std::string out = Tmp("chaos");
  const char* seed_env = std::getenv("QUADSMC_CHAOS_SEED");
  const std::string seed = seed_env != nullptr ? seed_env : "20261217";
  const int faults = 6;
  std::printf("chaos seed %s (replay: QUADSMC_CHAOS_SEED=%s)\n", seed.c_str(), seed.c_str());
  ::setenv("QUADSMC_CHAOS_SEED", seed.c_str(), 1);
  ::setenv("QUADSMC_CHAOS_FAULTS", std::to_string(faults).c_str(), 1);
  pid_t p = StartLogged({kBin, "launch", kPaper, "--out", out, "--set", "scenario.duration_s=12",
                         "--set", "variants.standbys=[amsmc-sta, amsmc-fosm]"},
                        out + ".log");
  ::unsetenv("QUADSMC_CHAOS_FAULTS");
  if (seed_env == nullptr) ::unsetenv("QUADSMC_CHAOS_SEED");
  KillOnExit guard{p};
  const int rc = WaitExit(&p, 170);
  const std::string log = Slurp(out + ".log");
  EXPECT_EQ(rc, 0) << log;  // the verdict passes
  // A fault fires once its target and the controller the plant would fail over to both step;
  // on a loaded machine the last ones of the plan may find no such moment before the run's last
  // tenth. Each one that fired is followed by exactly one restart, and every restarted process
  // re-synced by replay (but perhaps the last ones, restarted near the end).
  std::smatch fired;
  ASSERT_TRUE(std::regex_search(log, fired, std::regex("chaos: ([0-9]+) of " + std::to_string(faults) +
                                                       " faults fired"))) << log;
  const std::size_t hits = std::stoul(fired[1]);
  EXPECT_GE(hits, 3u) << log;
  EXPECT_EQ(Count(log, "launch: chaos fault "), hits) << log;
  std::smatch late;
  ASSERT_TRUE(std::regex_search(log, late, std::regex("faults fired \\(seed [0-9]+\\); ([0-9]+) victim"))) << log;
  const std::size_t restarts = Count(log, "launch: restarted quadsmc-controller");
  EXPECT_EQ(restarts + std::stoul(late[1]), hits) << log;
  EXPECT_GE(Count(log, "re-synced by replaying steps 0.."), restarts >= 2 ? restarts - 2 : 0) << log;
  // Every step exactly once, and every failover of the plant's log in the telemetry's variant
  // column at its step (no planned swap here: each change of the applied variant is one).
  std::ifstream csv(out + "/telemetry.csv");
  std::string line;
  std::getline(csv, line);
  long long expect = 0;
  int prev = -1;
  std::map<long long, std::pair<int, int>> changes;
  while (std::getline(csv, line)) {
    ASSERT_EQ(std::stoll(line.substr(0, line.find(','))), expect) << "lost or duplicated step";
    const std::size_t a = line.rfind(',');
    const std::size_t b = line.rfind(',', a - 1);
    const int v = std::stoi(line.substr(b + 1, a - b - 1));
    if (prev >= 0 && v != prev) changes[expect] = {prev, v};
    prev = v;
    ++expect;
  }
  EXPECT_EQ(expect, 12001);
  std::map<long long, std::pair<int, int>> failovers;
  const std::regex re("failover ([0-9]+) -> ([0-9]+) at step ([0-9]+)");
  for (auto it = std::sregex_iterator(log.begin(), log.end(), re); it != std::sregex_iterator(); ++it) {
    failovers[std::stoll((*it)[3])] = {std::stoi((*it)[1]), std::stoi((*it)[2])};
  }
  EXPECT_GE(failovers.size(), 1u) << log;
  EXPECT_EQ(changes, failovers) << log;
}

}  // namespace
