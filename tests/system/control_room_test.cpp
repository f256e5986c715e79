// The live control room (docs/control-room.md) with real processes over Cyclone DDS: the shadow
// comparison of the standbys.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../support/process.hpp"

namespace {
using quadsmc::testing::KillOnExit;
using quadsmc::testing::Slurp;
using quadsmc::testing::StartLogged;
using quadsmc::testing::WaitExit;

const std::string kBin = std::string(QUADSMC_BINARY_DIR) + "/bin/quadsmc";
const std::string kPaper = std::string(QUADSMC_SOURCE_DIR) + "/configs/paper.yaml";

std::string Tmp(const std::string& name) {
  return ::testing::TempDir() + "/quadsmc_room_" + std::to_string(::getpid()) + "_" + name;
}

std::vector<std::string> WithSets(std::vector<std::string> args, const std::vector<std::string>& sets) {
  for (const std::string& s : sets) {
    args.push_back("--set");
    args.push_back(s);
  }
  return args;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) out.push_back(line);
  return out;
}

/// `sim` into `in` and `launch` (tag `tag`) into `out` of the paper scenario with `sets`: both
/// finish with the same verdict.
void SimAndLaunch(const std::vector<std::string>& sets, const std::string& in,
                  const std::string& out, const std::string& tag) {
  pid_t sim = StartLogged(WithSets({kBin, "sim", kPaper, "--out", in, "--no-figures"}, sets),
                          in + ".log");
  const int sim_rc = WaitExit(&sim, 150);
  ASSERT_TRUE(sim_rc == 0 || sim_rc == 1) << Slurp(in + ".log");
  pid_t p = StartLogged(WithSets({kBin, "launch", kPaper, "--out", out, "--tag", tag}, sets),
                        out + ".log");
  KillOnExit g{p};
  ASSERT_EQ(WaitExit(&p, 150), sim_rc) << Slurp(out + ".log");
}

/// The monitor of a launch writes shadow.csv like `quadsmc sim`: every value it saw equal to the
/// in-process one (a standby whose Telemetry never came would be nan in its "now" columns, its
/// maxima missing that step); in a run where no controller is lost the file is byte-identical.
TEST(Shadow, LaunchShadowRowsEqualTheInProcessOnes) {
  const std::vector<std::string> sets = {"scenario.duration_s=3",
                                         "variants.standbys=[hover, pid]"};
  const std::string in = Tmp("shadow_in");
  const std::string out = Tmp("shadow_launch");
  SimAndLaunch(sets, in, out, "room-shadow-" + std::to_string(::getpid()));
  if (HasFatalFailure()) return;
  const std::vector<std::string> a = Lines(Slurp(in + "/shadow.csv"));
  const std::vector<std::string> b = Lines(Slurp(out + "/shadow.csv"));
  ASSERT_EQ(a.size(), 3002U);  // header + steps 0..3000
  ASSERT_EQ(b.size(), a.size());
  EXPECT_EQ(a[0], b[0]);
  EXPECT_NE(a[0].find("hover_du1,hover_dyaw,hover_du1_max,hover_dyaw_max,hover_applied"),
            std::string::npos);
  // Per row: step,t, then per hot variant du1,dyaw,du1_max,dyaw_max,applied.
  auto fields = [](const std::string& row) {
    std::vector<std::string> f;
    std::istringstream parts(row);
    for (std::string x; std::getline(parts, x, ',');) f.push_back(x);
    return f;
  };
  std::size_t equal = 0;
  for (std::size_t i = 1; i < a.size(); ++i) {
    const std::vector<std::string> fa = fields(a[i]);
    const std::vector<std::string> fb = fields(b[i]);
    ASSERT_EQ(fa.size(), 17U) << a[i];
    ASSERT_EQ(fb.size(), fa.size()) << b[i];
    EXPECT_EQ(fa[0], fb[0]);
    EXPECT_EQ(fa[1], fb[1]);
    bool same = true;
    for (std::size_t v = 2; v < fa.size(); v += 5) {
      EXPECT_EQ(fa[v + 4], fb[v + 4]) << "row " << i << ": applied";
      if (fb[v] == "nan") {  // a late sample: not seen, so its maxima may lack values too
        EXPECT_EQ(fb[v + 1], "nan");
        same = false;
        continue;
      }
      EXPECT_EQ(fa[v], fb[v]) << "row " << i << "\n" << a[i] << "\n" << b[i];
      EXPECT_EQ(fa[v + 1], fb[v + 1]) << "row " << i;
      // The launch's maxima are over the samples it saw: never above the in-process ones.
      EXPECT_LE(std::stod(fb[v + 2]), std::stod(fa[v + 2])) << "row " << i;
      EXPECT_LE(std::stod(fb[v + 3]), std::stod(fa[v + 3])) << "row " << i;
      same = same && fa[v + 2] == fb[v + 2] && fa[v + 3] == fb[v + 3];
    }
    equal += same ? 1 : 0;
  }
  EXPECT_EQ(equal, a.size() - 1);
  EXPECT_TRUE(Slurp(in + "/shadow.csv") == Slurp(out + "/shadow.csv"));  // nothing was missing
  // A standby's offer is aligned to the applied command (bumpless): hover's |du1| is the step's
  // own change of the applied u1, far below the 2 m/s^2 hover could command against it.
  const std::vector<std::string> row = fields(a[1 + 2000]);  // step 2000
  ASSERT_EQ(row[0], "2000");
  EXPECT_EQ(row[6], "1");  // the paper's law is applied
  EXPECT_LT(std::stod(row[7]), 0.1) << a[1 + 2000];  // hover_du1
}

