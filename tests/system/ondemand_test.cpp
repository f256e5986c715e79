// On-demand variants (docs/control-room.md) with real processes over Cyclone DDS: `quadsmc
// start|stop VARIANT`, a swap to a variant that is not running, and the events' start/stop.
#include <gtest/gtest.h>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <vector>

#include "../support/process.hpp"

namespace {
using quadsmc::testing::KillOnExit;
using quadsmc::testing::Shell;
using quadsmc::testing::Slurp;
using quadsmc::testing::StartLogged;
using quadsmc::testing::WaitExit;
using quadsmc::testing::WaitForText;

const std::string kBin = std::string(QUADSMC_BINARY_DIR) + "/bin/quadsmc";
const std::string kPaper = std::string(QUADSMC_SOURCE_DIR) + "/configs/paper.yaml";

std::string Tmp(const std::string& name) {
  return ::testing::TempDir() + "/quadsmc_ondemand_" + std::to_string(::getpid()) + "_" + name;
}

std::vector<std::string> WithSets(std::vector<std::string> args, const std::vector<std::string>& sets) {
  for (const std::string& s : sets) {
    args.push_back("--set");
    args.push_back(s);
  }
  return args;
}


nlohmann::json Summary(const std::string& dir) { return nlohmann::json::parse(Slurp(dir + "/summary.json")); }

/// The events' start and stop: sim steps the started variant from t0 and publishes it only while
/// it runs; launch starts its process ahead of its step (it re-syncs by replay) and the plant holds
/// the start step until it has joined. Telemetry, the shadow file and run.mcap are byte-identical.
TEST(Events, StartAndStopEventsRunByteIdenticalInLaunchAndSim) {
  const std::vector<std::string> sets = {
      "scenario.duration_s=8",
      "events=[{t_s: 3.0, action: 'start pid'}, {t_s: 4.0, action: 'swap pid'}, "
      "{t_s: 4.5, action: 'stop hover'}, {t_s: 6.0, action: 'swap amsmc-ssosm'}, "
      "{t_s: 7.0, action: 'stop pid'}]"};
  const std::string in = Tmp("events_in");
  const std::string out = Tmp("events_launch");
  pid_t sim = StartLogged(WithSets({kBin, "sim", kPaper, "--out", in, "--no-figures"}, sets), in + ".log");
  ASSERT_EQ(WaitExit(&sim, 150), 0) << Slurp(in + ".log");
  const std::string tag = "ondemand-events-" + std::to_string(::getpid());
  pid_t p = StartLogged(WithSets({kBin, "launch", kPaper, "--out", out, "--tag", tag}, sets), out + ".log");
  KillOnExit g{p};
  ASSERT_EQ(WaitExit(&p, 170), 0) << Slurp(out + ".log");
  const std::string log = Slurp(out + ".log");
  // pid's process was started during the run (its step 3000 is past the start lead of 2000).
  EXPECT_NE(log.find("launch: start event: pid at step 3000"), std::string::npos) << log;
  EXPECT_NE(log.find("joined the running run at step"), std::string::npos) << log;
  EXPECT_NE(log.find("stopped at step 4500 (a stop event)"), std::string::npos) << log;
  const std::string tel = Slurp(in + "/telemetry.csv");
  EXPECT_GT(tel.size(), 10000U);
  EXPECT_TRUE(tel == Slurp(out + "/telemetry.csv")) << "telemetry.csv differs";
  EXPECT_TRUE(Slurp(in + "/shadow.csv") == Slurp(out + "/shadow.csv")) << "shadow.csv differs";
  EXPECT_TRUE(Slurp(in + "/run.mcap") == Slurp(out + "/run.mcap")) << "run.mcap differs";
  // The shadow has no pid columns (not hot from t0) and hover's are nan once it is stopped.
  const std::string shadow = Slurp(out + "/shadow.csv");
  EXPECT_EQ(shadow.find("pid_du1"), std::string::npos);
  const std::regex row4600("\n4600,[^\n]*,nan,nan,[^,\n]*,[^,\n]*,[^,\n]*\n");
  EXPECT_TRUE(std::regex_search(shadow, row4600)) << "hover's shadow at step 4600 is not nan";
  const nlohmann::json s = Summary(out);
  EXPECT_TRUE(s["verdict"]["pass"].get<bool>()) << s.dump(1);
  ASSERT_EQ(s["swaps"].size(), 2U) << s.dump(1);
  EXPECT_EQ(s["swaps"][0]["step"], 4000);
  EXPECT_EQ(s["swaps"][0]["to"], "pid");
  ASSERT_EQ(s["events"].size(), 5U);
  EXPECT_EQ(s["events"][2]["action"], "stop hover");
}

/// `quadsmc swap pid` on the default lineup (the paper's law + hover): pid is not running, so the
/// launcher starts it, it re-syncs by replay, the tool waits until its offer is within the
/// bumpless bound, then swaps. In lockstep the run then equals `sim` with that swap at the step
/// the plant announced. The other verbs' refusals are checked on the same run.
TEST(OnDemand, SwapToAVariantThatIsNotRunningStartsItAndTheRunEqualsSimWithThatSwap) {
  const std::string out = Tmp("swap_launch");
  const std::string tag = "ondemand-swap-" + std::to_string(::getpid());
  pid_t p = StartLogged({kBin, "launch", kPaper, "--out", out, "--tag", tag}, out + ".log");
  KillOnExit g{p};
  ASSERT_TRUE(WaitForText(out + ".log", "launch: step ", 90)) << Slurp(out + ".log");
  const std::string join = " --tag " + tag + " --timeout 60";
  const auto swap = Shell(kBin + " swap pid" + join);
  ASSERT_EQ(swap.code, 0) << swap.out << Slurp(out + ".log");
  EXPECT_NE(swap.out.find("swap: pid was not running: started quadsmc-controller[pid]"), std::string::npos) << swap.out;
  EXPECT_NE(swap.out.find("swap: pid in sync as a standby at step"), std::string::npos) << swap.out;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(swap.out, m, std::regex("amsmc-ssosm -> pid effective at step ([0-9]+)"))) << swap.out;
  const long long step = std::stoll(m[1]);
  // Refusals, each with its reason and exit code.
  const auto stop_active = Shell(kBin + " stop pid" + join);
  EXPECT_EQ(stop_active.code, 1) << stop_active.out;
  EXPECT_NE(stop_active.out.find("pid is the active variant"), std::string::npos) << stop_active.out;
  const auto again = Shell(kBin + " start pid" + join);
  EXPECT_EQ(again.code, 1) << again.out;
  EXPECT_NE(again.out.find("pid is already running (pid "), std::string::npos) << again.out;
  const auto unknown = Shell(kBin + " start warp-drive" + join);
  EXPECT_EQ(unknown.code, 2) << unknown.out;
  EXPECT_NE(unknown.out.find("unknown variant 'warp-drive'"), std::string::npos) << unknown.out;
  const auto stop = Shell(kBin + " stop hover" + join);
  EXPECT_EQ(stop.code, 0) << stop.out;
  // A second variant started after the live swap: its replay must apply that swap (the launcher
  // passes the swaps so far, --replay-swaps), or its state, and the run after the swap to it,
  // would differ from the replay below.
  const auto sta = Shell(kBin + " swap amsmc-sta" + join);
  ASSERT_EQ(sta.code, 0) << sta.out << Slurp(out + ".log");
  EXPECT_NE(sta.out.find("swap: amsmc-sta was not running"), std::string::npos) << sta.out;
  // The verdict depends on when pid takes over (the classical baseline does not hold the
  // paper's s2 bound if it takes over during the transient): it must be sim's (checked below).
  const int launch_rc = WaitExit(&p, 170);
  ASSERT_TRUE(launch_rc == 0 || launch_rc == 1) << Slurp(out + ".log");
  EXPECT_NE(Slurp(out + ".log").find("stopped on request"), std::string::npos);
  const nlohmann::json s = Summary(out);
  ASSERT_EQ(s["swaps"].size(), 2U) << s.dump(1);
  EXPECT_EQ(s["swaps"][0]["step"], step);
  EXPECT_EQ(s["swaps"][1]["to"], "amsmc-sta");
  ASSERT_TRUE(s["swaps"][0]["du1_ratio"].is_number()) << s.dump(1);
  EXPECT_LE(s["swaps"][0]["du1_ratio"].get<double>(), 10.0) << s.dump(1);
  // The events as run: pid started at its first answered step, the swap at the announced step,
  // hover stopped after its last answer.
  ASSERT_TRUE(s.contains("events_as_run")) << s.dump(1);
  const nlohmann::json& ev = s["events_as_run"];
  ASSERT_EQ(ev.size(), 5U) << ev.dump(1);
  EXPECT_EQ(ev[0]["action"], "start pid");
  EXPECT_LT(ev[0]["step"].get<long long>(), step);
  EXPECT_EQ(ev[1]["action"], "swap pid");
  EXPECT_EQ(ev[1]["step"], step);
  std::string actions;
  for (const auto& e : ev) actions += e["action"].get<std::string>() + ";";
  EXPECT_NE(actions.find("stop hover;"), std::string::npos) << actions;
  EXPECT_NE(actions.find("start amsmc-sta;swap amsmc-sta;"), std::string::npos) << actions;
  // Replayed by `sim` from that log: byte-identical telemetry and shadow (pid's replayed state
  // is that of a standby that ran since step 0; hover's stop changes nothing that is applied).
  const std::string in = Tmp("swap_in");
  pid_t sim = StartLogged({kBin, "sim", kPaper, "--out", in, "--no-figures", "--events-from", out + "/summary.json"},
                          in + ".log");
  EXPECT_EQ(WaitExit(&sim, 150), launch_rc) << Slurp(in + ".log");
  EXPECT_TRUE(Slurp(in + "/telemetry.csv") == Slurp(out + "/telemetry.csv")) << "telemetry.csv differs";
  EXPECT_TRUE(Slurp(in + "/shadow.csv") == Slurp(out + "/shadow.csv")) << "shadow.csv differs";
  EXPECT_EQ(Summary(in)["verdict"], s["verdict"]);
  // The replay is the run's, not any run's: without the stop of hover its shadow differs.
  EXPECT_NE(Slurp(in + "/shadow.csv").find(",nan"), std::string::npos);
}

