// A fleet over the real Cyclone DDS (docs/fleet.md): `quadsmc launch` of a fleet, one process per
// role whatever the fleet's size, the controllers in shards, gives every vehicle byte for byte
// the telemetry `quadsmc sim` of the same fleet gives it, and the same fleet verdict and
// separation; what a distributed fleet does not run is refused before anything starts.
#include <gtest/gtest.h>

#include <signal.h>

#include <algorithm>
#include <chrono>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "../support/process.hpp"

namespace {

const std::string kBin = std::string(QUADSMC_BINARY_DIR) + "/bin/quadsmc";
const std::string kFleet = std::string(QUADSMC_SOURCE_DIR) + "/configs/fleet.yaml";

using quadsmc::testing::KillOnExit;
using quadsmc::testing::Shell;
using quadsmc::testing::Slurp;

std::string Sets(const std::vector<std::string>& sets) {
  std::string s;
  for (const std::string& x : sets) s += " --set '" + x + "'";
  return s;
}

/// How many times `needle` occurs in `text`.
int Count(const std::string& text, const std::string& needle) {
  int n = 0;
  for (std::size_t p = text.find(needle); p != std::string::npos; p = text.find(needle, p + 1)) ++n;
  return n;
}

TEST(FleetLaunch, ShardedLockstepGivesEveryVehicleItsSimTelemetryWithProcessesIndependentOfItsSize) {
  const std::string dir = ::testing::TempDir() + "/fleet_launch";
  ASSERT_EQ(Shell("rm -rf " + dir + " && mkdir -p " + dir).code, 0);
  // Five vehicles of the paper scenario, 2 s, one of them with a stronger disturbance: three controller
  // shards of 1, 2 and 2 vehicles.
  const std::vector<std::string> sets = {"fleet.count=5", "scenario.duration_s=2",
                                         "fleet.vehicles=[{index: 3, set: [disturbance.tau_d1.0.amplitude=0.8]}]"};
  const auto sim = Shell("timeout 120 " + kBin + " sim " + kFleet + " --out " + dir + "/sim --no-figures" + Sets(sets));
  ASSERT_EQ(sim.code, 0) << sim.out;
  const auto launch = Shell("timeout 150 " + kBin + " launch " + kFleet + " --out " + dir + "/dist --shards 3" + Sets(sets));
  ASSERT_EQ(launch.code, 0) << launch.out;
  // Processes independent of the fleet's size: monitor, guidance, disturbance, plant, and per
  // shard one controller for the initial variants and one for the hover standby.
  EXPECT_EQ(Count(launch.out, "launch: started "), 10) << launch.out;
  EXPECT_NE(launch.out.find("fleet shard 2/3, lineup 0 (amsmc-ssosm): vehicles 3..4 of 5 (ids 4..5)"),
            std::string::npos) << launch.out;
  for (int id = 1; id <= 5; ++id) {
    const std::string a = Slurp(dir + "/sim/vehicles/" + std::to_string(id) + "/telemetry.csv");
    const std::string b = Slurp(dir + "/dist/vehicles/" + std::to_string(id) + "/telemetry.csv");
    ASSERT_GT(a.size(), 1000u) << id;
    EXPECT_TRUE(a == b) << "vehicle " << id << ": the distributed telemetry differs from sim's";
  }
  // Vehicle 4 (index 3) flew its own disturbance: its run differs from vehicle 1's beyond the offset.
  EXPECT_NE(Slurp(dir + "/dist/vehicles/4/telemetry.csv"), Slurp(dir + "/dist/vehicles/1/telemetry.csv"));
  EXPECT_EQ(Slurp(dir + "/sim/separation.csv"), Slurp(dir + "/dist/separation.csv"));
  const auto js = nlohmann::json::parse(Slurp(dir + "/sim/summary.json"));
  const auto jd = nlohmann::json::parse(Slurp(dir + "/dist/summary.json"));
  EXPECT_EQ(jd["kind"], "fleet, distributed");
  EXPECT_EQ(jd["vehicles_count"], 5);
  EXPECT_EQ(jd["fleet_verdict"], js["fleet_verdict"]);
  EXPECT_EQ(jd["separation"]["min_m"], js["separation"]["min_m"]);
  ASSERT_EQ(jd["vehicles"].size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(jd["vehicles"][i]["metrics"], js["vehicles"][i]["metrics"]) << i;
  EXPECT_NE(launch.out.find("fleet verdict: PASS (5 of 5"), std::string::npos) << launch.out;
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string line; std::getline(ss, line);) out.push_back(line);
  return out;
}

/// The cells of one CSV line.
std::vector<std::string> Cells(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string c; std::getline(ss, c, ',');) out.push_back(c);
  return out;
}