/// `status --json` shows each standby's shadow of a running launch: finite |du1| and |dyaw|, a
/// window maximum no smaller than the value now.
TEST(Shadow, StatusJsonShowsEveryStandbysShadow) {
  const std::string out = Tmp("shadow_status");
  const std::string tag = "room-status-" + std::to_string(::getpid());
  pid_t p = StartLogged(WithSets({kBin, "launch", kPaper, "--out", out, "--tag", tag},
                                 {"scenario.mode=realtime", "scenario.duration_s=20",
                                  "variants.standbys=[hover]"}),
                        out + ".log");
  KillOnExit g{p};
  const auto t0 = std::chrono::steady_clock::now();
  while (Slurp(out + ".log").find("launch: step ") == std::string::npos &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::smatch m;
  std::string json;
  // The standby is hover, or the paper's law if a loaded machine made the plant fail over to
  // hover at the start (real time: late commands are a failure).
  const std::regex re(
      "\"shadow\":\\s*\\[\\s*\\{\\s*\"du1\":\\s*([0-9.e+-]+),\\s*\"du1_max\":\\s*([0-9.e+-]+),"
      "\\s*\"dyaw\":\\s*([0-9.e+-]+),\\s*\"dyaw_max\":\\s*([0-9.e+-]+),\\s*\"name\":\\s*\"(hover|amsmc-ssosm)\"");
  // status taps Telemetry for its last 0.1 s only: a loaded machine may match the tap too late
  // to pair any sample ("shadow": []), so ask again while the run lasts.
  for (int attempt = 0; attempt < 30 && Slurp(out + ".log").find("verdict") == std::string::npos;
       ++attempt) {
    pid_t s = StartLogged({kBin, "status", "--json", "--tag", tag}, out + ".status");
    WaitExit(&s, 60);
    json = Slurp(out + ".status");
    if (std::regex_search(json, m, re)) break;
  }
  ASSERT_TRUE(std::regex_search(json, m, re)) << json;
  const double du1 = std::stod(m[1]), du1_max = std::stod(m[2]);
  EXPECT_TRUE(std::isfinite(du1));
  EXPECT_GE(du1_max, du1);
  EXPECT_TRUE(std::isfinite(std::stod(m[3])));
  EXPECT_GE(std::stod(m[4]), std::stod(m[3]));
  // Only that it ends: real time on a loaded 2-core machine may miss enough deadlines for the
  // run itself to fail (the same with the binaries before this change); the shadow is the point.
  EXPECT_NE(WaitExit(&p, 150), -1) << Slurp(out + ".log");
}

/// The scenario's events run by `launch` as by `sim`: a parameter change and a swap at given
/// times, byte-identical telemetry, and the events listed in summary.json.
TEST(Events, LaunchRunsTheEventsByteIdenticalToSim) {
  const std::vector<std::string> sets = {
      "scenario.duration_s=3",
      "events=[{t_s: 1.0, action: 'set controller.gamma=200'}, {t_s: 1.5, action: 'swap pid'}, "
      "{t_s: 2.0, action: 'set controller.k2=150'}]"};
  const std::string in = Tmp("events_in");
  const std::string out = Tmp("events_launch");
  SimAndLaunch(sets, in, out, "room-events-" + std::to_string(::getpid()));
  if (HasFatalFailure()) return;
  const std::string a = Slurp(in + "/telemetry.csv");
  EXPECT_GT(a.size(), 10000U);
  EXPECT_TRUE(a == Slurp(out + "/telemetry.csv"));
  const std::string summary = Slurp(out + "/summary.json");
  EXPECT_NE(summary.find("\"action\": \"set controller.gamma=200\""), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"step\": 1500"), std::string::npos) << summary;
}

}  // namespace