/// In real time (the must-hold's setting): pid is started, in sync and active; the swap is
/// bumpless. The wall time it took is printed (bench/ondemand.sh measures it over many runs).
TEST(OnDemand, RealTimeSwapToPidIsStartedSyncedAndBumpless) {
  const std::string out = Tmp("rt_launch");
  const std::string tag = "ondemand-rt-" + std::to_string(::getpid());
  pid_t p = StartLogged({kBin, "launch", kPaper, "--out", out, "--tag", tag, "--set", "scenario.mode=realtime",
                         "--set", "scenario.duration_s=8"},
                        out + ".log");
  KillOnExit g{p};
  ASSERT_TRUE(WaitForText(out + ".log", "launch: step ", 90)) << Slurp(out + ".log");
  const auto swap = Shell(kBin + " swap pid --tag " + tag + " --timeout 30");
  ASSERT_EQ(swap.code, 0) << swap.out << Slurp(out + ".log");
  std::printf("%s", swap.out.c_str());
  EXPECT_NE(swap.out.find("pid started and in sync"), std::string::npos) << swap.out;
  // Only that it ends: real time on a loaded 2-core machine may miss enough deadlines for the
  // verdict to fail; the swap is the point.
  const int rc = WaitExit(&p, 120);
  ASSERT_TRUE(rc == 0 || rc == 1) << Slurp(out + ".log");
  const nlohmann::json s = Summary(out);
  ASSERT_GE(s["swaps"].size(), 1U) << s.dump(1);
  EXPECT_EQ(s["swaps"][0]["to"], "pid") << s.dump(1);
  ASSERT_TRUE(s["swaps"][0]["du1_ratio"].is_number()) << s.dump(1);
  EXPECT_LE(s["swaps"][0]["du1_ratio"].get<double>(), 10.0) << s.dump(1);
}

TEST(OnDemand, StartAndStopWithoutALauncherSayWhyAndExit3) {
  const std::string tag = " --tag ondemand-none-" + std::to_string(::getpid()) + " --timeout 1";
  const auto start = Shell(kBin + " start pid" + tag);
  EXPECT_EQ(start.code, 3) << start.out;
  EXPECT_NE(start.out.find("no launcher found within 1.0 s"), std::string::npos) << start.out;
  const auto stop = Shell(kBin + " stop pid" + tag);
  EXPECT_EQ(stop.code, 3) << stop.out;
  const auto help = Shell(kBin + " start --help");
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("Exit codes: 0 started and in sync"), std::string::npos) << help.out;
}

}  // namespace
