// Fleets in process (docs/fleet.md): the plan of a fleet (ids, pattern offsets, overrides), its
// validation naming the vehicle, each vehicle exactly its one-vehicle run, results independent
// of the threads, the separation metric and the fleet verdict.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "../support/process.hpp"
#include "quadsmc/config/scenario.hpp"
#include "quadsmc/sim/fleet.hpp"

namespace quadsmc {
namespace {

const std::string kFleet = std::string(QUADSMC_SOURCE_DIR) + "/configs/fleet.yaml";
const std::string kPaper = std::string(QUADSMC_SOURCE_DIR) + "/configs/paper.yaml";

using quadsmc::testing::Slurp;

std::string TelemetryOf(const config::Scenario& sc, const std::string& name) {
  const std::string path = ::testing::TempDir() + "/fleet_single_" + name + ".csv";
  {
    monitor::TelemetryWriter w(path);
    sim::RunInProcess(sc, &w);
  }
  return Slurp(path);
}

struct Loaded {
  config::Scenario base;
  std::vector<sim::FleetVehicleRun> vehicles;
};

Loaded Load(const std::string& path, const std::vector<std::string>& sets) {
  Loaded l{config::LoadScenario(path, sets), {}};
  l.vehicles = sim::LoadFleet(config::ParseScenario(path), sets, l.base);
  return l;
}

TEST(FleetPlan, GridAndLinePlaceTheVehiclesAboutTheFilesStartAndNumberThem) {
  config::FleetBlock f;
  f.count = 5;
  f.spacing_m = 4.0;
  f.columns = 2;
  f.vehicles = {{3, {"initial.psi=0.3"}}};
  const std::vector<config::VehiclePlan> p = config::PlanFleet(f, 7, {{1.0, 2.0, 6.0}});
  ASSERT_EQ(p.size(), 5u);
  EXPECT_EQ(p[0].id, 7);
  EXPECT_EQ(p[4].id, 11);
  // Vehicle 0 is the file itself: only the fleet switched off.
  EXPECT_EQ(p[0].overrides, (std::vector<std::string>{"fleet.count=1", "fleet.vehicles=[]"}));
  // Rows of two along +y, each row 4 m behind (-x).
  EXPECT_EQ(p[1].dx, 0.0);
  EXPECT_EQ(p[1].dy, 4.0);
  EXPECT_EQ(p[2].dx, -4.0);
  EXPECT_EQ(p[2].dy, 0.0);
  EXPECT_EQ(p[3].dx, -4.0);
  EXPECT_EQ(p[3].dy, 4.0);
  EXPECT_EQ(p[3].overrides, (std::vector<std::string>{"fleet.count=1", "fleet.vehicles=[]", "scenario.vehicle_id=10",
                                                       "initial.position=[-3, 6, 6]", "initial.psi=0.3"}));
  EXPECT_EQ(p[3].origin, "fleet.vehicles.0");
  f.pattern = config::FleetPattern::kLine;
  EXPECT_EQ(config::PlanFleet(f, 7, {{1.0, 2.0, 6.0}})[4].dy, 16.0);
  f.columns = 0;  // ceil(sqrt(5)) = 3 per row
  f.pattern = config::FleetPattern::kGrid;
  EXPECT_EQ(config::PlanFleet(f, 7, {{1.0, 2.0, 6.0}})[3].dx, -4.0);
}

TEST(FleetPlan, BadBlocksAndBadVehicleOverridesNameTheVehicle) {
  std::string err;
  try {
    config::LoadScenario(kFleet, {"fleet.count=3", "fleet.spacing_m=0", "fleet.columns=-1",
                                  "fleet.vehicles=[{index: 3, set: []}, {index: 1, set: ['fleet.count=2', 'oops']}, "
                                  "{index: 1, set: []}]"});
  } catch (const ConfigError& e) {
    err = e.what();
  }
  EXPECT_NE(err.find("fleet.spacing_m: must be > 0"), std::string::npos) << err;
  EXPECT_NE(err.find("fleet.columns: must be >= 0"), std::string::npos) << err;
  EXPECT_NE(err.find("fleet.vehicles.0.index: must be a vehicle of the fleet, in [0, count - 1 = 2] (got 3)"),
            std::string::npos) << err;
  EXPECT_NE(err.find("fleet.vehicles.1.set.0: a vehicle cannot change the fleet"), std::string::npos) << err;
  EXPECT_NE(err.find("fleet.vehicles.1.set.1: must be KEY=VALUE"), std::string::npos) << err;
  EXPECT_NE(err.find("fleet.vehicles.2.index: vehicle 1 already has its overrides (vehicles.1)"), std::string::npos)
      << err;
  // A value the file's rules refuse, in one vehicle's set: that vehicle is named, nothing runs.
  err.clear();
  try {
    Load(kFleet, {"fleet.count=3", "fleet.vehicles=[{index: 1, set: ['initial.warp=1']}, "
                                   "{index: 2, set: ['controller.gamma=-1']}]"});
  } catch (const ConfigError& e) {
    err = e.what();
  }
  EXPECT_NE(err.find("fleet vehicle 2 (id 3, fleet.vehicles.1): "), std::string::npos) << err;
  EXPECT_NE(err.find("controller.gamma: must be > 0 (got -1)"), std::string::npos) << err;
  EXPECT_NE(err.find("fleet vehicle 1 (id 2, fleet.vehicles.0): "), std::string::npos) << err;
  EXPECT_NE(err.find("initial.warp"), std::string::npos) << err;
  EXPECT_EQ(err.find("fleet vehicle 0 "), std::string::npos) << err;  // nothing wrong with it
}

// Each vehicle's run is its one-vehicle run: vehicle 0 the paper run itself, another vehicle the
// file with hand-written overrides (its id, start and own set); and the threads change nothing.
TEST(Fleet, EachVehicleIsItsOneVehicleRunWhateverTheThreads) {
  const std::vector<std::string> sets = {
      "scenario.duration_s=3", "fleet.count=4",
      "fleet.vehicles=[{index: 2, set: ['initial.psi=0.3', 'variants.initial=pid']}]"};
  const Loaded l = Load(kFleet, sets);
  ASSERT_EQ(l.vehicles.size(), 4u);
  const std::string one = ::testing::TempDir() + "/fleet_jobs1";
  const std::string two = ::testing::TempDir() + "/fleet_jobs2";
  sim::FleetOptions o;
  o.out = one;
  o.jobs = 1;
  const sim::FleetResult a = sim::RunFleet(l.vehicles, l.base.fleet, o);
  o.out = two;
  o.jobs = 3;
  const sim::FleetResult b = sim::RunFleet(l.vehicles, l.base.fleet, o);
  for (const sim::FleetVehicleResult& v : a.vehicles) {
    const std::string id = std::to_string(v.plan.id);
    const std::string t1 = Slurp(one + "/vehicles/" + id + "/telemetry.csv");
    ASSERT_GT(t1.size(), 10000u) << id;
    EXPECT_TRUE(t1 == Slurp(two + "/vehicles/" + id + "/telemetry.csv")) << "vehicle " << id;
  }
  EXPECT_EQ(a.min_separation_m, b.min_separation_m);
  EXPECT_EQ(Slurp(one + "/fleet_tracks.csv"), Slurp(two + "/fleet_tracks.csv"));
  const std::string paper = TelemetryOf(config::LoadScenario(kPaper, {"scenario.duration_s=3"}), "paper");
  EXPECT_TRUE(paper == Slurp(one + "/vehicles/1/telemetry.csv")) << "vehicle 1 is not the paper run";
  // Vehicle index 2: the grid's columns = 2, so row 1, column 0: 5 m behind the file's start.
  const config::Scenario by_hand = config::LoadScenario(
      kPaper, {"scenario.duration_s=3", "scenario.vehicle_id=3", "initial.position=[-2.5, 0, 6]",
               "initial.psi=0.3", "variants.initial=pid"});
  EXPECT_TRUE(TelemetryOf(by_hand, "by_hand") == Slurp(one + "/vehicles/3/telemetry.csv"))
      << "vehicle 3 is not its one-vehicle run";
  EXPECT_NE(paper, Slurp(one + "/vehicles/3/telemetry.csv"));
}

// The separation is the closest pair at each step, and a bound above it fails the fleet.
TEST(Fleet, SeparationIsTheClosestPairAndItsBoundDecidesTheFleetVerdict) {
  const std::vector<std::string> sets = {"scenario.duration_s=2", "fleet.count=3", "fleet.pattern=line",
                                         "fleet.spacing_m=2.5", "fleet.min_separation_m=2.0"};
  Loaded l = Load(kFleet, sets);
  sim::FleetResult r = sim::RunFleet(l.vehicles, l.base.fleet, {});
  ASSERT_EQ(r.separation.size(), 2001u);
  EXPECT_NEAR(r.separation.front(), 2.5, 1e-12);  // the line's spacing at the start
  EXPECT_NEAR(r.min_separation_m, 2.5, 1e-6);    // the same flight, side by side
  EXPECT_TRUE(r.separation_ok);
  EXPECT_EQ(r.passed, 3);
  EXPECT_TRUE(r.pass);
  // Vehicle 2 starts 1 m left of vehicle 1 and flies toward it: closer than the bound.
  std::vector<std::string> close = sets;
  close.push_back("fleet.vehicles=[{index: 2, set: ['initial.position=[2.5, 3.5, 6.0]']}]");
  l = Load(kFleet, close);
  r = sim::RunFleet(l.vehicles, l.base.fleet, {});
  EXPECT_NEAR(r.separation.front(), 1.0, 1e-12);
  EXPECT_LT(r.min_separation_m, 2.0);
  EXPECT_EQ(r.min_pair_a, 2);
  EXPECT_EQ(r.min_pair_b, 3);
  EXPECT_FALSE(r.separation_ok);
  EXPECT_FALSE(r.pass);
  EXPECT_EQ(r.passed, 3);  // every vehicle flies well: the fleet fails on separation alone
}

// Coupled vehicles (configs/formation.yaml): two followers pursue the points 4 m behind their
// leader and 2.5 m to either side. Once formed, each is at its point: the closest pair is a
// follower and the leader, sqrt(4^2 + 2.5^2) = 4.717 m apart, and the leader flies as alone.
TEST(Fleet, FollowersHoldTheirPlacesBehindTheLeader) {
  const std::string formation = std::string(QUADSMC_SOURCE_DIR) + "/configs/formation.yaml";
  const Loaded l = Load(formation, {"scenario.duration_s=20"});
  ASSERT_EQ(l.vehicles.size(), 3u);
  const std::string out = ::testing::TempDir() + "/fleet_formation";
  sim::FleetOptions o;
  o.out = out;
  const sim::FleetResult r = sim::RunFleet(l.vehicles, l.base.fleet, o);
  ASSERT_EQ(r.separation.size(), 20001u);
  for (const std::size_t k : {15000u, 20000u}) {
    EXPECT_NEAR(r.separation[k], std::sqrt(4.0 * 4.0 + 2.5 * 2.5), 0.05) << "step " << k;
  }
  EXPECT_GT(r.min_separation_m, 1.5);
  EXPECT_TRUE(r.separation_ok);
  EXPECT_TRUE(r.vehicles[0].result.verdict.pass);  // the leader: its orbit, as alone
  const std::string alone = TelemetryOf(config::LoadScenario(std::string(QUADSMC_SOURCE_DIR) + "/configs/orbit.yaml",
                                                             {"scenario.duration_s=20"}),
                                        "orbit");
  EXPECT_TRUE(alone == Slurp(out + "/vehicles/1/telemetry.csv")) << "the leader is not configs/orbit.yaml's run";
  // Without its leader's flight (its fleet off) a follower is refused, not run open-loop.
  EXPECT_THROW(sim::RunInProcess(l.vehicles[1].scenario, nullptr), std::invalid_argument);
}

TEST(Fleet, LeadersMustBeOtherVehiclesOfTheFleetWithoutACycle) {
  const std::string formation = std::string(QUADSMC_SOURCE_DIR) + "/configs/formation.yaml";
  const std::string f = "[\"guidance.law=follow\", \"guidance.position_gain=0\", \"guidance.follow.leader=";
  std::string err;
  try {
    Load(formation, {"fleet.count=4", "fleet.vehicles=[{index: 1, set: " + f + "2\"]}, {index: 2, set: " + f +
                                          "1\"]}, {index: 3, set: " + f + "3\"]}, {index: 0, set: " + f + "7\"]}]"});
  } catch (const ConfigError& e) {
    err = e.what();
  }
  EXPECT_NE(err.find("fleet vehicle 1 (id 2, fleet.vehicles.0): guidance.follow.leader: the leaders form a cycle"),
            std::string::npos) << err;
  EXPECT_NE(err.find("fleet vehicle 3 (id 4, fleet.vehicles.2): guidance.follow.leader: a vehicle cannot follow itself"),
            std::string::npos) << err;
  EXPECT_NE(err.find("fleet vehicle 0 (id 1, fleet.vehicles.3): guidance.follow.leader: must be a vehicle of the fleet, "
                     "in [0, 3] (got 7)"),
            std::string::npos) << err;
}

}  // namespace
}  // namespace quadsmc