/// The first match of `re`'s group 1 in `text`, or "".
std::string Find(const std::string& text, const std::string& re) {
  std::smatch m;
  return std::regex_search(text, m, std::regex(re)) ? m[1].str() : std::string();
}

/// `quadsmc launch` of configs/fleet.yaml into `out` in the background (no run.mcap), its output
/// into `log`.
pid_t StartFleetLaunch(const std::string& out, const std::vector<std::string>& options,
                       const std::vector<std::string>& sets, const std::string& log) {
  std::vector<std::string> argv = {kBin, "launch", kFleet, "--out", out, "--no-mcap"};
  argv.insert(argv.end(), options.begin(), options.end());
  for (const std::string& x : sets) {
    argv.push_back("--set");
    argv.push_back(x);
  }
  return quadsmc::testing::StartLogged(argv, log);
}

TEST(FleetLaunch, LosingOneControllerShardFailsOverOnlyItsVehiclesAndLosesNoStep) {
  const std::string dir = ::testing::TempDir() + "/fleet_failover";
  ASSERT_EQ(Shell("rm -rf " + dir + " && mkdir -p " + dir).code, 0);
  // Four vehicles, two shards; each vehicle's lineup is amsmc-ssosm with the hover standby, so
  // the launch runs four controller processes: amsmc-ssosm and hover, shard 0 and shard 1.
  const std::vector<std::string> sets = {"fleet.count=4", "scenario.duration_s=6"};
  const auto sim = Shell("timeout 120 " + kBin + " sim " + kFleet + " --out " + dir + "/sim --no-figures" + Sets(sets));
  ASSERT_EQ(sim.code, 0) << sim.out;
  const std::string log = dir + "/launch.log";
  pid_t launch = StartFleetLaunch(dir + "/dist", {"--shards", "2"}, sets, log);
  KillOnExit guard{launch};
  ASSERT_TRUE(quadsmc::testing::WaitForText(log, "launch: started quadsmc-plant", 60)) << Slurp(log);
  const std::string text = Slurp(log);
  EXPECT_EQ(Count(text, "launch: started quadsmc-controller["), 4) << text;
  const std::string victim = Find(text, R"(started quadsmc-controller\[amsmc-ssosm shard 0/2\] pid (\d+))");
  const std::string tag = Find(text, R"(--tag (quadsmc-[0-9a-f-]+))");
  ASSERT_FALSE(victim.empty()) << text;
  ASSERT_FALSE(tag.empty()) << text;
  // Kill shard 0's amsmc-ssosm process once the fleet is past step 1500 (its status says so).
  bool past = false;
  std::string status;
  for (int i = 0; i < 600 && !past; ++i) {
    status = Shell(kBin + " status --tag " + tag + " --json --timeout 5").out;
    const std::string step = Find(status, R"("role": "plant"[^}]*"tick": (\d+))");
    past = !step.empty() && std::stoll(step) > 1500;
    if (!past) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(past) << Slurp(log);
  // The health tools see the fleet: its size, the shards, the monitor's verdict so far.
  EXPECT_NE(status.find("\"fleet_vehicles\": 4"), std::string::npos) << status;
  EXPECT_NE(status.find("\"shard\": ["), std::string::npos) << status;
  EXPECT_NE(status.find("fleet verdict so far (step "), std::string::npos) << status;
  ASSERT_EQ(::kill(std::stoi(victim), SIGKILL), 0);
  const int code = quadsmc::testing::WaitExit(&launch, 150);
  const std::string out = Slurp(log);
  // The hover standby keeps the vehicles of shard 0 in the air; the verdict is theirs to fail.
  ASSERT_TRUE(code == 0 || code == 1) << code << "\n" << out;
  EXPECT_NE(out.find("the plant fails its vehicles over to their standby"), std::string::npos) << out;
  // Only the vehicles of shard 0 (ids 1, 2) failed over.
  EXPECT_NE(out.find("vehicle 1 (shard 0): failover done amsmc-ssosm -> hover"), std::string::npos) << out;
  EXPECT_NE(out.find("vehicle 2 (shard 0): failover done amsmc-ssosm -> hover"), std::string::npos) << out;
  EXPECT_EQ(out.find("vehicle 3 (shard 1): failover"), std::string::npos) << out;
  EXPECT_EQ(out.find("vehicle 4 (shard 1): failover"), std::string::npos) << out;
  // Shard 1's vehicles: exactly their sim run.
  for (int id : {3, 4}) {
    EXPECT_TRUE(Slurp(dir + "/sim/vehicles/" + std::to_string(id) + "/telemetry.csv") ==
                Slurp(dir + "/dist/vehicles/" + std::to_string(id) + "/telemetry.csv")) << "vehicle " << id;
  }
  // Shard 0's vehicles: every step logged (no step lost), their sim run up to the failover, then
  // the hover standby's commands (variant 4) from one step on.
  for (int id : {1, 2}) {
    const std::vector<std::string> a = Lines(Slurp(dir + "/sim/vehicles/" + std::to_string(id) + "/telemetry.csv"));
    const std::vector<std::string> b = Lines(Slurp(dir + "/dist/vehicles/" + std::to_string(id) + "/telemetry.csv"));
    ASSERT_EQ(b.size(), a.size()) << "vehicle " << id << ": steps lost";
    const std::vector<std::string> header = Cells(b[0]);
    const auto col = static_cast<std::size_t>(std::find(header.begin(), header.end(), "variant") - header.begin());
    ASSERT_LT(col, header.size());
    std::size_t first_hover = 0;
    for (std::size_t i = 1; i < b.size(); ++i) {
      ASSERT_EQ(Cells(b[i])[0], std::to_string(i - 1)) << "vehicle " << id << ": row " << i;
      const std::string v = Cells(b[i])[col];
      if (first_hover == 0 && v == "4") first_hover = i;
      if (first_hover != 0) {
        EXPECT_EQ(v, "4") << "vehicle " << id << ": row " << i;
      }
    }
    ASSERT_GT(first_hover, 1500u) << "vehicle " << id;
    for (std::size_t i = 0; i + 1 < first_hover; ++i) ASSERT_EQ(a[i], b[i]) << "vehicle " << id << ": row " << i;
  }
}

TEST(FleetLaunch, ASwapOfOneVehicleIsItsScheduledSwapInSimAndLeavesTheOthersAlone) {
  const std::string dir = ::testing::TempDir() + "/fleet_swap";
  ASSERT_EQ(Shell("rm -rf " + dir + " && mkdir -p " + dir).code, 0);
  const std::vector<std::string> sets = {"fleet.count=3", "scenario.duration_s=5"};
  // In process: vehicle 2 (index 1) swaps to its hover standby at t = 4 s, an event of its own.
  std::vector<std::string> sim_sets = sets;
  sim_sets.push_back("fleet.vehicles=[{index: 1, set: [\"events=[{t_s: 4.0, action: swap hover}]\"]}]");
  const auto sim = Shell("timeout 120 " + kBin + " sim " + kFleet + " --out " + dir + "/sim --no-figures" + Sets(sim_sets));
  ASSERT_TRUE(sim.code == 0 || sim.code == 1) << sim.out;
  // Distributed: the same swap asked live, for vehicle 2 only, effective at step 4000.
  const std::string log = dir + "/launch.log";
  pid_t launch = StartFleetLaunch(dir + "/dist", {}, sets, log);
  KillOnExit guard{launch};
  ASSERT_TRUE(quadsmc::testing::WaitForText(log, "launch: started quadsmc-plant", 60)) << Slurp(log);
  const std::string tag = Find(Slurp(log), R"(--tag (quadsmc-[0-9a-f-]+))");
  ASSERT_FALSE(tag.empty()) << Slurp(log);
  // A vehicle outside the fleet is refused, naming the fleet's ids.
  const auto bad = Shell("timeout 60 " + kBin + " swap hover --vehicle 9 --tag " + tag + " --timeout 30");
  EXPECT_EQ(bad.code, 1) << bad.out;
  EXPECT_NE(bad.out.find("vehicle 9 is not in the fleet (ids 1..3)"), std::string::npos) << bad.out;
  const auto swap = Shell("timeout 60 " + kBin + " swap hover --vehicle 2 --at-step 4000 --tag " + tag + " --timeout 30");
  EXPECT_EQ(swap.code, 0) << swap.out;
  EXPECT_NE(swap.out.find("swap: done: amsmc-ssosm -> hover effective at step 4000"), std::string::npos) << swap.out;
  const int code = quadsmc::testing::WaitExit(&launch, 150);
  EXPECT_EQ(code, sim.code) << Slurp(log);
  for (int id = 1; id <= 3; ++id) {
    const std::string a = Slurp(dir + "/sim/vehicles/" + std::to_string(id) + "/telemetry.csv");
    ASSERT_GT(a.size(), 1000u) << id;
    EXPECT_TRUE(a == Slurp(dir + "/dist/vehicles/" + std::to_string(id) + "/telemetry.csv"))
        << "vehicle " << id << ": the distributed telemetry differs from sim's";
  }
  // The swap happened (vehicle 2's run is not vehicle 1's beyond step 4000).
  const std::vector<std::string> v2 = Lines(Slurp(dir + "/dist/vehicles/2/telemetry.csv"));
  ASSERT_EQ(v2.size(), 5002u);
  EXPECT_EQ(Cells(v2[4001]).back(), "1") << v2[4001];  // the swap column of row 4000
}

TEST(FleetLaunch, ADivergingVehicleIsRetiredAndTheOthersFlyOn) {
  const std::string dir = ::testing::TempDir() + "/fleet_retire";
  ASSERT_EQ(Shell("rm -rf " + dir + " && mkdir -p " + dir).code, 0);
  // Vehicle 2's gain drives its controller out of range at about t = 2.3 s: its commands exceed
  // the validated bounds, the plant holds the last valid one for dds.invalid_hold_steps, then
  // retires the vehicle (one vehicle alone: the run would stop).
  const std::vector<std::string> sets = {"fleet.count=3", "scenario.duration_s=4",
                                         "fleet.vehicles=[{index: 1, set: [controller.k2=2.5]}]"};
  const auto sim = Shell("timeout 120 " + kBin + " sim " + kFleet + " --out " + dir + "/sim --no-figures" + Sets(sets));
  ASSERT_EQ(sim.code, 1) << sim.out;  // vehicle 2 fails its verdict in process too
  const auto launch = Shell("timeout 150 " + kBin + " launch " + kFleet + " --out " + dir + "/dist --no-mcap" + Sets(sets));
  ASSERT_EQ(launch.code, 1) << launch.out;
  const std::string step = Find(launch.out, R"(vehicle 2 retired at step (\d+) \(the others fly on\))");
  ASSERT_FALSE(step.empty()) << launch.out;
  EXPECT_NE(launch.out.find("fleet verdict: FAIL (2 of 3 vehicles pass"), std::string::npos) << launch.out;
  for (int id : {1, 3}) {
    EXPECT_TRUE(Slurp(dir + "/sim/vehicles/" + std::to_string(id) + "/telemetry.csv") ==
                Slurp(dir + "/dist/vehicles/" + std::to_string(id) + "/telemetry.csv")) << "vehicle " << id;
  }
  // Vehicle 2: its rows end before the retirement step; its verdict says why.
  const std::vector<std::string> rows = Lines(Slurp(dir + "/dist/vehicles/2/telemetry.csv"));
  EXPECT_EQ(rows.size(), std::stoul(step) + 1);  // the header and steps 0 .. step-1
  const auto summary = nlohmann::json::parse(Slurp(dir + "/dist/summary.json"));
  ASSERT_EQ(summary["vehicles"].size(), 3u);
  EXPECT_EQ(summary["vehicles"][1]["verdict"], "FAIL");
  EXPECT_EQ(summary["vehicles"][1]["failures"][0].get<std::string>().rfind("retired by the plant at step " + step, 0), 0u)
      << summary["vehicles"][1]["failures"];
  EXPECT_EQ(summary["vehicles"][0]["verdict"], "PASS");
  EXPECT_EQ(summary["vehicles"][2]["verdict"], "PASS");
}

TEST(FleetLaunch, WhatADistributedFleetDoesNotRunIsRefusedBeforeAnythingStarts) {
  const std::string dir = ::testing::TempDir() + "/fleet_refused";
  ASSERT_EQ(Shell("rm -rf " + dir + " && mkdir -p " + dir).code, 0);
  // More shards than vehicles.
  auto r = Shell("timeout 60 " + kBin + " launch " + kFleet + " --out " + dir + " --shards 4 --set fleet.count=3");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--shards 4: must be in [1, 3]"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("launch: started"), std::string::npos) << r.out;
  // A vehicle with an event: named with its index and id.
  r = Shell("timeout 60 " + kBin + " launch " + kFleet + " --out " + dir +
            " --set fleet.count=3 --set 'fleet.vehicles=[{index: 2, set: [\"events=[{t_s: 1.0, action: swap pid}]\"]}]'");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("fleet vehicle 2 (id 3): events:"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("launch: started"), std::string::npos) << r.out;
  // --shards on one vehicle.
  r = Shell("timeout 60 " + kBin + " launch " + kFleet + " --out " + dir + " --shards 2 --set fleet.count=1");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("is not a fleet"), std::string::npos) << r.out;
  // A node given a bad shard.
  r = Shell("timeout 60 " + std::string(QUADSMC_BINARY_DIR) + "/bin/quadsmc-controller " + kFleet + " --shard 3/3");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--shard: '3/3' is not I/N"), std::string::npos) << r.out;
}

}  // namespace
