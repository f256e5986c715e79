// Live parameters (docs/control-room.md): `quadsmc param set|get|list` against a running launch
// with real processes over Cyclone DDS. A change set live at step S runs exactly as the same
// change written as a scenario event at S; a refused change leaves the run as it was.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "../support/process.hpp"
#include "quadsmc/record/mcap.hpp"

namespace {
using quadsmc::testing::KillOnExit;
using quadsmc::testing::Slurp;
using quadsmc::testing::StartLogged;
using quadsmc::testing::WaitExit;
using quadsmc::testing::WaitForText;

const std::string kBin = std::string(QUADSMC_BINARY_DIR) + "/bin/quadsmc";
const std::string kPaper = std::string(QUADSMC_SOURCE_DIR) + "/configs/paper.yaml";

std::string Tmp(const std::string& name) {
  return ::testing::TempDir() + "/quadsmc_param_" + std::to_string(::getpid()) + "_" + name;
}

/// Runs `args` to its end (hang guard 120 s): exit code, stdout + stderr in *text.
int RunTool(const std::vector<std::string>& args, const std::string& log, std::string* text) {
  pid_t p = StartLogged(args, log);
  const int rc = WaitExit(&p, 120);
  *text = Slurp(log);
  return rc;
}

/// Messages per topic of an MCAP file, each topic's payloads sorted (several writers of one
/// topic interleave by the wire; the multiset does not depend on it).
std::map<std::string, std::vector<std::string>> PayloadsByTopic(const std::string& path, std::string* error) {
  std::map<std::string, std::vector<std::string>> out;
  const quadsmc::record::ReadResult r = quadsmc::record::ReadFile(
      path, [&](const quadsmc::record::Channel& ch, const quadsmc::record::MessageView& m) {
        out[ch.topic].emplace_back(reinterpret_cast<const char*>(m.data), m.size);
      });
  if (!r.ok) *error = r.error + " at byte " + std::to_string(r.error_offset);
  for (auto& [topic, list] : out) std::sort(list.begin(), list.end());
  return out;
}

/// Every topic of the sim run's run.mcap has the same payloads in the launch's (per topic, as a
/// multiset).
void ExpectSamePayloads(const std::string& sim_mcap, const std::string& launch_mcap) {
  std::string error;
  const auto sim_payloads = PayloadsByTopic(sim_mcap, &error);
  ASSERT_TRUE(error.empty()) << error;
  const auto launch_payloads = PayloadsByTopic(launch_mcap, &error);
  ASSERT_TRUE(error.empty()) << error;
  ASSERT_EQ(sim_payloads.size(), launch_payloads.size());
  for (const auto& [topic, list] : sim_payloads) {
    const auto it = launch_payloads.find(topic);
    ASSERT_NE(it, launch_payloads.end()) << topic;
    EXPECT_EQ(list.size(), it->second.size()) << topic;
    EXPECT_TRUE(list == it->second) << topic << ": the launch's payloads differ from the event run's";
  }
}

/// The text of summary.json's "metrics" object (everything the monitor measured).
std::string MetricsOf(const std::string& summary) {
  const std::size_t a = summary.find("\"metrics\":");
  const std::size_t b = summary.find("\n  }", a);
  return a == std::string::npos || b == std::string::npos ? std::string() : summary.substr(a, b - a);
}

/// The paper run in lockstep; while it runs `param set controller.gamma=200 --at-step 20000`,
/// then refused changes (a value the file's rules refuse, k1 below k0, a restart key). The run is
/// then `quadsmc sim` with the event {t_s: 20.0, action: "set controller.gamma=200"}:
/// telemetry.csv byte-identical, every run.mcap payload the same (PlantState.param_epoch
/// included), the same metrics; summary.json lists the change as a live event. The refused ones
/// exit 1 with the events' validation wording and change nothing (else the comparison fails).
/// `param list` / `param get` of the running launch show the change from its step on.
TEST(ParamLive, SetInLockstepIsTheEventRunAndRefusedOnesChangeNothing) {
  const std::string out = Tmp("launch");
  const std::string tag = "param-live-" + std::to_string(::getpid());
  pid_t launch = StartLogged({kBin, "launch", kPaper, "--out", out, "--tag", tag}, out + ".log");
  KillOnExit guard{launch};
  ASSERT_TRUE(WaitForText(out + ".log", "launch: step ", 90)) << Slurp(out + ".log");
  std::string text;
  const std::vector<std::string> live = {"--tag", tag, "--timeout", "60"};
  auto param = [&](std::vector<std::string> args) {
    std::vector<std::string> a = {kBin, "param"};
    a.insert(a.end(), args.begin(), args.end());
    a.insert(a.end(), live.begin(), live.end());
    return a;
  };
  // Accepted first (as early as possible: the step must still be ahead): answered once step
  // 20000 and the 100 after it have run.
  pid_t set = StartLogged(param({"set", "controller.gamma=200", "--at-step", "20000"}), out + ".set");
  KillOnExit guard_set{set};
  ASSERT_TRUE(WaitForText(out + ".log", "param set controller.gamma=200 accepted", 60))
      << Slurp(out + ".log") << Slurp(out + ".set");
  // While it is pending: the launch's values from step 20000 on have it, before it not.
  EXPECT_EQ(RunTool(param({"list", "--at-step", "20000"}), out + ".list", &text), 0) << text;
  EXPECT_NE(text.find("controller.gamma = 200  live"), std::string::npos) << text;
  EXPECT_NE(text.find("controller.fourier.harmonics = 5  restart: "), std::string::npos) << text;
  EXPECT_EQ(RunTool(param({"get", "controller.gamma", "--at-step", "19999"}), out + ".get", &text), 0) << text;
  EXPECT_TRUE(std::regex_search(text, std::regex("(^|\n)10\n"))) << text;
  // Refused (as soon as possible: the step is always ahead): the same reasons as the events'
  // validation (docs/control-room.md), exit 1.
  EXPECT_EQ(RunTool(param({"set", "controller.gamma=-1"}), out + ".neg", &text), 1) << text;
  EXPECT_NE(text.find("'set controller.gamma=-1' is refused: "), std::string::npos) << text;
  EXPECT_NE(text.find("controller.gamma: must be > 0 (got -1)"), std::string::npos) << text;
  EXPECT_EQ(RunTool(param({"set", "controller.k1=1"}), out + ".k1", &text), 1) << text;
  EXPECT_NE(text.find("controller.k1: must be > k0 = 5 (got 1)"), std::string::npos) << text;
  EXPECT_EQ(RunTool(param({"set", "controller.fourier.harmonics=3"}), out + ".fourier", &text), 1) << text;
  EXPECT_NE(text.find("needs a restart"), std::string::npos) << text;
  ASSERT_EQ(WaitExit(&set, 120), 0) << Slurp(out + ".set");
  const std::string done = Slurp(out + ".set");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(done, m, std::regex("effective at step ([0-9]+) \\(requested at step ([0-9]+)\\), "
                                                    "latency ([0-9.]+) ms")))
      << done;
  EXPECT_EQ(m[1], "20000");
  EXPECT_LT(std::stoll(m[2]), 20000);
  EXPECT_NE(done.find("over the 100 after"), std::string::npos) << done;
  const int launch_rc = WaitExit(&launch, 150);
  ASSERT_TRUE(launch_rc == 0 || launch_rc == 1) << Slurp(out + ".log");

