// A fleet over the real Cyclone DDS (docs/fleet.md): `quadsmc launch` of a fleet, one process per
// role whatever the fleet's size, the controllers in shards, gives every vehicle byte for byte
// the telemetry `quadsmc sim` of the same fleet gives it, and the same fleet verdict and
// separation; what a distributed fleet does not run is refused before anything starts.
#include <gtest/gtest.h>

#include <regex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "../support/process.hpp"

namespace {

const std::string kBin = std::string(QUADSMC_BINARY_DIR) + "/bin/quadsmc";
const std::string kFleet = std::string(QUADSMC_SOURCE_DIR) + "/configs/fleet.yaml";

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

TEST(FleetLaunch, ShardedLockstepGivesEveryVehicleItsSimTelemetryWithOneProcessPerRole) {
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
  // One process per role: monitor, 3 controller shards, guidance, disturbance, plant.
  EXPECT_EQ(Count(launch.out, "launch: started "), 7) << launch.out;
  EXPECT_NE(launch.out.find("fleet shard 2/3: vehicles 3..4 of 5 (ids 4..5)"), std::string::npos) << launch.out;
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