  const std::string in = Tmp("sim");
  const int sim_rc = RunTool({kBin, "sim", kPaper, "--out", in, "--no-figures", "--set",
                          "events=[{t_s: 20.0, action: 'set controller.gamma=200'}]"},
                         in + ".log", &text);
  ASSERT_EQ(sim_rc, launch_rc) << text;
  const std::string a = Slurp(in + "/telemetry.csv");
  ASSERT_GT(a.size(), 100000U);
  EXPECT_TRUE(a == Slurp(out + "/telemetry.csv")) << "telemetry.csv differs from the event run's";
  ExpectSamePayloads(in + "/run.mcap", out + "/run.mcap");
  const std::string ls = Slurp(out + "/summary.json");
  const std::string ss = Slurp(in + "/summary.json");
  EXPECT_FALSE(MetricsOf(ss).empty()) << ss;
  EXPECT_EQ(MetricsOf(ls), MetricsOf(ss));
  EXPECT_TRUE(std::regex_search(ls, std::regex("\"step\": 20000,\\s*\"t_s\": 20.0,\\s*\"action\": \"set "
                                               "controller.gamma=200\",\\s*\"live\": true")))
      << ls;
  EXPECT_EQ(ls.find("gamma=-1"), std::string::npos) << ls;  // refused: not run, not listed
  EXPECT_EQ(ls.find("k1=1"), std::string::npos) << ls;
}

/// A controller restarted by its supervisor after a live change re-syncs by replay with that
/// change (ParamChange is transient-local): the standby amsmc-fosm, killed after the change's
/// step, offers from its rejoin on exactly what it offers in `quadsmc sim` with the change as an
/// event (shadow.csv, its "now" columns), and the run stays the event run (telemetry.csv).
TEST(ParamLive, ARestartedControllerReplaysTheLiveChanges) {
  const std::string out = Tmp("restart");
  const std::string tag = "param-restart-" + std::to_string(::getpid());
  const std::string standby = "variants.standbys=[amsmc-fosm]";
  pid_t launch = StartLogged({kBin, "launch", kPaper, "--out", out, "--tag", tag, "--set", standby},
                             out + ".log");
  KillOnExit guard{launch};
  ASSERT_TRUE(WaitForText(out + ".log", "launch: step ", 90)) << Slurp(out + ".log");
  std::string text;
  ASSERT_EQ(RunTool({kBin, "param", "set", "controller.gamma=200", "--at-step", "15000", "--tag", tag,
                     "--timeout", "60"},
                    out + ".set", &text),
            0)
      << text;
  std::smatch m;
  const std::string log = Slurp(out + ".log");
  ASSERT_TRUE(std::regex_search(log, m, std::regex("started quadsmc-controller\\[amsmc-fosm\\] pid ([0-9]+)")))
      << log;
  ASSERT_EQ(::kill(static_cast<pid_t>(std::stol(m[1])), SIGKILL), 0);
  ASSERT_TRUE(WaitForText(out + ".log", "quadsmc-controller: rejoined at step ", 60)) << Slurp(out + ".log");
  const int launch_rc = WaitExit(&launch, 150);
  ASSERT_TRUE(launch_rc == 0 || launch_rc == 1) << Slurp(out + ".log");
  const std::string after = Slurp(out + ".log");
  ASSERT_TRUE(std::regex_search(after, m, std::regex("rejoined at step ([0-9]+)"))) << after;
  const long long rejoin = std::stoll(m[1]);
  EXPECT_GT(rejoin, 15000);  // killed after the change's step: the replay must run it

  const std::string in = Tmp("restart_sim");
  ASSERT_EQ(RunTool({kBin, "sim", kPaper, "--out", in, "--no-figures", "--no-mcap", "--set", standby, "--set",
                     "events=[{t_s: 15.0, action: 'set controller.gamma=200'}]"},
                    in + ".log", &text),
            launch_rc)
      << text;
  EXPECT_TRUE(Slurp(in + "/telemetry.csv") == Slurp(out + "/telemetry.csv"));
  auto rows = [](const std::string& path) {
    std::vector<std::vector<std::string>> r;
    std::istringstream file(Slurp(path));
    for (std::string line; std::getline(file, line);) {
      std::vector<std::string> f;
      std::istringstream parts(line);
      for (std::string x; std::getline(parts, x, ',');) f.push_back(x);
      r.push_back(f);
    }
    return r;
  };
  const auto a = rows(in + "/shadow.csv");
  const auto b = rows(out + "/shadow.csv");
  ASSERT_EQ(a.size(), 30002U);
  ASSERT_EQ(b.size(), a.size());
  ASSERT_EQ(a[0][7], "amsmc-fosm_du1");
  long long compared = 0;
  for (std::size_t i = static_cast<std::size_t>(rejoin) + 1; i < a.size(); ++i) {
    ASSERT_EQ(a[i].size(), 12U);
    ASSERT_EQ(b[i].size(), 12U);
    EXPECT_EQ(a[i][7], b[i][7]) << "step " << a[i][0] << ": the restarted standby's offer |du1|";
    EXPECT_EQ(a[i][8], b[i][8]) << "step " << a[i][0] << ": |dyaw|";
    ++compared;
  }
  EXPECT_GT(compared, 10000);
}

/// Live guidance and disturbance keys in lockstep: guidance and disturbance publish dds.window
/// steps ahead, so a change takes effect after that window (as soon as possible: exactly
/// window + 2 steps after the request's step); they hold their samples until they have every
/// change the plant announced (Status.param_changes). The run equals `quadsmc sim --events-from`
/// its summary.json (telemetry.csv and every run.mcap payload). Refused: a step inside the
/// window (or passed), guidance.law (a restart key); they change nothing.
TEST(ParamLive, GuidanceAndDisturbanceKeysSetLiveRunAsTheirEvents) {
  const std::string out = Tmp("gd");
  const std::string tag = "param-gd-" + std::to_string(::getpid());
  const std::vector<std::string> window = {"--set", "dds.window=6000"};
  std::vector<std::string> cmd = {kBin, "launch", kPaper, "--out", out, "--tag", tag};
  cmd.insert(cmd.end(), window.begin(), window.end());
  pid_t launch = StartLogged(cmd, out + ".log");
  KillOnExit guard{launch};
  ASSERT_TRUE(WaitForText(out + ".log", "launch: step ", 90)) << Slurp(out + ".log");
  const std::vector<std::string> live = {"--tag", tag, "--timeout", "60"};
  auto param = [&](std::vector<std::string> args) {
    std::vector<std::string> a = {kBin, "param"};
    a.insert(a.end(), args.begin(), args.end());
    a.insert(a.end(), live.begin(), live.end());
    return a;
  };
  pid_t dist = StartLogged(param({"set", "disturbance.tau_d1.0.amplitude=1.0"}), out + ".dist");
  KillOnExit guard_dist{dist};
  pid_t guid = StartLogged(param({"set", "guidance.constant.vx=2.0", "--at-step", "27000"}), out + ".guid");
  KillOnExit guard_guid{guid};
  std::string text;
  EXPECT_EQ(RunTool(param({"set", "guidance.law=orbit"}), out + ".law", &text), 1) << text;
  EXPECT_NE(text.find("guidance.law decides whether guidance publishes ahead of the plant or per step: it needs a "
                      "restart"),
            std::string::npos)
      << text;
  // Inside the window: 5000 steps after the step `param list` saw (at 6000 + 2 the earliest).
  ASSERT_EQ(RunTool(param({"list"}), out + ".list", &text), 0) << text;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(text, m, std::regex("\\(now ([0-9]+)\\)"))) << text;
  const long long soon = std::stoll(m[1]) + 5000;
  EXPECT_EQ(RunTool(param({"set", "guidance.constant.psi=0.2", "--at-step", std::to_string(soon)}), out + ".soon",
                    &text),
            1)
      << text;
  if (std::regex_search(text, m, std::regex("too soon for guidance.constant.psi: guidance has published up to "
                                            "dds.window = 6000 steps ahead of the plant \\(now ([0-9]+)\\); the "
                                            "earliest step is ([0-9]+)"))) {
    EXPECT_EQ(std::stoll(m[2]), std::stoll(m[1]) + 6002) << text;
  } else {  // the plant ran 5000 steps in the meantime (a loaded machine): passed, as refused
    EXPECT_NE(text.find("step " + std::to_string(soon) + " has passed"), std::string::npos) << text;
  }
  ASSERT_EQ(WaitExit(&dist, 120), 0) << Slurp(out + ".dist") << Slurp(out + ".log");
  ASSERT_EQ(WaitExit(&guid, 120), 0) << Slurp(out + ".guid") << Slurp(out + ".log");
  text = Slurp(out + ".dist");
  ASSERT_TRUE(std::regex_search(text, m, std::regex("effective at step ([0-9]+) \\(requested at step ([0-9]+)\\)")))
      << text;
  EXPECT_EQ(std::stoll(m[1]), std::stoll(m[2]) + 6002) << text;  // as soon as possible: after the window
  EXPECT_NE(Slurp(out + ".guid").find("effective at step 27000"), std::string::npos) << Slurp(out + ".guid");
  const int launch_rc = WaitExit(&launch, 150);
  ASSERT_TRUE(launch_rc == 0 || launch_rc == 1) << Slurp(out + ".log");
  const std::string log = Slurp(out + ".log");
  EXPECT_NE(log.find("quadsmc-disturbance: param set disturbance.tau_d1.0.amplitude=1.0 from step"), std::string::npos)
      << log;
  EXPECT_NE(log.find("quadsmc-guidance: param set guidance.constant.vx=2.0 from step 27000"), std::string::npos) << log;

  const std::string in = Tmp("gd_sim");
  ASSERT_EQ(RunTool({kBin, "sim", kPaper, "--out", in, "--no-figures", "--events-from", out + "/summary.json"},
                    in + ".log", &text),
            launch_rc)
      << text;
  const std::string a = Slurp(in + "/telemetry.csv");
  ASSERT_GT(a.size(), 100000U);
  EXPECT_TRUE(a == Slurp(out + "/telemetry.csv")) << "telemetry.csv differs from the event run's";
  ExpectSamePayloads(in + "/run.mcap", out + "/run.mcap");
  const std::string summary = Slurp(out + "/summary.json");
  EXPECT_NE(summary.find("\"action\": \"set guidance.constant.vx=2.0\""), std::string::npos) << summary;
  EXPECT_EQ(summary.find("guidance.law=orbit"), std::string::npos) << summary;  // refused: not run
  EXPECT_EQ(summary.find("guidance.constant.psi"), std::string::npos) << summary;
  // And the changes did change the run: the paper run without them differs.
  const std::string plain = Tmp("gd_plain");
  ASSERT_EQ(RunTool({kBin, "sim", kPaper, "--out", plain, "--no-figures", "--no-mcap"}, plain + ".log", &text), 0)
      << text;
  EXPECT_FALSE(a == Slurp(plain + "/telemetry.csv"));
}

/// Real time: the plant validates beside its loop and the controllers compute the timeline
/// beside theirs; the change still takes effect at its step (the tool's answer), and
/// summary.json lists it. (A real-time run is not compared with sim: a late input is held.)
TEST(ParamLive, RealTimeSetTakesEffectAtItsStep) {
  const std::string out = Tmp("realtime");
  const std::string tag = "param-rt-" + std::to_string(::getpid());
  pid_t launch = StartLogged({kBin, "launch", kPaper, "--out", out, "--tag", tag, "--set", "scenario.mode=realtime",
                              "--set", "scenario.duration_s=12"},
                             out + ".log");
  KillOnExit guard{launch};
  ASSERT_TRUE(WaitForText(out + ".log", "launch: step ", 90)) << Slurp(out + ".log");
  std::string text;
  ASSERT_EQ(RunTool({kBin, "param", "set", "controller.k2=150", "--at-step", "9000", "--tag", tag, "--timeout", "60"},
                    out + ".set", &text),
            0)
      << text << Slurp(out + ".log");
  EXPECT_NE(text.find("effective at step 9000"), std::string::npos) << text;
  const int rc = WaitExit(&launch, 150);
  EXPECT_NE(rc, -1) << Slurp(out + ".log");
  const std::string log = Slurp(out + ".log");
  EXPECT_NE(log.find("quadsmc-controller: param set controller.k2=150 from step 9000"), std::string::npos) << log;
  const std::string summary = Slurp(out + "/summary.json");
  EXPECT_TRUE(std::regex_search(summary, std::regex("\"step\": 9000,\\s*\"t_s\": 9.0,\\s*\"action\": \"set "
                                                    "controller.k2=150\",\\s*\"live\": true")))
      << summary;
}

/// Bad arguments: exit 2 with what is wrong, before any DDS; no launch: exit 3; the file mode
/// (`param list CONFIG`) as before.
TEST(ParamLive, BadArgumentsAreRefusedWithTheirReason) {
  const std::string log = Tmp("args");
  std::string text;
  EXPECT_EQ(RunTool({kBin, "param", "set", "controller.gamma"}, log, &text), 2) << text;
  EXPECT_NE(text.find("expected KEY=VALUE"), std::string::npos) << text;
  EXPECT_EQ(RunTool({kBin, "param", "set", "controller.gamma=200", kPaper}, log, &text), 2) << text;
  EXPECT_NE(text.find("takes no scenario file"), std::string::npos) << text;
  EXPECT_EQ(RunTool({kBin, "param", "set"}, log, &text), 2) << text;
  EXPECT_NE(text.find("usage: param set KEY=VALUE"), std::string::npos) << text;
  EXPECT_EQ(RunTool({kBin, "param", "set", "controller.gamma=1", "--at-step", "-5", "--tag", "x"}, log, &text), 2)
      << text;
  EXPECT_NE(text.find("--at-step must be a step >= 0"), std::string::npos) << text;
  EXPECT_EQ(RunTool({kBin, "param", "list", kPaper, "--tag", "x"}, log, &text), 2) << text;
  EXPECT_NE(text.find("--tag is for a running launch"), std::string::npos) << text;
  EXPECT_EQ(RunTool({kBin, "param", "frob"}, log, &text), 2) << text;
  EXPECT_EQ(RunTool({kBin, "param", "list", "--tag", "param-nobody-" + std::to_string(::getpid()),
                 "--timeout", "0.5"},
                log, &text),
            3)
      << text;
  EXPECT_NE(text.find("no plant found"), std::string::npos) << text;
  EXPECT_EQ(RunTool({kBin, "param", "list", kPaper}, log, &text), 0) << text;
  EXPECT_NE(text.find("controller.gamma = 10  live"), std::string::npos) << text;
  EXPECT_EQ(RunTool({kBin, "param", "get", "controller.gamma", kPaper}, log, &text), 0) << text;
  EXPECT_EQ(text, "10\n");
}

}  // namespace
